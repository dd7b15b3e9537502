//! [`super::prefix_bound`] against real plans: every decoded plan of random sequences on
//! crowded boards is covered, at every pair of prefix lengths, by one of the timings the
//! bound was taken at.

#![allow(clippy::unwrap_used)]

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{Effort, LegTables, leaf_bound, prefix_bound};
use crate::staams::schedule::{Stations, Visit};
use crate::staams::{GeneratorConfig, Sequences, evaluate, generate, validate};

/// Random sequences of `inst`: the tasks in a random order that keeps the precedences,
/// each on a random arm that can do it, at random stations.
fn random_sequences(inst: &crate::staams::Instance, rng: &mut ChaCha8Rng) -> Sequences {
    let n = inst.tasks.len();
    let mut seqs = Sequences::empty(inst.arms.len());
    let mut done = vec![false; n];
    for _ in 0..n {
        let mut ready: Vec<usize> = (0..n)
            .filter(|&t| !done[t] && inst.preds(t).iter().all(|&p| done[p]))
            .collect();
        ready.shuffle(rng);
        let t = ready[0];
        done[t] = true;
        let arms: Vec<usize> = (0..inst.arms.len())
            .filter(|&a| inst.can_do(t, a))
            .collect();
        let a = arms[rng.random_range(0..arms.len())];
        let chain: Vec<usize> = (0..inst.tasks[t].actions.len())
            .map(|k| {
                let st = inst.stations(t, a, k);
                st[rng.random_range(0..st.len())]
            })
            .collect();
        seqs.arms[a].push(Visit {
            task: t,
            stations: Stations::from_slice(&chain),
        });
    }
    seqs
}

/// For every valid plan of random sequences and every pair of prefix lengths, some
/// timing the prefix bound stopped at has both arms' prefix ends no later than the plan's
/// and a value no more than its makespan (the rest's work counted as the processing the
/// plan has left on each arm); the bound itself is then at most the makespan. Crowded
/// boards (0.25 m clearance), where the prefixes' clashes make arms wait.
#[test]
fn every_plan_is_covered_by_a_timing_of_its_prefix_bound() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (mut plans, mut prefixes, mut waited) = (0, 0, 0);
    for seed in 0..12 {
        let g = generate(&GeneratorConfig {
            tasks: 7,
            seed,
            ik_solutions: 1,
            clearance: 0.25,
            ..GeneratorConfig::default()
        })
        .unwrap();
        let inst = &g.instance;
        let relax = inst.metric_closure();
        let legs = LegTables::new(inst).unwrap();
        let calm = inst.with_clash(std::sync::Arc::new(crate::staams::NoClash));
        let calm_relax = calm.metric_closure();
        for _ in 0..12 {
            let seqs = random_sequences(inst, &mut rng);
            let Ok(ev) = evaluate(inst, &seqs) else {
                continue;
            };
            if !ev.feasible() || validate(inst, &ev.schedule).is_err() {
                continue;
            }
            plans += 1;
            let s = &ev.schedule;
            let len = [seqs.arms[0].len(), seqs.arms[1].len()];
            for i0 in 1..=len[0] {
                for i1 in 1..=len[1] {
                    let mut pre = Sequences::empty(2);
                    pre.arms[0] = seqs.arms[0][..i0].to_vec();
                    pre.arms[1] = seqs.arms[1][..i1].to_vec();
                    let mut ends = [0.0f64; 2];
                    let mut work = 0.0;
                    for (a, n) in [(0, i0), (1, i1)] {
                        let last = seqs.arms[a][n - 1].task;
                        ends[a] = s
                            .entries
                            .iter()
                            .filter(|e| e.task == last)
                            .map(|e| e.end)
                            .fold(0.0, f64::max);
                        work += seqs.arms[a][n..]
                            .iter()
                            .flat_map(|v| (0..v.stations.len()).map(|k| inst.duration(v.task, k)))
                            .sum::<f64>();
                    }
                    let (v, points) = prefix_bound(
                        inst,
                        &relax,
                        Some(&legs),
                        &pre,
                        f64::INFINITY,
                        Effort::quick(64),
                        [0.0; 2],
                        work,
                    );
                    prefixes += 1;
                    assert!(
                        v <= s.makespan + 1e-6,
                        "seed {seed} prefix ({i0}, {i1}): bound {v} > makespan {}",
                        s.makespan
                    );
                    let covered = points.iter().any(|&(value, at)| {
                        value <= s.makespan + 1e-6
                            && at[0] <= ends[0] + 1e-6
                            && at[1] <= ends[1] + 1e-6
                    });
                    assert!(
                        covered,
                        "seed {seed} prefix ({i0}, {i1}): ends {ends:?}, makespan {}, \
                         timings {points:?}",
                        s.makespan
                    );
                    // the waits the prefix's clashes force, against the same prefix
                    // without clashes
                    let (_, free) = prefix_bound(
                        &calm,
                        &calm_relax,
                        None,
                        &pre,
                        f64::INFINITY,
                        Effort::quick(64),
                        [0.0; 2],
                        work,
                    );
                    let sum = |p: &[(f64, [f64; 2])]| {
                        p.iter()
                            .map(|q| q.1[0] + q.1[1])
                            .fold(f64::INFINITY, f64::min)
                    };
                    if sum(&points) > sum(&free) + 1e-6 {
                        waited += 1;
                    }
                }
            }
        }
    }
    assert!(
        plans >= 40 && prefixes >= 300,
        "{plans} plans, {prefixes} prefixes"
    );
    eprintln!("{plans} plans, {prefixes} prefixes, {waited} with waits");
    assert!(
        waited >= 50,
        "only {waited} prefixes whose clashes make an arm wait"
    );
}

