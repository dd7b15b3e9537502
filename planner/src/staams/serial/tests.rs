//! Tests of the serial bound on small hand-built instances: strictly serial arms, chains
//! across the arms, what an overlap reaches, and arms that never clash.

use std::sync::Arc;

use super::*;
use crate::staams::clash::Occupancy;
use crate::staams::{ActionSpec, ClashOracle, InstanceBuilder, SolveOptions, solve, validate};

/// Everything away from home clashes, except the listed pairs.
struct Serial(Vec<(Occupancy, Occupancy)>);

impl ClashOracle for Serial {
    fn clash(&self, a: Occupancy, b: Occupancy) -> bool {
        a != Occupancy::Dwell(HOME) && b != Occupancy::Dwell(HOME) && !self.0.contains(&(a, b))
    }
}

/// Every station but home, for both arms.
fn everywhere(inst: &Instance) -> [Vec<bool>; 2] {
    [0, 1].map(|a| {
        (0..inst.arms[a].stations.len())
            .map(|s| s != HOME)
            .collect()
    })
}

/// Two glue points 1 s from home and from each other, 2 s of glue each.
fn two_points(oracle: Serial) -> Instance {
    two_points_with(Arc::new(oracle))
}

/// [`two_points`] with any oracle.
fn two_points_with(oracle: Arc<dyn ClashOracle>) -> Instance {
    two_points_travel(oracle, 1.0)
}

/// [`two_points_with`], the points `hop` seconds apart.
fn two_points_travel(oracle: Arc<dyn ClashOracle>, hop: f64) -> Instance {
    let mut b = InstanceBuilder::new();
    let arms = [b.arm("left"), b.arm("right")];
    let locs = [b.location("loc_1", None), b.location("loc_2", None)];
    for a in arms {
        for l in locs {
            b.station(a, l);
        }
    }
    for (i, l) in locs.into_iter().enumerate() {
        b.task(
            &format!("o{}", i + 1),
            vec![],
            vec![ActionSpec::new("glue", None, vec![l])],
        );
    }
    let travel = move |_, f: StationId, t: StationId| {
        if f == HOME || t == HOME { 1.0 } else { hop }
    };
    b.build(travel, oracle).unwrap()
}

/// Where every overlap clashes (the arms strictly serial), the exact tours count the
/// load at least as well as its Held–Karp bound, better on some boards, and never
/// above a plan of both arms the solver finds.
#[test]
fn exact_tours_bound_a_serial_load_at_least_as_well_as_held_karp() {
    let (mut better, mut both) = (0, 0);
    for seed in 0..8u64 {
        let g = crate::staams::generate(&crate::staams::GeneratorConfig {
            tasks: 5 + seed as usize % 3,
            seed,
            ..crate::staams::GeneratorConfig::default()
        })
        .unwrap();
        let inst = g.instance.with_clash(Arc::new(Serial(vec![])));
        let o = overlap(&inst, &everywhere(&inst), STATES).unwrap();
        let shares = o.uniform(1.0);
        let topo = crate::staams::topo_order(&inst).unwrap();
        let never = super::super::bounds::never_next(&inst, &topo);
        let held_karp = load(&inst, &never, None, &shares).unwrap();
        let tours = tour_load(&inst, &shares, (10.0, 1e9)).unwrap();
        assert!(
            tours >= held_karp - 1e-6,
            "seed {seed}: {tours} < {held_karp}"
        );
        better += usize::from(tours > held_karp + 0.01);
        // work limits: the same plans on any machine
        let opts = SolveOptions {
            move_limit: Some(2_000),
            node_limit: Some(20_000),
            ..SolveOptions::default()
        };
        let out = solve(&inst, &opts, &mut |_| {}).unwrap();
        validate(&inst, &out.schedule).unwrap();
        // (the bound is of the plans where both arms work; the brute-force tests of
        // `tests/staams_serial.rs` hold the whole bound against the optimum)
        if out.schedule.sequences.arms.iter().all(|s| !s.is_empty()) {
            both += 1;
            assert!(
                out.makespan >= tours - 1e-6,
                "seed {seed}: plan {} < {tours}",
                out.makespan
            );
        }
    }
    assert!(better > 0, "the tours never counted more than Held-Karp");
    assert!(both > 0, "no plan used both arms");
}

