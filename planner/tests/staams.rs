//! STAAMS solver tests: exact optima against brute force, bounds, validator, explanations,
//! determinism.

#![allow(clippy::unwrap_used)]

use std::sync::Arc;
use std::time::Duration;

use duet_planner::staams::{
    ActionSpec, Bounds, ClashOracle, Evaluation, GeneratorConfig, Instance, InstanceBuilder,
    NoClash, Occupancy, Schedule, Sequences, SolveOptions, StaamsError, Visit, check, compare,
    evaluate, generate, solve, validate,
};

/// Every allocation, order and station choice, timed by the decoder: the least makespan.
fn brute_force(inst: &Instance) -> Option<f64> {
    fn chains(inst: &Instance, t: usize, a: usize) -> Vec<Vec<usize>> {
        let mut out = vec![Vec::new()];
        for k in 0..inst.tasks[t].actions.len() {
            let mut next = Vec::new();
            for c in &out {
                for &s in inst.stations(t, a, k) {
                    let mut c2: Vec<usize> = c.clone();
                    c2.push(s);
                    next.push(c2);
                }
            }
            out = next;
        }
        out
    }
    fn rec(inst: &Instance, seqs: &mut Sequences, left: &mut Vec<usize>, best: &mut Option<f64>) {
        if left.is_empty() {
            if let Ok(ev) = evaluate(inst, seqs)
                && ev.feasible()
                && validate(inst, &ev.schedule).is_ok()
            {
                let m = ev.schedule.makespan;
                if best.is_none_or(|b| m < b) {
                    *best = Some(m);
                }
            }
            return;
        }
        for i in 0..left.len() {
            let t = left.remove(i);
            for a in 0..inst.arms.len() {
                if !inst.can_do(t, a) {
                    continue;
                }
                for c in chains(inst, t, a) {
                    seqs.arms[a].push(Visit {
                        task: t,
                        stations: c,
                    });
                    rec(inst, seqs, left, best);
                    seqs.arms[a].pop();
                }
            }
            left.insert(i, t);
        }
    }
    let mut best = None;
    let mut seqs = Sequences::empty(inst.arms.len());
    let mut left: Vec<usize> = (0..inst.tasks.len()).collect();
    rec(inst, &mut seqs, &mut left, &mut best);
    best
}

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

fn opts(secs: f64) -> SolveOptions {
    SolveOptions {
        time_limit: Duration::from_secs_f64(secs),
        ..SolveOptions::default()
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

#[test]
fn small_generated_instances_match_brute_force() {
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
            (out.makespan - bf).abs() < 1e-6,
            "seed {seed}: {} vs {bf}",
            out.makespan
        );
    }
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
            stations: vec![2],
        },
        Visit {
            task: 0,
            stations: vec![1],
        },
        Visit {
            task: 2,
            stations: vec![3],
        },
    ];
    seqs.arms[1] = vec![Visit {
        task: 3,
        stations: vec![5, 4],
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
    };
    let a = solve(&g.instance, &o, &mut |_| {}).unwrap();
    let b = solve(&g.instance, &o, &mut |_| {}).unwrap();
    assert_eq!(a.schedule, b.schedule);
    let g2 = generate(&GeneratorConfig {
        tasks: 40,
        seed: 7,
        ..GeneratorConfig::default()
    })
    .unwrap();
    assert_eq!(g.positions, g2.positions);
}

/// The static bound (precedence-aware travel: a bolt's place at `p` never comes right
/// before its glue at `p`) never exceeds the brute-force optimum on small seeded boards
/// full of bolts, also when some travel times are raised so that they break the triangle
/// inequality.
#[test]
fn static_bound_never_exceeds_brute_force_optimum() {
    use rand::{Rng, SeedableRng};
    let mut tight = 0;
    for seed in 0..6 {
        let g = generate(&GeneratorConfig {
            tasks: 5,
            seed,
            ik_solutions: 1,
            bolt_share: 0.8,
            ..GeneratorConfig::default()
        })
        .unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut broken = g.instance.clone();
        for arm in &mut broken.arms {
            let n = arm.stations.len();
            for _ in 0..n {
                let (f, t) = (rng.random_range(0..n), rng.random_range(0..n));
                let raised = arm.travel(f, t) * rng.random_range(1.5..4.0);
                arm.raise_travel(f, t, raised);
            }
        }
        for (what, inst) in [("plain", &g.instance), ("broken", &broken)] {
            let bf = brute_force(inst).unwrap();
            let lb = Bounds::new(inst).lower_bound;
            assert!(
                lb <= bf + 1e-6,
                "seed {seed} {what}: bound {lb} > optimum {bf}"
            );
            if lb >= 0.75 * bf {
                tight += 1;
            }
        }
    }
    assert_eq!(
        tight, 12,
        "the bound is within 25 % on only {tight} of 12 boards"
    );
}