/// The leaf bound with every first station of a detour named (the effort the branch and
/// bound spends where open leaves alone hold a proof back) stays at or under the decoded
/// plan of the solver's sequences and of every swap of two neighbours on an arm, pruned at
/// the best of them as the branch and bound prunes at its incumbent, and is above the
/// quick bound (one station named) on some: a hop left free to go "some other way" no
/// longer passes the other arm unseen. Crowded 7-task boards (0.25 m clearance) and
/// 10-task boards at the default 0.06 m (the ones with a plan); the solves are under
/// work limits.
#[test]
fn naming_every_detour_tightens_the_leaf_bound_and_holds_against_plans() {
    use crate::staams::{SolveOptions, solve};
    let (mut plans, mut tighter) = (0, 0);
    for seed in 0..8 {
        for (tasks, clearance) in [(7, 0.25), (10, 0.06)] {
            let g = generate(&GeneratorConfig {
                tasks,
                seed,
                clearance,
                ..GeneratorConfig::default()
            })
            .unwrap();
            let inst = &g.instance;
            let opts = SolveOptions {
                move_limit: Some(2000),
                node_limit: Some(2000),
                workers: 1,
                ..SolveOptions::default()
            };
            // (a crowded board with no plan at all is skipped)
            let Ok(out) = solve(inst, &opts, &mut |_| {}) else {
                continue;
            };
            let relax = inst.metric_closure();
            let legs = LegTables::new(inst).unwrap();
            let best = out.schedule.sequences;
            let mut variants = vec![best.clone()];
            for a in 0..2 {
                for i in 1..best.arms[a].len() {
                    let mut v = best.clone();
                    v.arms[a].swap(i - 1, i);
                    variants.push(v);
                }
            }
            for seqs in variants {
                let Ok(ev) = evaluate(inst, &seqs) else {
                    continue;
                };
                if !ev.feasible() || validate(inst, &ev.schedule).is_err() {
                    continue;
                }
                plans += 1;
                let m = ev.schedule.makespan;
                let ub = m.min(out.makespan + 0.5);
                let (quick, _) =
                    leaf_bound(inst, &relax, Some(&legs), &seqs, ub, Effort::quick(1024));
                let (hard, _) =
                    leaf_bound(inst, &relax, Some(&legs), &seqs, ub, Effort::every(8192));
                assert!(
                    hard <= m + 1e-6,
                    "seed {seed}, {tasks} tasks: bound {hard} > plan {m} of {seqs:?}"
                );
                tighter += usize::from(hard > quick + 1e-6);
            }
        }
    }
    eprintln!("{plans} plans, {tighter} tighter");
    assert!(plans >= 80, "only {plans} plans");
    // (3 of 93 when written: the quick bound is tight on most leaves near the best plan;
    // where it is not, as on 12-task board 0, `staams_bounds.rs` has the proof it closes)
    assert!(tighter >= 2, "only {tighter} leaves bounded tighter");
}

/// The clashes an instance keeps for its leg tables ([`super::LegClash`]) are those of its
/// oracle: its copy with closed travel times gets the same, with its own shortest
/// travels, and a copy with another oracle works them out again (arms that never clash:
/// none surely clash).
#[test]
fn kept_leg_clashes_follow_the_oracle_and_shortest_travels_the_copy() {
    let inst = generate(&GeneratorConfig {
        tasks: 8,
        seed: 3,
        clearance: 0.12,
        ..GeneratorConfig::default()
    })
    .unwrap()
    .instance;
    let closed = inst.metric_closure();
    let own = LegTables::new(&inst).unwrap();
    assert!(own.stay.iter().any(|&x| x) && own.out.iter().flatten().any(|&x| x));
    // the closed copy shares the kept clashes: the same as worked out on it afresh
    let kept = LegTables::new(&closed).unwrap();
    let fresh = super::LegClash::new(&closed, kept.n);
    assert_eq!(
        (&kept.out, &kept.into, &kept.stay),
        (&fresh.out, &fresh.into, &fresh.stay)
    );
    assert_eq!((&kept.out, &kept.stay), (&own.out, &own.stay));
    for a in 0..2 {
        let arm = &closed.arms[a];
        for p in 0..kept.n[a] {
            let least = (0..kept.n[a])
                .filter(|&x| x != p)
                .map(|x| arm.travel(p, x))
                .fold(f64::INFINITY, f64::min);
            assert_eq!(kept.out_min[a][p], least, "arm {a}, station {p}");
            assert!(kept.out_min[a][p] <= own.out_min[a][p] + 1e-12);
        }
    }
    let free = inst.with_clash(std::sync::Arc::new(crate::staams::NoClash));
    let none = LegTables::new(&free).unwrap();
    assert!(!none.stay.iter().any(|&x| x) && !none.out.iter().flatten().any(|&x| x));
    assert!(!none.into.iter().flatten().any(|&x| x));
}