#[test]
fn strictly_serial_arms_are_proven_no_faster_than_one_arm() {
    // In parallel each arm would take 4 s; serially two arms take 8 s and one arm 7 s.
    let inst = two_points(Serial(vec![]));
    let o = overlap(&inst, &everywhere(&inst), STATES).unwrap();
    assert!(
        [0, 1]
            .iter()
            .flat_map(|&a| o.dwell(a).into_iter().chain(o.travel(a)))
            .all(|x| !x)
    );
    let out = solve(&inst, &SolveOptions::default(), &mut |_| {}).unwrap();
    validate(&inst, &out.schedule).unwrap();
    assert!((out.makespan - 7.0).abs() < 1e-9, "{}", out.makespan);
    assert!(out.optimal, "bound {}", out.lower_bound);
}

/// Three glue points 1 s from home and from each other, 2 s of glue each, in a chain
/// `o1 ≺ o2 ≺ o3`: `o1` and `o3` on arm 0 only, `o2` on arm 1 only.
fn a_chain_across_the_arms(oracle: Serial) -> Instance {
    let mut b = InstanceBuilder::new();
    let arms = [b.arm("left"), b.arm("right")];
    let locs = [1, 2, 3].map(|i| b.location(&format!("loc_{i}"), None));
    for a in arms {
        for l in locs {
            b.station(a, l);
        }
    }
    let tasks: Vec<TaskId> = [0, 1, 0]
        .into_iter()
        .zip(locs)
        .enumerate()
        .map(|(i, (a, l))| {
            b.task_on(
                &format!("o{}", i + 1),
                vec![arms[a]],
                vec![ActionSpec::new("glue", Some([2.0, 2.0]), vec![l])],
            )
        })
        .collect();
    b.precedence(vec![tasks[0]], vec![tasks[1]], None);
    b.precedence(vec![tasks[1]], vec![tasks[2]], None);
    b.build(|_, _, _| 1.0, Arc::new(oracle)).unwrap()
}

#[test]
fn a_chain_across_arms_that_take_turns_costs_a_second_excursion() {
    // Strictly serial: arm 0 glues o1 (1-3 s) and goes home (4 s), arm 1 does o2 (4-8
    // s), arm 0 goes out again for o3 (8-12 s). Arm 0's tour o1 → o3 alone is 7 s,
    // arm 1's 4 s: the load without the turns says 11 s, where going home between o1
    // and o3 adds 1 + 1 - 1 s.
    let inst = a_chain_across_the_arms(Serial(vec![]));
    let topo = crate::staams::topo_order(&inst).unwrap();
    let never = super::super::bounds::never_next(&inst, &topo);
    let lb = bound(&inst, &never, None, STATES, 1 << 30).unwrap();
    assert!((lb - 12.0).abs() < 1e-6, "{lb}");
    let o = overlap(&inst, &everywhere(&inst), STATES).unwrap();
    let mut shares = o.uniform(1.0);
    assert!(shares.turns.is_some());
    shares.turns = None;
    let without = tour_load(&inst, &shares, (10.0, 1e9)).unwrap();
    assert!((without - 11.0).abs() < 1e-6, "{without}");
    let out = solve(&inst, &SolveOptions::default(), &mut |_| {}).unwrap();
    validate(&inst, &out.schedule).unwrap();
    assert!((out.makespan - 12.0).abs() < 1e-9, "{}", out.makespan);
    assert!(out.optimal);
    // Where arm 1 may go to o2, glue it and come back while arm 0 stays at o1 or o3,
    // arm 0 may do both on one excursion: no turns are counted, and the bound stays
    // below the plan (arm 1 out at 2 s while arm 0 glues o1, back at 6 s; arm 0 to o3
    // and home by 10 s).
    let arm1 = [
        Occupancy::Travel(HOME, 2),
        Occupancy::Dwell(2),
        Occupancy::Travel(2, HOME),
    ];
    let d: Vec<_> = [1, 3]
        .iter()
        .flat_map(|&s| arm1.map(|o| (Occupancy::Dwell(s), o)))
        .collect();
    let inst = a_chain_across_the_arms(Serial(d));
    let lb = bound(&inst, &never, None, STATES, 1 << 30).unwrap();
    let out = solve(&inst, &SolveOptions::default(), &mut |_| {}).unwrap();
    validate(&inst, &out.schedule).unwrap();
    assert!(out.makespan < 12.0 - 1e-6, "{}", out.makespan);
    assert!(lb <= out.makespan + 1e-9, "{lb} against {}", out.makespan);
}

