//! STAAMS lower bounds against brute-force optima: the static bound, the branch and bound
//! with tight `max_gap`s and with its clash-aware leaf bound, and the planar clash filter.

#![allow(clippy::unwrap_used)]

mod common;
use common::{brute_force, opts};

use duet_planner::staams::{
    Bounds, ClashOracle, GeneratorConfig, NoClash, Occupancy, PartTiming, SolveOptions, generate,
    solve, validate,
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

/// A dense random clash oracle: nothing clashes with an arm dwelling at home; any other
/// pair of occupancies clashes with probability `p` (a seeded hash of the pair).
/// With `calm_storage`, nothing clashes with an arm dwelling at, or travelling between,
/// home and the storage slots (stations 4 and 5) either.
struct Dense {
    seed: u64,
    p: f64,
    calm_storage: bool,
}

impl ClashOracle for Dense {
    fn clash(&self, a: Occupancy, b: Occupancy) -> bool {
        use std::hash::{Hash, Hasher};
        let calm = |o: Occupancy| match o {
            Occupancy::Dwell(s) => s == 0 || (self.calm_storage && s >= 4),
            Occupancy::Travel(f, t) => {
                self.calm_storage && [f, t].iter().all(|&s| s == 0 || s >= 4)
            }
        };
        if calm(a) || calm(b) {
            return false;
        }
        let mut h = std::collections::hash_map::DefaultHasher::new();
        (self.seed, a, b).hash(&mut h);
        (h.finish() % 10_000) as f64 / 10_000.0 < self.p
    }
}

/// Three glue points and a bolt (glue, then pick from a two-slot storage and place) on
/// random points that both arms reach, timed by distance.
fn crowded(seed: u64, p: f64, calm_storage: bool) -> duet_planner::staams::Instance {
    use duet_planner::staams::{ActionSpec, InstanceBuilder};
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut b = InstanceBuilder::new();
    let arms = [b.arm("left"), b.arm("right")];
    let mut pts = vec![[0.0, 0.0]];
    let mut locs = Vec::new();
    for i in 0..3 {
        locs.push(b.location(&format!("loc_{}", i + 1), None));
        pts.push([rng.random_range(-1.0..1.0), rng.random_range(0.5..1.5)]);
    }
    let slots: Vec<_> = (0..2)
        .map(|i| {
            pts.push([0.1 * i as f64, 0.2]);
            b.location(&format!("bolts_{}", i + 1), Some("bolts"))
        })
        .collect();
    for a in arms {
        for l in locs.iter().chain(&slots) {
            b.station(a, *l);
        }
    }
    for (i, &l) in locs.iter().enumerate() {
        b.task(
            &format!("o{}", i + 1),
            vec![],
            vec![ActionSpec::new("glue", None, vec![l])],
        );
    }
    let pp = b.task(
        "o4",
        vec![],
        vec![
            ActionSpec::new("pick", None, slots.clone()),
            ActionSpec::new("place", None, vec![locs[0]]),
        ],
    );
    b.precedence(vec![0], vec![pp], Some(8.0));
    // Both arms' homes sit at the origin; station s of either arm is at pts[s].
    let travel = move |_: usize, f: usize, t: usize| {
        let (x, y) = (pts[f], pts[t]);
        0.3 + ((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2)).sqrt()
    };
    b.build(
        travel,
        std::sync::Arc::new(Dense {
            seed,
            p,
            calm_storage,
        }),
    )
    .unwrap()
}

/// Four glue points on random points that both arms reach, timed by distance, in a chain
/// of precedences `o1 ≺ o2 ≺ o3` (`o4` free); per seed some of the chain's tasks are bound
/// to one arm so that the chain changes arms.
fn chained(seed: u64, p: f64) -> duet_planner::staams::Instance {
    use duet_planner::staams::{ActionSpec, InstanceBuilder};
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut b = InstanceBuilder::new();
    let arms = [b.arm("left"), b.arm("right")];
    let mut pts: Vec<[f64; 2]> = vec![[0.0, 0.0]];
    let locs: Vec<_> = (0..4)
        .map(|i| {
            pts.push([rng.random_range(-1.0..1.0), rng.random_range(0.5..1.5)]);
            b.location(&format!("loc_{}", i + 1), None)
        })
        .collect();
    for a in arms {
        for &l in &locs {
            b.station(a, l);
        }
    }
    let bound = [
        [Some(0), Some(1), Some(0)],
        [Some(0), Some(1), None],
        [None, Some(1), Some(0)],
        [Some(1), None, Some(1)],
    ][seed as usize % 4];
    let tasks: Vec<_> = locs
        .iter()
        .enumerate()
        .map(|(i, &l)| {
            let glue = vec![ActionSpec::new("glue", Some([1.0, 1.0]), vec![l])];
            match bound.get(i).copied().flatten() {
                Some(a) => b.task_on(&format!("o{}", i + 1), vec![arms[a]], glue),
                None => b.task(&format!("o{}", i + 1), vec![], glue),
            }
        })
        .collect();
    b.precedence(vec![tasks[0]], vec![tasks[1]], None);
    b.precedence(vec![tasks[1]], vec![tasks[2]], None);
    let travel = move |_: usize, f: usize, t: usize| {
        let (x, y) = (pts[f], pts[t]);
        0.3 + ((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2)).sqrt()
    };
    b.build(
        travel,
        std::sync::Arc::new(Dense {
            seed,
            p,
            calm_storage: false,
        }),
    )
    .unwrap()
}

/// Where the arms take turns, a chain of precedences that changes arms costs the arm it
/// comes back to a second excursion from home (`serial/mod.rs::Turns`); the bound that
/// counts it stays below the brute-force optimum on crowded boards (90 to 100 % of the
/// occupancy pairs clashing, some of them letting one arm dwell while the other works).
#[test]
fn a_chain_across_the_arms_keeps_the_serial_bound_below_the_optimum() {
    let mut seen = 0;
    for seed in 0..12 {
        for p in [0.9, 0.97, 1.0] {
            let inst = chained(seed, p);
            let Some(bf) = brute_force(&inst) else {
                continue;
            };
            seen += 1;
            let lb = Bounds::new(&inst).lower_bound;
            assert!(
                lb <= bf + 1e-6,
                "seed {seed} p {p}: bound {lb} > optimum {bf}"
            );
        }
    }
    assert!(seen >= 30, "only {seen} boards had a plan");
}

/// A crowded board's brute-force optimum, static bound (checked to stay below it) and
/// parallel bound (clashes relaxed), when the board has a plan.
fn crowded_bounds(seed: u64, p: f64, calm_storage: bool) -> Option<(f64, f64, f64)> {
    let inst = crowded(seed, p, calm_storage);
    let bf = brute_force(&inst)?;
    let lb = Bounds::new(&inst).lower_bound;
    assert!(
        lb <= bf + 1e-6,
        "seed {seed} p {p}: bound {lb} > optimum {bf}"
    );
    let parallel = Bounds::new(&inst.with_clash(std::sync::Arc::new(NoClash))).lower_bound;
    Some((bf, lb, parallel))
}

/// The serial bound (arms whose clashes leave little room to work at once add their
/// loads) stays below the brute-force optimum when nearly everything clashes (90, 97 and
/// 100 % of occupancy pairs). When everything clashes it is within 15 % of the optimum
/// (the parallel bound: about half of it), and at 97 % it still lifts most boards above
/// the parallel bound. The
/// solver's proven bound (its leaves' clash-aware bound included) holds too, within 20 %
/// of the optimum on most boards.
#[test]
fn serial_bound_holds_against_brute_force_on_crowded_cells() {
    let (mut seen, mut lifted, mut leaves) = (0, 0, 0);
    for seed in 0..8 {
        for p in [0.9, 0.97, 1.0] {
            let Some((bf, lb, parallel)) = crowded_bounds(seed, p, false) else {
                continue;
            };
            seen += 1;
            let inst = crowded(seed, p, false);
            let out = solve(&inst, &opts(5.0), &mut |_| {}).unwrap();
            validate(&inst, &out.schedule).unwrap();
            assert!(
                out.lower_bound <= bf + 1e-6,
                "seed {seed} p {p}: solver bound"
            );
            // The leaf bound knows that a stay clashes with the other arm's departures when
            // every travel out of that station does (last session's leaf bound: 8 boards).
            if out.lower_bound >= 0.8 * bf {
                leaves += 1;
            }
            if p == 1.0 {
                assert!(
                    lb >= 0.85 * bf && lb >= 1.5 * parallel,
                    "seed {seed}, all clashing: bound {lb}, parallel {parallel}, optimum {bf}"
                );
            }
            if p >= 0.97 && lb > 1.05 * parallel {
                lifted += 1;
            }
        }
    }
    assert!(seen >= 20, "only {seen} boards solved");
    // (Measured: 14 of 16 at 97 and 100 %; at 90 % none, where the parallel bound's
    // exact tours of each arm are already the stronger.)
    assert!(
        lifted >= 12,
        "the serial bound lifted only {lifted} of the boards at 97 and 100 %"
    );
    assert!(
        leaves >= 16,
        "the solver's bound is within 20 % on only {leaves} of {seen} boards"
    );
}

/// [`Dense`] with every travel in three timed parts (windows over 0-40, 30-70 and 60-100 %
/// of its duration, as `duet plan` splits travels along their time-scalings): the part
/// next to home clashes with nothing, the others as the whole travel. A departure from home
/// then never surely clashes with anything.
struct DenseSplit(Dense);

const THIRDS: [PartTiming; 3] = [
    PartTiming { from: 0.0, to: 0.4 },
    PartTiming { from: 0.3, to: 0.7 },
    PartTiming { from: 0.6, to: 1.0 },
];

impl ClashOracle for DenseSplit {
    fn clash(&self, a: Occupancy, b: Occupancy) -> bool {
        self.0.clash(a, b)
    }

    fn travel_parts(&self, _: usize, from: usize, to: usize) -> &[PartTiming] {
        if from == to { &[] } else { &THIRDS }
    }

    fn clash_part(&self, a: Occupancy, ka: usize, b: Occupancy, kb: usize) -> bool {
        let near_home = |o: Occupancy, k: usize| matches!(o, Occupancy::Travel(f, t) if (f == 0 && k == 0) || (t == 0 && k == 2));
        self.0.clash(a, b) && !near_home(a, ka) && !near_home(b, kb)
    }
}

/// With split travels the serial bound follows the arms part by part: where everything but
/// the parts next to home clashes, the arms are serial but for those parts. The bound stays
/// below the brute-force optimum (the decoder's, checking part against part) and lifts
/// the boards far above the parallel bound; judged by whole travels (a departure from home
/// never surely clashes) it claimed nothing there.
#[test]
fn serial_bound_follows_split_travels_part_by_part() {
    let (mut seen, mut lifted) = (0, 0);
    for seed in 0..8 {
        for p in [0.97, 1.0] {
            let base = crowded(seed, p, false);
            let inst = base.with_clash(std::sync::Arc::new(DenseSplit(Dense {
                seed,
                p,
                calm_storage: false,
            })));
            let Some(bf) = brute_force(&inst) else {
                continue;
            };
            seen += 1;
            let lb = Bounds::new(&inst).lower_bound;
            assert!(
                lb <= bf + 1e-6,
                "seed {seed} p {p}: bound {lb} > optimum {bf}"
            );
            let parallel = Bounds::new(&inst.with_clash(std::sync::Arc::new(NoClash))).lower_bound;
            let out = solve(&inst, &opts(2.0), &mut |_| {}).unwrap();
            validate(&inst, &out.schedule).unwrap();
            assert!(
                out.lower_bound <= bf + 1e-6,
                "seed {seed} p {p}: solver bound {} > optimum {bf}",
                out.lower_bound
            );
            if p == 1.0 && lb >= 1.5 * parallel && lb >= 0.85 * bf {
                lifted += 1;
            }
        }
    }
    assert!(seen >= 12, "only {seen} boards solved");
    // (Measured: all eight at 100 %, 1.61-1.73 times the parallel bound, 0.89-0.96 of the
    // optimum; at 97 % within 1.3 times, where the parts' few clash-free pairs chain far.)
    assert!(
        lifted >= 7,
        "the serial bound lifted only {lifted} of the boards at 100 %"
    );
}

/// The same with a calm storage (arms never clash while picking or between home and the
/// slots): the arms are not serial as a whole, but their work on the board is, and the
/// serial bound over the board's stations still holds and lifts the bound.
#[test]
fn board_serial_bound_holds_against_brute_force_with_a_calm_storage() {
    let (mut seen, mut lifted) = (0, 0);
    for seed in 0..8 {
        for p in [0.97, 1.0] {
            let Some((_, lb, parallel)) = crowded_bounds(seed, p, true) else {
                continue;
            };
            seen += 1;
            if lb > 1.05 * parallel {
                lifted += 1;
            }
        }
    }
    assert!(seen >= 12, "only {seen} boards solved");
    assert!(
        lifted >= 8,
        "the board bound lifted only {lifted} of {seen} boards"
    );
}

/// The seeded 10-task board of the scale table is proven optimal: its last open leaf needed
/// the leaf bound's route branching (a hop goes direct, on its own travel, or takes at least
/// the detour's time), which put the leaf at the incumbent's 16.53 s. Work limits make the
/// run the same on any machine.
#[test]
fn the_ten_task_board_is_proven_optimal() {
    let makespan = proven_ten_task_board(1);
    assert!((makespan - 16.528).abs() < 1e-3, "{makespan}");
}

/// Solves the generated 10-task board of `seed` under work limits (the same run on any
/// machine), checks the plan, that the search finished and that it proved its plan
/// optimal, and returns the makespan.
fn proven_ten_task_board(seed: u64) -> f64 {
    let g = generate(&GeneratorConfig {
        tasks: 10,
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
    let makespan = proven_ten_task_board(4);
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
