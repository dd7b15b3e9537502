//! STAAMS lower bounds against brute-force optima: the static bound, the branch and bound
//! with tight `max_gap`s and with its clash-aware leaf bound, and the planar clash filter (the
//! serial bound's tests are in `staams_serial.rs`).

#![allow(clippy::unwrap_used)]

mod common;
use common::{brute_force, opts};

use duet_planner::staams::{
    Bounds, ClashOracle, GeneratorConfig, NoClash, Occupancy, SolveOptions, generate, solve,
    validate,
};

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

/// With every task bound to one arm (half the tasks each, as a problem whose OVCs all name
/// their arm), no hop joins the two arms' tasks: the static bound still stays below the
/// brute-force optimum, and a solve that claims optimality has it. (The two-path
/// Held-Karp form dropped one tree edge too many on such a graph and rose far above it.)
#[test]
fn tasks_bound_to_one_arm_each_keep_the_bound_below_the_optimum() {
    let mut checked = 0;
    for seed in 0..6 {
        let g = generate(&GeneratorConfig {
            tasks: 5,
            seed,
            ik_solutions: 1,
            bolt_share: 0.4,
            ..GeneratorConfig::default()
        })
        .unwrap();
        let mut inst = g.instance.clone();
        for t in 0..inst.tasks.len() {
            let arms = inst.capable_arms(t);
            let a = arms[(t + seed as usize) % arms.len()];
            inst.tasks[t].arms = vec![a];
        }
        if (0..2).any(|a| (0..inst.tasks.len()).all(|t| !inst.can_do(t, a))) {
            continue;
        }
        let Some(bf) = brute_force(&inst) else {
            continue;
        };
        checked += 1;
        let lb = Bounds::new(&inst).lower_bound;
        assert!(lb <= bf + 1e-6, "seed {seed}: bound {lb} > optimum {bf}");
        let opts = SolveOptions {
            move_limit: Some(2_000),
            node_limit: Some(200_000),
            ..SolveOptions::default()
        };
        let out = solve(&inst, &opts, &mut |_| {}).unwrap();
        validate(&inst, &out.schedule).unwrap();
        assert!(
            out.makespan >= bf - 1e-6 && (!out.optimal || out.makespan <= bf + 1e-6),
            "seed {seed}: {} (optimal: {}) against the optimum {bf}",
            out.makespan,
            out.optimal
        );
    }
    assert!(checked >= 4, "only {checked} boards checked");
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

/// A 5-task board (one IK solution per location) with the given clearance and `max_gap`,
/// its brute force (the best decoder-timed plan) and the solver's outcome at 5 s; `None`
/// when either finds no plan.
fn crowded_board(
    seed: u64,
    clearance: f64,
    max_gap: f64,
) -> Option<(
    duet_planner::staams::Generated,
    f64,
    duet_planner::staams::Outcome,
)> {
    let g = generate(&GeneratorConfig {
        tasks: 5,
        seed,
        ik_solutions: 1,
        clearance,
        max_gap,
        ..GeneratorConfig::default()
    })
    .unwrap();
    let bf = brute_force(&g.instance)?;
    let out = solve(&g.instance, &opts(5.0), &mut |_| {}).ok()?;
    Some((g, bf, out))
}

/// The branch and bound's clash-aware leaf bound (clashing actions never overlap, single
/// `max_gap`s hold) stays below the brute force (the best decoder-timed plan, at least the
/// optimum) on crowded boards (a wide clearance, so many clashes) with tight and loose gaps.
#[test]
fn clash_aware_leaf_bound_holds_against_brute_force() {
    let mut seen = 0;
    for seed in 0..6 {
        for (clearance, max_gap) in [(0.25, 3.0), (0.4, 10.0)] {
            let Some((g, bf, out)) = crowded_board(seed, clearance, max_gap) else {
                continue;
            };
            seen += 1;
            validate(&g.instance, &out.schedule).unwrap();
            assert!(
                out.lower_bound <= bf + 1e-6,
                "seed {seed} clearance {clearance}: bound {} > optimum {bf}",
                out.lower_bound
            );
            // (the plan against the brute force: in
            // `a_finished_search_on_crowded_boards_finds_the_best_decoded_plan`)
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

/// The seeded 10-task board of the scale table is proven optimal: its last open leaf needed
/// the leaf bound's route branching (a hop goes direct, on its own travel, or takes at least
/// the detour's time), which put the leaf at the incumbent's 16.53 s. Work limits make the
/// run the same on any machine.
#[test]
fn the_ten_task_board_is_proven_optimal() {
    let makespan = proven_board(10, 1);
    assert!((makespan - 16.528).abs() < 1e-3, "{makespan}");
}

/// The generated 12-task board of seed 0 is proven optimal (19.169 s). Its search finishes
/// in about 1 200 nodes, and used to stay 0.3 % short (19.114 s) on leaves whose quick
/// bound lets a hop take "some other route" 0.2 s longer than its direct travel, passing
/// the other arm unseen: those leaves, the decoder's timings of which are 23.3-25.8 s,
/// alone held the proof back, and bounded again with every detour's first station named
/// they close. Work limits make the run the same on any machine.
#[test]
fn leaves_that_alone_hold_a_proof_back_are_bounded_harder() {
    let makespan = proven_board(12, 0);
    assert!((makespan - 19.169).abs() < 1e-3, "{makespan}");
}

/// 14-task board 6 from a local search of a few thousand moves: the branch and bound at
/// the incumbent's level leaves more open leaves than it keeps to bound again at its end
/// (`exact/pending.rs::OPEN_LEAVES`), and those beyond went into the proven bound as they were
/// (21.768 s, their quick bound; the plan 21.912 s). They are now bounded hard at once,
/// against the incumbent then, and nearly all close. Work limits make the run the same on
/// any machine.
#[test]
fn open_leaves_beyond_those_kept_are_bounded_hard_at_once() {
    let makespan = proven_board(14, 6);
    assert!((makespan - 21.912).abs() < 1e-3, "{makespan}");
}

/// Solves the generated board of `tasks` tasks and `seed` under work limits (the same run
/// on any machine), checks the plan, that the search finished and that it proved its plan
/// optimal, and returns the makespan.
fn proven_board(tasks: usize, seed: u64) -> f64 {
    let g = generate(&GeneratorConfig {
        tasks,
        seed,
        ..GeneratorConfig::default()
    })
    .unwrap();
    let mut o = opts(600.0);
    o.move_limit = Some(3000);
    o.node_limit = Some(400_000);
    let out = solve(&g.instance, &o, &mut |_| {}).unwrap();
    validate(&g.instance, &out.schedule).unwrap();
    assert!(
        out.exact_complete,
        "seed {seed}: the branch and bound stopped at {} nodes",
        out.nodes
    );
    assert!(
        out.optimal,
        "seed {seed}: makespan {} bound {}",
        out.makespan, out.lower_bound
    );
    out.makespan
}

/// Seed 4's 10-task board: the search used to finish with 0.3 % left (16.781 s against a
/// bound of 16.731 s), because at the leaves where the decoder's timing was slow the leaf
/// bound's value stayed a gap. Its best timing there takes every hop on its direct travel,
/// so it is a plan as it stands: validated, it is the 16.731 s optimum. Work limits make the
/// run the same on any machine.
#[test]
fn a_leaf_bound_timing_that_is_a_plan_closes_the_gap() {
    let makespan = proven_board(10, 4);
    assert!((makespan - 16.731).abs() < 1e-3, "{makespan}");
}

/// A search cut by its node limit proves no less for going further: seed 4's 10-task board
/// (proven at 593 nodes) cut at 1 to 800 nodes gives bounds that never fall and stay at or
/// under the optimum. The children a cut search had not yet searched used to count with
/// their own bound alone, below what their parent's bound already proved of their subtree:
/// at 400 nodes the board proved 16.009 s where 200 nodes had proved 16.085 s (now
/// 16.457 s). Work limits make the runs the same on any machine.
#[test]
fn a_search_cut_later_proves_no_less() {
    let g = generate(&GeneratorConfig {
        tasks: 10,
        seed: 4,
        ..GeneratorConfig::default()
    })
    .unwrap();
    let mut last = f64::NEG_INFINITY;
    for nodes in [1, 20, 50, 100, 200, 400, 800] {
        let mut o = opts(600.0);
        o.move_limit = Some(2000);
        o.node_limit = Some(nodes);
        let out = solve(&g.instance, &o, &mut |_| {}).unwrap();
        assert!(
            out.lower_bound >= last - 1e-9,
            "{nodes} nodes: bound {} below {last}",
            out.lower_bound
        );
        assert!(out.lower_bound <= 16.731 + 1e-3, "{nodes} nodes: {out:?}");
        last = out.lower_bound;
    }
    assert!((last - 16.731).abs() < 1e-3, "proven at 800 nodes: {last}");
}

/// On crowded boards, whenever the solver says optimal, no decision timed by the decoder
/// beats its plan; and a search that finished has seen every arm sequence it did not bound
/// away, so its plan is at least as good as the best decoder-timed one. The search used to
/// drop a partial plan where another with the same tasks done, at the same stations, had
/// been earlier on relaxed timing: without clashes the later one can do nothing the
/// earlier cannot, with clashes it can (a seed-3 board finished at 16.63 s beside a 14.98 s
/// plan; the generated 14-task board of seed 0 claimed a bound of 24.045 s where a 24.001 s
/// plan exists). That rule now holds only for arms that never clash.
#[test]
fn a_finished_search_on_crowded_boards_finds_the_best_decoded_plan() {
    let (mut claims, mut finished, mut boards, mut cuts) = (0, 0, 0, 0);
    for seed in 0..24 {
        for (clearance, max_gap) in [(0.25, 3.0), (0.4, 10.0), (0.15, 10.0)] {
            let Some((_, bf, out)) = crowded_board(seed, clearance, max_gap) else {
                continue;
            };
            boards += 1;
            cuts += usize::from(out.prefix_cuts > 0);
            claims += usize::from(out.optimal);
            finished += usize::from(out.exact_complete);
            if out.optimal || out.exact_complete {
                assert!(
                    out.makespan <= bf + 1e-6,
                    "seed {seed} clearance {clearance}: {} (optimal {}, finished {}) but {bf} \
                     exists",
                    out.makespan,
                    out.optimal,
                    out.exact_complete
                );
            }
        }
    }
    // (measured: 11 claims and 60 finished searches on 65 boards)
    assert!(
        claims >= 8 && finished >= 50 && boards >= 50,
        "{claims} claims and {finished} finished searches on {boards} boards"
    );
    // the clash-aware bound of the nodes' prefixes pruned on most of them, so the claims
    // above hold with it (measured: on 49 of 65 boards)
    assert!(cuts >= 40, "the prefix bound pruned on only {cuts} boards");
}

/// Three bolts picked from one storage of three slots at 3.0, 2.8 and 2.0 on a line,
/// placed at 3.2, 3.3 and 3.4 (hops 0.2 s + distance / 0.5): every pick's best slot is the
/// one at 3.0, and distinct slots cost 0.4 s + 2.0 s more, which the both-arms load bound
/// adds (the least assignment over each pick's best slot). The bound stays at or below
/// the brute-force optimum, and at or above the bound of the same board whose slots are
/// not a storage (which adds nothing).
#[test]
fn one_pick_per_slot_keeps_the_bound_below_the_optimum() {
    use duet_planner::staams::{ActionSpec, InstanceBuilder};
    let board = |storage: Option<&str>| {
        let mut b = InstanceBuilder::new();
        let arms = [b.arm("left"), b.arm("right")];
        // one line: homes at 0, slots at 3.0, 2.8, 2.0, places at 3.2, 3.3, 3.4
        let xs: [f64; 6] = [3.0, 2.8, 2.0, 3.2, 3.3, 3.4];
        let slots: Vec<_> = (0..3)
            .map(|k| b.location(&format!("slot_{k}"), storage))
            .collect();
        let places: Vec<_> = (0..3)
            .map(|k| b.location(&format!("loc_{k}"), None))
            .collect();
        for a in arms {
            for &l in slots.iter().chain(&places) {
                b.station(a, l);
            }
        }
        for (k, &p) in places.iter().enumerate() {
            b.task(
                &format!("o{k}"),
                vec![],
                vec![
                    ActionSpec::new("pick", None, slots.clone()),
                    ActionSpec::new("place", None, vec![p]),
                ],
            );
        }
        let x = move |s: usize| -> f64 { if s == 0 { 0.0 } else { xs[s - 1] } };
        b.build(
            move |_, f, t| 0.2 + (x(f) - x(t)).abs() / 0.5,
            std::sync::Arc::new(NoClash),
        )
        .unwrap()
    };
    let (stored, free) = (Bounds::new(&board(Some("bin"))), Bounds::new(&board(None)));
    assert!(
        (stored.slot_excess - 2.4).abs() < 1e-5,
        "{}",
        stored.slot_excess
    );
    assert_eq!(free.slot_excess, 0.0);
    let bf = brute_force(&board(Some("bin"))).unwrap();
    let lb = stored.lower_bound;
    assert!(lb <= bf + 1e-6, "bound {lb} > optimum {bf}");
    assert!(lb >= free.lower_bound - 1e-9);
}

/// Where the branch and bound with clashes is cut short, the one without them has a turn:
/// every plan is a plan without clashes, so what it proves bounds every plan. On boards
/// whose search with clashes does not finish under the work limits, the bound reaches the
/// proven optimum without clashes (the search with clashes alone ended 0.07-0.65 s below
/// it on these three: 16.612, 16.085 and 15.771 s).
#[test]
fn the_search_without_clashes_lifts_the_bound_to_its_optimum() {
    let limits = SolveOptions {
        move_limit: Some(2_000),
        node_limit: Some(4_000),
        ..SolveOptions::default()
    };
    for (seed, clearance) in [(2u64, 0.06), (4, 0.25), (6, 0.25)] {
        let g = generate(&GeneratorConfig {
            tasks: 10,
            seed,
            clearance,
            ..GeneratorConfig::default()
        })
        .unwrap();
        let out = solve(&g.instance, &limits, &mut |_| {}).unwrap();
        validate(&g.instance, &out.schedule).unwrap();
        let free = g.instance.with_clash(std::sync::Arc::new(NoClash));
        let relaxed = solve(
            &free,
            &SolveOptions {
                node_limit: Some(200_000),
                ..limits.clone()
            },
            &mut |_| {},
        )
        .unwrap();
        assert!(relaxed.optimal, "seed {seed}: no optimum without clashes");
        assert!(
            out.lower_bound >= relaxed.makespan - 1e-6,
            "seed {seed}: bound {} below the optimum without clashes {}",
            out.lower_bound,
            relaxed.makespan
        );
        assert!(out.lower_bound <= out.makespan + 1e-9);
    }
}

/// The same turn on crowded 5-task boards, cut after a few nodes so that it is taken: the
/// bound stays at or below the brute force (the best decoder-timed plan).
#[test]
fn the_search_without_clashes_keeps_the_bound_below_the_optimum() {
    let limits = SolveOptions {
        move_limit: Some(200),
        node_limit: Some(40),
        ..SolveOptions::default()
    };
    let mut checked = 0;
    for seed in 0..6 {
        for clearance in [0.25, 0.4] {
            let g = generate(&GeneratorConfig {
                tasks: 5,
                seed,
                ik_solutions: 1,
                clearance,
                ..GeneratorConfig::default()
            })
            .unwrap();
            let Some(bf) = brute_force(&g.instance) else {
                continue;
            };
            let out = solve(&g.instance, &limits, &mut |_| {}).unwrap();
            assert!(
                out.lower_bound <= bf + 1e-6,
                "seed {seed} clearance {clearance}: bound {} above the optimum {bf}",
                out.lower_bound
            );
            checked += 1;
        }
    }
    assert!(checked >= 6, "only {checked} boards had a plan");
}
