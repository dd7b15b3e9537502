//! STAAMS solver tests: exact optima against brute force, bounds, validator, explanations,
//! determinism.

#![allow(clippy::unwrap_used)]

use std::sync::Arc;
use std::time::Duration;

mod common;
use common::{brute_force, opts};

use duet_planner::staams::{
    ActionSpec, ClashOracle, Evaluation, GeneratorConfig, Instance, InstanceBuilder, NoClash,
    Occupancy, Schedule, Sequences, SolveOptions, StaamsError, Stations, Visit, check, compare,
    evaluate, generate, solve, validate,
};

/// Two arms on a line: arm 0 home at x=0, arm 1 home at x=10; stations at x=1..4 for
/// both; travel = |dx| * 0.5 s.
fn line(clash: Arc<dyn ClashOracle>, gap: Option<f64>) -> Instance {
    let mut b = InstanceBuilder::new();
    let a0 = b.arm("left");
    let a1 = b.arm("right");
    let mut xs: [Vec<f64>; 2] = [vec![0.0], vec![10.0]];
    let mut locs = Vec::new();
    for i in 0..4 {
        let l = b.location(&format!("loc_{i}"), None);
        locs.push(l);
        for (a, x) in [(a0, 0usize), (a1, 1)] {
            b.station(a, l);
            xs[x].push(2.0 + 2.0 * i as f64);
        }
    }
    let s1 = b.location("slot_1", Some("bolts"));
    let s2 = b.location("slot_2", Some("bolts"));
    for (a, x) in [(a0, 0usize), (a1, 1)] {
        b.station(a, s1);
        xs[x].push(5.0);
        b.station(a, s2);
        xs[x].push(5.5);
    }
    let g: Vec<usize> = (0..3)
        .map(|i| {
            b.task(
                &format!("o{}", i + 1),
                vec![],
                vec![ActionSpec::new("glue", None, vec![locs[i]])],
            )
        })
        .collect();
    let pp = b.task(
        "o4",
        vec![],
        vec![
            ActionSpec::new("pick", None, vec![s1, s2]),
            ActionSpec::new("place", None, vec![locs[3]]),
        ],
    );
    b.precedence(vec![g[0]], vec![g[2]], None);
    b.precedence(vec![g[1]], vec![pp], gap);
    b.build(move |a, f, t| (xs[a][f] - xs[a][t]).abs() * 0.5, clash)
        .unwrap()
}

/// Clash when the two arms' stations are closer than 2.5 (travel: the interval between).
struct LineClash;
impl ClashOracle for LineClash {
    fn clash(&self, a: Occupancy, b: Occupancy) -> bool {
        let xs0 = [0.0, 2.0, 4.0, 6.0, 8.0, 5.0, 5.5];
        let xs1 = [10.0, 2.0, 4.0, 6.0, 8.0, 5.0, 5.5];
        let span = |o: Occupancy, xs: &[f64]| match o {
            Occupancy::Dwell(s) => (xs[s], xs[s]),
            Occupancy::Travel(f, t) => (xs[f].min(xs[t]), xs[f].max(xs[t])),
        };
        let (l0, h0) = span(a, &xs0);
        let (l1, h1) = span(b, &xs1);
        let d = (l1 - h0).max(l0 - h1).max(0.0);
        d < 2.5
    }
}

#[test]
fn exact_optimum_matches_brute_force_without_clashes() {
    let inst = line(Arc::new(NoClash), Some(30.0));
    let bf = brute_force(&inst).unwrap();
    let out = solve(&inst, &opts(5.0), &mut |_| {}).unwrap();
    validate(&inst, &out.schedule).unwrap();
    assert!(out.optimal, "{out:?}");
    assert!(
        (out.makespan - bf).abs() < 1e-6,
        "{} vs brute force {bf}",
        out.makespan
    );
}

#[test]
fn clashes_bound_is_valid_against_brute_force() {
    let inst = line(Arc::new(LineClash), Some(30.0));
    let bf = brute_force(&inst).unwrap();
    let out = solve(&inst, &opts(5.0), &mut |_| {}).unwrap();
    validate(&inst, &out.schedule).unwrap();
    assert!(out.lower_bound <= bf + 1e-6);
    assert!(
        (out.makespan - bf).abs() < 1e-6,
        "{} vs brute force {bf}",
        out.makespan
    );
}