#[test]
fn an_overlap_reaches_only_what_its_clash_free_pairs_allow() {
    // Arm 1 may dwell at station 1 while arm 0 travels home → 2, dwells at 2 and
    // travels back home: that excursion of arm 0 is the only overlap.
    let d1 = Occupancy::Dwell(1);
    let inst = two_points(Serial(vec![
        (Occupancy::Travel(HOME, 2), d1),
        (Occupancy::Dwell(2), d1),
        (Occupancy::Travel(2, HOME), d1),
    ]));
    let o = overlap(&inst, &everywhere(&inst), STATES).unwrap();
    assert_eq!(o.dwell(0), vec![false, false, true]);
    assert_eq!(o.dwell(1), vec![false, true, false]);
    let n = 3;
    let travels: Vec<(usize, usize)> = (0..n * n)
        .filter(|&k| o.travel(0)[k])
        .map(|k| (k / n, k % n))
        .collect();
    assert_eq!(travels, vec![(HOME, 2), (2, HOME)]);
    assert!(o.travel(1).iter().all(|x| !x));
    // Arm 1 glues at 1 (1–3 s) while arm 0 goes to 2 and back (1–5 s); arm 1 may leave
    // only then: 6 s, against 7 s for one arm. The bound is exactly that: 4 + 4 s of work
    // and travel, less arm 1's 2 s that may overlap. (The decoder used to send arm 0 out
    // first, parking it where arm 1 could not start, and found 7 s.)
    let lb = crate::staams::Bounds::new(&inst).lower_bound;
    assert!((lb - 6.0).abs() < 1e-9, "{lb}");
    let out = solve(&inst, &SolveOptions::default(), &mut |_| {}).unwrap();
    validate(&inst, &out.schedule).unwrap();
    assert!((out.makespan - 6.0).abs() < 1e-9, "{}", out.makespan);
    assert!(out.optimal, "bound {}", out.lower_bound);
}

/// Every travel in thirds; away from home everything clashes with everything, except
/// the first third of a travel out of home and the last third of one into home.
struct HomeThirds;

const THIRDS: [crate::staams::PartTiming; 3] = [
    crate::staams::PartTiming {
        from: 0.0,
        to: 1.0 / 3.0,
    },
    crate::staams::PartTiming {
        from: 1.0 / 3.0,
        to: 2.0 / 3.0,
    },
    crate::staams::PartTiming {
        from: 2.0 / 3.0,
        to: 1.0,
    },
];

/// Part `k` of `o` is near home, clear of the other arm.
fn clear(o: Occupancy, k: usize) -> bool {
    match o {
        Occupancy::Travel(HOME, _) => k == 0,
        Occupancy::Travel(_, HOME) => k == 2,
        Occupancy::Travel(..) | Occupancy::Dwell(_) => false,
    }
}

impl ClashOracle for HomeThirds {
    fn clash(&self, a: Occupancy, b: Occupancy) -> bool {
        a != Occupancy::Dwell(HOME) && b != Occupancy::Dwell(HOME)
    }

    fn travel_parts(
        &self,
        _arm: usize,
        from: StationId,
        to: StationId,
    ) -> &[crate::staams::PartTiming] {
        if from == to { &[] } else { &THIRDS }
    }

    fn clash_part(&self, a: Occupancy, ka: usize, b: Occupancy, kb: usize) -> bool {
        self.clash(a, b) && !clear(a, ka) && !clear(b, kb)
    }
}

#[test]
fn the_first_way_out_of_home_and_the_last_way_in_are_no_overlap() {
    // Both arms: out 1 s, glue 2 s, home 1 s each, of which only the third of a travel
    // next to home may overlap the other arm. The cover of the overlaps is those
    // thirds (4/3 s in all, so 8 - 4/3 = 6.67 s), but while the arm that leaves first
    // is in its first third, the other is at home or in its own first third, which the
    // cover counts twice, and the same at the end: 2/3 s more, 7.33 s, which is the
    // best plan with both arms (one glues, the other leaves as the first comes home).
    // With a 3 s hop between the points one arm takes 1 + 2 + 3 + 2 + 1 = 9 s, and the
    // two-arm plan is proven at the bound; with a 1 s hop (7 s) the one-arm plan.
    for (hop, best) in [(3.0, 22.0 / 3.0), (1.0, 7.0)] {
        let inst = two_points_travel(Arc::new(HomeThirds), hop);
        let serial = crate::staams::Bounds::new(&inst).serial;
        assert!(
            serial.is_some_and(|s| (s - 22.0 / 3.0).abs() < 1e-9),
            "{serial:?}"
        );
        let out = solve(&inst, &SolveOptions::default(), &mut |_| {}).unwrap();
        validate(&inst, &out.schedule).unwrap();
        assert!((out.makespan - best).abs() < 1e-9, "{}", out.makespan);
        assert!(out.optimal, "bound {}", out.lower_bound);
    }
}

