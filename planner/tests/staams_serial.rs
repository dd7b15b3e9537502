//! The serial bound (arms whose clashes leave little room to work at once add their loads)
//! against brute-force optima: dense random clash oracles on small crowded cells, chains
//! across the arms, travels in timed parts, and a storage the clashes leave calm.

#![allow(clippy::unwrap_used)]

mod common;
use common::{brute_force, opts};

use duet_planner::staams::{Bounds, ClashOracle, NoClash, Occupancy, PartTiming, solve, validate};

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
    on_points(
        b,
        pts,
        Dense {
            seed,
            p,
            calm_storage,
        },
    )
}

/// `b` built with `pts[s]` the point of station `s` of either arm (both homes at the
/// origin, `pts[0]`), a travel taking 0.3 s plus the distance, and the clashes of `dense`.
fn on_points(
    b: duet_planner::staams::InstanceBuilder,
    pts: Vec<[f64; 2]>,
    dense: Dense,
) -> duet_planner::staams::Instance {
    let travel = move |_: usize, f: usize, t: usize| {
        let (x, y) = (pts[f], pts[t]);
        0.3 + ((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2)).sqrt()
    };
    b.build(travel, std::sync::Arc::new(dense)).unwrap()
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
    on_points(
        b,
        pts,
        Dense {
            seed,
            p,
            calm_storage: false,
        },
    )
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
            if bound_below_optimum(&inst, seed, p).is_some() {
                seen += 1;
            }
        }
    }
    assert!(seen >= 30, "only {seen} boards had a plan");
}

/// The brute-force optimum of `inst` (board `seed`, clash share `p`) and its static bound,
/// checked to be no higher; `None` where no plan exists.
fn bound_below_optimum(
    inst: &duet_planner::staams::Instance,
    seed: u64,
    p: f64,
) -> Option<(f64, f64)> {
    let bf = brute_force(inst)?;
    let lb = Bounds::new(inst).lower_bound;
    assert!(
        lb <= bf + 1e-6,
        "seed {seed} p {p}: bound {lb} > optimum {bf}"
    );
    Some((bf, lb))
}

/// A crowded board's brute-force optimum, static bound (checked to stay below it) and
/// parallel bound (clashes relaxed), when the board has a plan.
fn crowded_bounds(seed: u64, p: f64, calm_storage: bool) -> Option<(f64, f64, f64)> {
    let inst = crowded(seed, p, calm_storage);
    let (bf, lb) = bound_below_optimum(&inst, seed, p)?;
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
            let Some((bf, lb)) = bound_below_optimum(&inst, seed, p) else {
                continue;
            };
            seen += 1;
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