/// The brute force times every decision with the decoder, so it is the best decoder-timed
/// plan, not always the optimum: the branch and bound may beat it with the leaf bound's
/// timing of the same decisions (validated), as on seed 1 (9.47 s against 10.61 s).
#[test]
fn small_generated_instances_match_or_beat_brute_force() {
    let mut beaten = 0;
    for seed in 0..4 {
        let g = generate(&GeneratorConfig {
            tasks: 5,
            seed,
            ik_solutions: 1,
            ..GeneratorConfig::default()
        })
        .unwrap();
        let bf = brute_force(&g.instance).unwrap();
        let out = solve(&g.instance, &opts(5.0), &mut |_| {}).unwrap();
        validate(&g.instance, &out.schedule).unwrap();
        assert!(out.lower_bound <= bf + 1e-6, "seed {seed}");
        assert!(
            out.makespan <= bf + 1e-6,
            "seed {seed}: {} vs {bf}",
            out.makespan
        );
        assert!(out.optimal, "seed {seed}: bound {}", out.lower_bound);
        if out.makespan < bf - 1e-6 {
            beaten += 1;
        }
    }
    assert_eq!(beaten, 1, "seed 1 is the one the decoder times slower");
}

#[test]
fn lower_bound_never_exceeds_makespans() {
    for (n, seed) in [(10, 3), (25, 4), (50, 5)] {
        let g = generate(&GeneratorConfig {
            tasks: n,
            seed,
            ..GeneratorConfig::default()
        })
        .unwrap();
        let out = solve(&g.instance, &opts(0.3), &mut |_| {}).unwrap();
        validate(&g.instance, &out.schedule).unwrap();
        assert!(out.lower_bound <= out.makespan + 1e-9);
        let cmp = compare(&g.instance, &opts(0.2)).unwrap();
        for s in &cmp.strategies {
            if let Some(sched) = &s.schedule {
                validate(&g.instance, sched).unwrap();
                // Single-arm plans solve another instance; the two-arm bound need not hold.
                if !s.name.starts_with("single") {
                    assert!(out.lower_bound <= sched.makespan + 1e-9, "{}", s.name);
                }
            }
        }
        let m = |i: usize| cmp.strategies[i].makespan().unwrap();
        assert!(m(0) <= m(1) + 1e-9, "staams no worse than demonstrated");
    }
}

/// The bound the progress shows is proven when shown: no later plan, and not the final
/// one, is shorter. (The branch and bound showed the least bound of the leaves it had
/// left open, or its incumbent when there was none yet, neither a bound on the subtrees
/// it had not searched: crowded 12-task board 3 showed 18.636 s, then found a plan of
/// 18.619 s.)
#[test]
fn the_bound_shown_while_solving_holds() {
    for (seed, clearance) in [(3u64, 0.25), (7, 0.25), (1, 0.15), (6, 0.25)] {
        let g = generate(&GeneratorConfig {
            tasks: 12,
            seed,
            clearance,
            ..GeneratorConfig::default()
        })
        .unwrap();
        let limits = duet_planner::staams::SolveOptions {
            move_limit: Some(2_000),
            node_limit: Some(5_000),
            ..duet_planner::staams::SolveOptions::default()
        };
        let mut shown: Vec<(f64, Option<f64>)> = Vec::new();
        let out = solve(&g.instance, &limits, &mut |p| {
            shown.push((p.lower_bound, p.incumbent))
        })
        .unwrap();
        for (k, &(bound, _)) in shown.iter().enumerate() {
            let later = shown[k..]
                .iter()
                .filter_map(|s| s.1)
                .fold(out.makespan, f64::min);
            assert!(
                bound <= later + 1e-9,
                "seed {seed}: bound {bound} shown, a plan of {later} found later"
            );
        }
    }
}

/// The incumbent a progress bar shows only falls: the local search that starts from the
/// best plan without clashes (another basin than the incumbent's) reports its own plans
/// as they improve, and those start above the incumbent (16-task board 1 at 10 s showed
/// 24.68 s, then 31.89 s, then down to 24.43 s).
#[test]
fn the_incumbent_shown_never_rises() {
    for (tasks, seed) in [(16usize, 1u64), (14, 6), (12, 3)] {
        let g = generate(&GeneratorConfig {
            tasks,
            seed,
            ..GeneratorConfig::default()
        })
        .unwrap();
        let limits = duet_planner::staams::SolveOptions {
            move_limit: Some(20_000),
            node_limit: Some(3_000),
            ..duet_planner::staams::SolveOptions::default()
        };
        let mut shown: Vec<f64> = Vec::new();
        let out = solve(&g.instance, &limits, &mut |p| shown.extend(p.incumbent)).unwrap();
        for w in shown.windows(2) {
            assert!(
                w[1] <= w[0] + 1e-9,
                "{tasks}/{seed}: incumbent {} shown after {}",
                w[1],
                w[0]
            );
        }
        assert!(
            shown
                .last()
                .is_some_and(|&l| (l - out.makespan).abs() < 1e-9)
        );
    }
}