/// Only the two arms at the same tray slot clash.
struct SameSlot;

impl ClashOracle for SameSlot {
    fn clash(&self, a: Occupancy, b: Occupancy) -> bool {
        a == b && matches!(a, Occupancy::Dwell(2 | 3))
    }
}

#[test]
fn a_region_no_task_needs_adds_no_slack() {
    // Two glue points in a tray; the workpiece's one location (the board region) is
    // 5 s away and no task needs it. Each arm glues one: 1 + 2 + 1 = 4 s. The arms
    // need never come into the board region, so its ways in and out are no slack (they
    // would claim 10 s).
    let mut b = InstanceBuilder::new();
    let arms = [b.arm("left"), b.arm("right")];
    let far = b.location("loc_far", None);
    let slots = [
        b.location("tray_1", Some("tray")),
        b.location("tray_2", Some("tray")),
    ];
    for a in arms {
        b.station(a, far);
        for l in slots {
            b.station(a, l);
        }
    }
    for (i, l) in slots.into_iter().enumerate() {
        b.task(
            &format!("o{}", i + 1),
            vec![],
            vec![ActionSpec::new("glue", None, vec![l])],
        );
    }
    // stations: home, the far one (1), the tray's (2, 3)
    let travel = |_, f: StationId, t: StationId| if f == 1 || t == 1 { 5.0 } else { 1.0 };
    let inst = b.build(travel, Arc::new(SameSlot)).unwrap();
    let lb = crate::staams::Bounds::new(&inst).lower_bound;
    assert!(lb <= 4.0 + 1e-9, "{lb}");
    let out = solve(&inst, &SolveOptions::default(), &mut |_| {}).unwrap();
    validate(&inst, &out.schedule).unwrap();
    assert!((out.makespan - 4.0).abs() < 1e-9, "{}", out.makespan);
    assert!(out.optimal, "bound {}", out.lower_bound);
}

#[test]
fn arms_that_never_clash_claim_nothing_beyond_the_parallel_bound() {
    // No clash at all: every pair is reachable, each arm's overlap set is everything.
    let mut all = Vec::new();
    for f in 0..3 {
        for t in 0..3 {
            let o0 = if f == t {
                Occupancy::Dwell(f)
            } else {
                Occupancy::Travel(f, t)
            };
            for g in 0..3 {
                for u in 0..3 {
                    let o1 = if g == u {
                        Occupancy::Dwell(g)
                    } else {
                        Occupancy::Travel(g, u)
                    };
                    all.push((o0, o1));
                }
            }
        }
    }
    let inst = two_points(Serial(all));
    let out = solve(&inst, &SolveOptions::default(), &mut |_| {}).unwrap();
    assert!((out.makespan - 4.0).abs() < 1e-9, "{}", out.makespan);
    assert!(out.optimal);
}

/// An instance's own oracle, counting the questions it is asked.
struct Counting {
    inner: Instance,
    asked: std::sync::atomic::AtomicUsize,
}

impl ClashOracle for Counting {
    fn clash(&self, a: Occupancy, b: Occupancy) -> bool {
        self.asked
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        self.inner.clash_oracle().clash(a, b)
    }
}

/// Where the arms overlap freely (on a generated board nearly every way into the region
/// can start an overlap, and the search gives up), that is known from each way in's first
/// free pair: 239 questions to the oracle on 14-task board 1. The search looked at every
/// pair of every way in first (1.1 million on board 6, 0.1 s of a 1 s solve), which asked
/// the oracle 145 401 questions on board 1, and then gave up.
#[test]
fn arms_that_overlap_freely_are_given_up_on_after_a_few_questions() {
    use crate::staams::generate::{GeneratorConfig, generate};
    for seed in [1, 6] {
        let g = generate(&GeneratorConfig {
            tasks: 14,
            seed,
            ..GeneratorConfig::default()
        })
        .unwrap();
        let counting = Arc::new(Counting {
            inner: g.instance.clone(),
            asked: std::sync::atomic::AtomicUsize::new(0),
        });
        let inst = g.instance.with_clash(counting.clone());
        assert!(
            overlap(&inst, &everywhere(&inst), STATES).is_none(),
            "seed {seed}"
        );
        let asked = counting.asked.load(std::sync::atomic::Ordering::Relaxed);
        assert!(asked < 20_000, "seed {seed}: {asked} questions");
    }
}