/// With a tight `max_gap` between a bolt's glue and its pick, the branch and bound drops
/// arm sequences whose work between the two alone exceeds the gap; the optimum it proves
/// is still the brute-force one.
#[test]
fn tight_max_gaps_keep_the_exact_optimum() {
    let mut solved = 0;
    for seed in 0..4 {
        let g = generate(&GeneratorConfig {
            tasks: 5,
            seed,
            ik_solutions: 1,
            bolt_share: 0.8,
            max_gap: 1.5,
            clearance: -1.0,
            ..GeneratorConfig::default()
        })
        .unwrap();
        let Some(bf) = brute_force(&g.instance) else {
            continue;
        };
        solved += 1;
        let out = solve(&g.instance, &opts(5.0), &mut |_| {}).unwrap();
        validate(&g.instance, &out.schedule).unwrap();
        assert!(out.lower_bound <= bf + 1e-6, "seed {seed}");
        assert!(
            (out.makespan - bf).abs() < 1e-6,
            "seed {seed}: {} vs {bf}",
            out.makespan
        );
    }
    assert!(solved >= 2, "only {solved} boards feasible");
}

/// The branch and bound's clash-aware leaf bound (clashing actions never overlap, single
/// `max_gap`s hold) stays below the brute-force optimum on crowded boards (a wide
/// clearance, so many clashes) with tight and loose gaps.
#[test]
fn clash_aware_leaf_bound_holds_against_brute_force() {
    let mut seen = 0;
    for seed in 0..6 {
        for (clearance, max_gap) in [(0.25, 3.0), (0.4, 10.0)] {
            let g = generate(&GeneratorConfig {
                tasks: 5,
                seed,
                ik_solutions: 1,
                clearance,
                max_gap,
                ..GeneratorConfig::default()
            })
            .unwrap();
            let Some(bf) = brute_force(&g.instance) else {
                continue;
            };
            let Ok(out) = solve(&g.instance, &opts(5.0), &mut |_| {}) else {
                continue;
            };
            seen += 1;
            validate(&g.instance, &out.schedule).unwrap();
            assert!(
                out.lower_bound <= bf + 1e-6,
                "seed {seed} clearance {clearance}: bound {} > optimum {bf}",
                out.lower_bound
            );
            assert!(out.makespan >= bf - 1e-6, "seed {seed}: below brute force");
        }
    }
    assert!(seen >= 6, "only {seen} boards solved");
}

/// The planar oracle's bounding-box filter changes no answer: it agrees with the plain
/// segment-distance rule on random dwells and travels.
#[test]
fn planar_clash_filter_is_exact() {
    use duet_planner::staams::{PlanarClash, segment_distance};
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let mut pts = || -> Vec<[f64; 2]> {
        (0..12)
            .map(|_| [rng.random_range(-0.6..0.6), rng.random_range(0.0..0.8)])
            .collect()
    };
    let oracle = PlanarClash {
        bases: [[-0.55, 0.0], [0.55, 0.0]],
        points: [pts(), pts()],
        threshold: 0.06,
    };
    let segs = |a: usize, o: Occupancy| {
        let b = oracle.bases[a];
        let p = |s: usize| oracle.points[a][s];
        match o {
            Occupancy::Dwell(s) => vec![(b, p(s))],
            Occupancy::Travel(f, t) => vec![(b, p(f)), (b, p(t)), (p(f), p(t))],
        }
    };
    let occs: Vec<Occupancy> = (0..12)
        .map(Occupancy::Dwell)
        .chain((0..12).flat_map(|f| {
            (0..12)
                .filter(move |&t| t != f)
                .map(move |t| Occupancy::Travel(f, t))
        }))
        .collect();
    let (mut clashing, mut total) = (0, 0);
    for &x in &occs {
        for &y in occs.iter().step_by(7) {
            let want = segs(0, x)
                .iter()
                .any(|&s| segs(1, y).iter().any(|&r| segment_distance(s, r) < 0.06));
            assert_eq!(oracle.clash(x, y), want, "{x:?} {y:?}");
            clashing += usize::from(want);
            total += 1;
        }
    }
    assert!(
        clashing > total / 20 && clashing < total,
        "{clashing} of {total}"
    );
    // An unknown station still counts as a clash.
    assert!(oracle.clash(Occupancy::Dwell(99), Occupancy::Dwell(0)));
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