fn good() -> (Instance, Schedule) {
    let inst = line(Arc::new(LineClash), Some(30.0));
    let out = solve(&inst, &opts(1.0), &mut |_| {}).unwrap();
    validate(&inst, &out.schedule).unwrap();
    (inst, out.schedule)
}

fn rejects(inst: &Instance, s: &Schedule, what: &str) {
    match validate(inst, s) {
        Err(StaamsError::Invalid(m)) => assert!(m.contains(what), "{m}"),
        other => panic!("expected `{what}`, got {other:?}"),
    }
}

#[test]
fn validator_catches_violations() {
    let (inst, s) = good();
    // Too short an action.
    let mut bad = s.clone();
    bad.entries[0].end = bad.entries[0].start + 0.1;
    rejects(&inst, &bad, "outside");
    // Precedence: o3 before o1 ends.
    let mut bad = s.clone();
    let o1_end = bad.entries.iter().find(|e| e.task == 0).unwrap().end;
    let e3 = bad.entries.iter_mut().find(|e| e.task == 2).unwrap();
    e3.start = o1_end - 1.0;
    e3.end = e3.start + 2.0;
    rejects(&inst, &bad, "before `first` ends");
    // A storage slot used twice.
    let mut bad = s.clone();
    let pick = bad
        .entries
        .iter()
        .find(|e| e.task == 3 && e.action == 0)
        .unwrap()
        .clone();
    let mut twin = pick.clone();
    twin.task = 0;
    bad.entries.push(twin);
    rejects(&inst, &bad, "used 2 times");
    // Not home at the end.
    let mut bad = s.clone();
    bad.timelines[0].last_mut().unwrap().occupancy = Occupancy::Dwell(1);
    rejects(&inst, &bad, "not home");
    // Simultaneous clashing dwell: both arms at x=4 during [0, makespan].
    let mut bad = s.clone();
    let m = bad.makespan;
    for tl in &mut bad.timelines {
        *tl = vec![duet_planner::staams::Segment {
            occupancy: Occupancy::Dwell(2),
            start: 0.0,
            end: m,
        }];
    }
    rejects(&inst, &bad, "clash");
    // Max gap.
    let tight = line(Arc::new(NoClash), Some(0.0));
    let mut seqs = Sequences::empty(2);
    // o2 on the left, o4 after a detour through o1 and o3 on the left too.
    seqs.arms[0] = vec![
        Visit {
            task: 1,
            stations: Stations::from_slice(&[2]),
        },
        Visit {
            task: 0,
            stations: Stations::from_slice(&[1]),
        },
        Visit {
            task: 2,
            stations: Stations::from_slice(&[3]),
        },
    ];
    seqs.arms[1] = vec![Visit {
        task: 3,
        stations: Stations::from_slice(&[5, 4]),
    }];
    let ev: Evaluation = evaluate(&tight, &seqs).unwrap();
    if !ev.feasible() {
        rejects(&tight, &ev.schedule, "max_gap");
    }
}

#[test]
fn explanations_name_the_culprits() {
    // A cycle.
    let mut b = InstanceBuilder::new();
    let a = b.arm("left");
    let l = b.location("loc_1", None);
    b.station(a, l);
    let t1 = b.task("o1", vec![], vec![ActionSpec::new("glue", None, vec![l])]);
    let t2 = b.task("o2", vec![], vec![ActionSpec::new("glue", None, vec![l])]);
    let mut c = b.clone();
    c.precedence(vec![t1], vec![t2], None);
    c.precedence(vec![t2], vec![t1], None);
    let inst = c.build(|_, _, _| 1.0, Arc::new(NoClash)).unwrap();
    let e = check(&inst).unwrap_err();
    assert!(matches!(e, StaamsError::PrecedenceCycle { .. }), "{e}");
    assert!(e.to_string().contains("o1") && e.to_string().contains("o2"));
    // Unreachable location.
    let mut c = b.clone();
    let far = c.location("loc_far", None);
    c.task("o3", vec![], vec![ActionSpec::new("glue", None, vec![far])]);
    let inst = c.build(|_, _, _| 1.0, Arc::new(NoClash)).unwrap();
    let e = solve(&inst, &opts(0.1), &mut |_| {}).unwrap_err();
    assert!(
        matches!(&e, StaamsError::NoArmForOvc { ovc, .. } if ovc == "o3"),
        "{e}"
    );
    assert!(e.to_string().contains("loc_far"));
    // A max gap shorter than the move between two arms-only-one locations.
    let mut b = InstanceBuilder::new();
    let a = b.arm("left");
    let l1 = b.location("loc_1", None);
    let l2 = b.location("loc_2", None);
    b.station(a, l1);
    b.station(a, l2);
    let t1 = b.task("o1", vec![], vec![ActionSpec::new("glue", None, vec![l1])]);
    let t2 = b.task("o2", vec![], vec![ActionSpec::new("glue", None, vec![l2])]);
    b.precedence(vec![t1], vec![t2], Some(0.5));
    let inst = b.build(|_, _, _| 2.0, Arc::new(NoClash)).unwrap();
    let e = check(&inst).unwrap_err();
    assert!(
        matches!(&e, StaamsError::MaxGapTooShort { from, to, .. } if from == "loc_1" && to == "loc_2"),
        "{e}"
    );
}

#[test]
fn determinism_with_seeds() {
    let g = generate(&GeneratorConfig {
        tasks: 40,
        seed: 7,
        ..GeneratorConfig::default()
    })
    .unwrap();
    let o = SolveOptions {
        time_limit: Duration::from_secs(60),
        seed: 3,
        exact_up_to: 0,
        move_limit: Some(3000),
        node_limit: None,
        workers: 2,
        ..SolveOptions::default()
    };
    let a = solve(&g.instance, &o, &mut |_| {}).unwrap();
    let b = solve(&g.instance, &o, &mut |_| {}).unwrap();
    assert_eq!(a.schedule, b.schedule);
    // The second worker's search runs beside the first one's, which is the one-worker
    // search itself under a move limit: two workers never end worse than one.
    let one = solve(
        &g.instance,
        &SolveOptions {
            workers: 1,
            ..o.clone()
        },
        &mut |_| {},
    )
    .unwrap();
    assert!(
        a.makespan <= one.makespan + 1e-9,
        "{} > {}",
        a.makespan,
        one.makespan
    );
    assert_eq!(a.moves, 2 * one.moves);
    let g2 = generate(&GeneratorConfig {
        tasks: 40,
        seed: 7,
        ..GeneratorConfig::default()
    })
    .unwrap();
    assert_eq!(g.positions, g2.positions);
}

/// Solves the generated board of `tasks` and `seed` under `moves` and `nodes` with a 1 ms
/// and a `slow` s time limit, and asserts that the clock played no part: the branch and
/// bound ran, and both give the same nodes, moves, plan and bound.
fn assert_clock_free(tasks: usize, seed: u64, moves: u64, nodes: u64, slow: f64) {
    let g = generate(&GeneratorConfig {
        tasks,
        seed,
        ..GeneratorConfig::default()
    })
    .unwrap();
    let run = |secs: f64| {
        let o = SolveOptions {
            time_limit: Duration::from_secs_f64(secs),
            move_limit: Some(moves),
            node_limit: Some(nodes),
            ..SolveOptions::default()
        };
        solve(&g.instance, &o, &mut |_| {}).unwrap()
    };
    let (fast, slow) = (run(0.001), run(slow));
    assert!(fast.nodes > 0, "the branch and bound ran");
    assert_eq!(fast.lower_bound, slow.lower_bound);
    assert_eq!(fast.nodes, slow.nodes);
    assert_eq!(fast.moves, slow.moves);
    assert_eq!(fast.schedule, slow.schedule);
}

/// With a move and a node limit the clock plays no part: a 1 ms and a 30 s time limit give
/// the same plan and bound, branch and bound included (14 tasks: it runs and is cut by
/// its node limit).
#[test]
fn work_limits_make_a_solve_reproducible_whatever_the_clock() {
    assert_clock_free(14, 11, 2000, 20_000, 30.0);
}

/// The same beyond the tasks whose tour tables are built with the other bounds (17
/// tasks, 60 s): whether they are built, and how wide, is not left to the time left.
#[test]
fn work_limits_make_the_tour_tables_independent_of_the_clock() {
    assert_clock_free(17, 2, 500, 200, 60.0);
}

/// Certified (time-scaled) travel times need not obey the triangle inequality: here going
/// home straight from o1's station is penalised (an unscalable path), going via another
/// station is cheap. Bounds must still hold and the optimum still be found.
#[test]
fn bounds_hold_when_travel_times_break_the_triangle_inequality() {
    let mut inst = line(Arc::new(NoClash), Some(30.0));
    for arm in &mut inst.arms {
        arm.raise_travel(1, 0, 1.0e6);
        arm.raise_travel(0, 1, 1.0e6);
    }
    let bf = brute_force(&inst).unwrap();
    assert!(bf < 1.0e5, "the optimum avoids the penalised travel: {bf}");
    let out = solve(&inst, &opts(5.0), &mut |_| {}).unwrap();
    validate(&inst, &out.schedule).unwrap();
    assert!(
        out.lower_bound <= bf + 1e-6,
        "bound {} > optimum {bf}",
        out.lower_bound
    );
    assert!(
        (out.makespan - bf).abs() < 1e-6,
        "{} vs brute force {bf}",
        out.makespan
    );
    for a in 0..inst.arms.len() {
        let one = inst.only_arm(a);
        if let (Some(bf1), Ok(o)) = (brute_force(&one), solve(&one, &opts(5.0), &mut |_| {})) {
            assert!(
                o.lower_bound <= bf1 + 1e-6,
                "arm {a}: bound {} > {bf1}",
                o.lower_bound
            );
            assert!(
                (o.makespan - bf1).abs() < 1e-6,
                "arm {a}: {} vs {bf1}",
                o.makespan
            );
        }
    }
}

/// Two tasks taught in the order o1 (at A), o2 (at B); each arm's travel A → B is unusable
/// (its path cannot be time-scaled), B → A is fine. On bench showcase 1 the demonstrated
/// baselines reported 1 001 063 s: they took such a travel. Now no strategy ever does: the
/// optimised ones go B first, the demonstrated ones have no feasible plan.
#[test]
fn baselines_never_use_an_unusable_travel() {
    use duet_planner::staams::UNUSABLE_TRAVEL;
    let mut b = InstanceBuilder::new();
    let arms = [b.arm("left"), b.arm("right")];
    let (la, lb) = (b.location("A", None), b.location("B", None));
    for &a in &arms {
        b.station(a, la);
        b.station(a, lb);
    }
    let o1 = b.task("o1", vec![], vec![ActionSpec::new("glue", None, vec![la])]);
    let o2 = b.task("o2", vec![], vec![ActionSpec::new("glue", None, vec![lb])]);
    // o1 before o2: a single arm must go A -> B, two arms need not.
    b.precedence(vec![o1], vec![o2], Some(0.5));
    let inst = b
        .build(
            |_, f, t| {
                if (f, t) == (1, 2) {
                    UNUSABLE_TRAVEL
                } else {
                    1.0
                }
            },
            Arc::new(NoClash),
        )
        .unwrap();
    let c = compare(&inst, &SolveOptions::default()).unwrap();
    for s in &c.strategies {
        if let Some(m) = s.makespan() {
            assert!(m < 1000.0, "{} took an unusable travel: {m}", s.name);
        }
    }
    // Two arms: o2's arm waits at B while the other glues A.
    assert!(c.strategies[0].makespan().is_some());
    assert!(c.strategies[1].makespan().is_some());
    // The single-arm strategies (before: about 1e6 s) have no feasible plan.
    assert!(c.strategies[2].makespan().is_none());
    assert!(c.strategies[3].makespan().is_none());
    // One arm only: nothing is feasible, and the solver says why.
    let mut b1 = InstanceBuilder::new();
    let arm = b1.arm("solo");
    let (la, lb) = (b1.location("A", None), b1.location("B", None));
    b1.station(arm, la);
    b1.station(arm, lb);
    let o1 = b1.task("o1", vec![], vec![ActionSpec::new("glue", None, vec![la])]);
    let o2 = b1.task("o2", vec![], vec![ActionSpec::new("glue", None, vec![lb])]);
    b1.precedence(vec![o1], vec![o2], None);
    let solo = b1
        .build(
            |_, f, t| {
                if (f, t) == (1, 2) {
                    UNUSABLE_TRAVEL
                } else {
                    1.0
                }
            },
            Arc::new(NoClash),
        )
        .unwrap();
    let e = solve(&solo, &SolveOptions::default(), &mut |_| {}).unwrap_err();
    assert!(e.to_string().contains("cannot be time-scaled"), "{e}");
    let c = compare(&solo, &SolveOptions::default()).unwrap_err();
    assert!(c.to_string().contains("cannot be time-scaled"), "{c}");
}
