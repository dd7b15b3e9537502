//! The tables against brute force, and the split against every split.

#![allow(clippy::unwrap_used)]

use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::super::super::instance::{ArmId, HOME, Instance, StationId};
use super::super::Bounds;
use super::{
    Aim, EAGER_UP_TO, TABLE_BYTES, TABLE_WIDTH, TOURS_UP_TO, TourBuild, Tours, beside_seconds,
    likeliest, predecessors,
};
use crate::staams::{Generated, GeneratorConfig, generate};

/// The generated board of `tasks` tasks and `seed`.
fn board(tasks: usize, seed: u64) -> Generated {
    generate(&GeneratorConfig {
        tasks,
        seed,
        ..GeneratorConfig::default()
    })
    .unwrap()
}

/// Every station chain of `t` on arm `a` with its time from its first station to its
/// last (the actions' durations and the travels between them).
fn chains(inst: &Instance, t: usize, a: ArmId) -> Vec<(StationId, StationId, f64)> {
    let arm = &inst.arms[a];
    let mut out = vec![(usize::MAX, usize::MAX, 0.0)];
    for k in 0..inst.tasks[t].actions.len() {
        let mut next = Vec::new();
        for &(first, last, c) in &out {
            for &s in inst.stations(t, a, k) {
                let hop = if last == usize::MAX {
                    0.0
                } else {
                    arm.travel(last, s)
                };
                let first = if first == usize::MAX { s } else { first };
                next.push((first, s, c + hop + inst.duration(t, k)));
            }
        }
        out = next;
    }
    out
}

/// The least time from `at` through the tasks of `left` and home, over every order
/// the precedences allow and every station chain, tried one by one; with `entry`
/// false the first task's entry travel is left out.
fn brute(inst: &Instance, a: ArmId, pred: &[u32], at: StationId, left: u32, entry: bool) -> f64 {
    let arm = &inst.arms[a];
    if left == 0 {
        return arm.travel(at, HOME);
    }
    let mut best = f64::INFINITY;
    for t in 0..inst.tasks.len() {
        if left >> t & 1 == 0 || pred[t] & left != 0 {
            continue;
        }
        if !inst.can_do(t, a) {
            return f64::INFINITY;
        }
        for (first, last, c) in chains(inst, t, a) {
            let go = if entry { arm.travel(at, first) } else { 0.0 };
            best = best.min(go + c + brute(inst, a, pred, last, left & !(1 << t), true));
        }
    }
    best
}

/// On small generated boards (glue points, bolts from storages, orderings), every
/// entry of both arms' tables is the least over every order and station chain, from
/// home and from every station a task ends at, and never below the tours from the first
/// task's start; and the root bound is the least split.
#[test]
fn the_tables_are_the_least_tours_over_every_order() {
    let mut checked = 0;
    for seed in 0..6u64 {
        let g = board(5, seed);
        let inst = g.instance.metric_closure();
        let tours = Tours::new(&inst).unwrap();
        let pred = predecessors(&inst);
        let n = inst.tasks.len();
        for a in 0..2 {
            let mut from: Vec<StationId> = vec![HOME];
            for t in 0..n {
                if inst.can_do(t, a) {
                    let k = inst.tasks[t].actions.len() - 1;
                    from.extend_from_slice(inst.stations(t, a, k));
                }
            }
            for x in 0..1u32 << n {
                for &s in &from {
                    if !ends_outside(&inst, a, x as usize).contains(&s) {
                        // no arm stands there with `x` still to do: left out
                        continue;
                    }
                    let (g, h) = tours.arm(a, x as usize, s);
                    // the split reads `h` only where the floor is later than the arm is free
                    assert!(
                        h <= g + 1e-9,
                        "seed {seed} arm {a} set {x:b} from {s}: {h} > {g}"
                    );
                    let want = brute(&inst, a, &pred, s, x, true);
                    assert!(
                        (g - want).abs() < 1e-9 || g == want,
                        "seed {seed} arm {a} set {x:b} from {s}: {g} against {want}"
                    );
                    checked += 1;
                }
                let (_, h) = tours.arm(a, x as usize, HOME);
                let want = if x == 0 {
                    0.0
                } else {
                    brute(&inst, a, &pred, HOME, x, false)
                };
                assert!(
                    (h - want).abs() < 1e-9 || h == want,
                    "seed {seed} arm {a} set {x:b} from its first task: {h} against {want}"
                );
            }
        }
        let full = (1u32 << n) - 1;
        let root = (0..=full)
            .map(|x| {
                brute(&inst, 0, &pred, HOME, x, true).max(brute(
                    &inst,
                    1,
                    &pred,
                    HOME,
                    full & !x,
                    true,
                ))
            })
            .fold(f64::INFINITY, f64::min);
        assert!(
            (tours.root() - root).abs() < 1e-9,
            "seed {seed}: root {} against {root}",
            tours.root()
        );
    }
    assert!(checked >= 2000, "{checked} entries");
}

/// Every station an arm can start a split from: home and each task's last stations.
fn ends(inst: &Instance, a: ArmId) -> Vec<StationId> {
    ends_outside(inst, a, 0)
}

/// The stations an arm can stand at with the tasks of `rest` (bit `t`: task `t`) still
/// to do: home and the last stations of the other tasks (a column where only tasks of
/// `rest` end is left out of the tables).
fn ends_outside(inst: &Instance, a: ArmId, rest: usize) -> Vec<StationId> {
    let mut v = vec![HOME];
    for t in 0..inst.tasks.len() {
        if inst.can_do(t, a) && rest >> t & 1 == 0 {
            v.extend_from_slice(inst.stations(t, a, inst.tasks[t].actions.len() - 1));
        }
    }
    v.sort_unstable();
    v.dedup();
    v
}

/// A random state a split can be asked from: the tasks left (none if `none_left`), a
/// station each arm can stand at with them still to do, the arms' times and the floor.
fn random_state(
    inst: &Instance,
    rng: &mut ChaCha8Rng,
    none_left: bool,
) -> (usize, [StationId; 2], [f64; 2], f64) {
    let n = inst.tasks.len();
    let rest = rng.random_range(usize::from(!none_left)..1usize << n);
    let at = [0, 1].map(|a| {
        let e = ends_outside(inst, a, rest);
        e[rng.random_range(0..e.len())]
    });
    let time = [rng.random_range(0.0..8.0), rng.random_range(0.0..8.0)];
    (rest, at, time, rng.random_range(0.0..10.0))
}

/// Tables narrower than the board: every entry is at most the exact tour (checked
/// against enumeration above) and equal to it on the sets of tabled tasks only, and
/// every split from random states, searched out or cut short by its step budget, is at
/// most the exact tables' split.
#[test]
fn narrow_tables_bound_the_exact_tours() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (mut equal, mut below, mut cut) = (0, 0, 0);
    for seed in 0..4u64 {
        let g = board(8, seed);
        let inst = g.instance.metric_closure();
        let n = inst.tasks.len();
        let exact = Tours::new(&inst).unwrap();
        // the tasks likeliest on each arm's side, and every other task: a task left
        // out then lies among the tabled ones
        let likely = [0, 1].map(|a| likeliest(&inst, a, 5));
        for (a, tabled) in likely.iter().enumerate() {
            let doable = (0..n).filter(|&t| inst.can_do(t, a)).count();
            assert_eq!(tabled.len(), doable.min(5), "seed {seed} arm {a}");
        }
        let odd = [0, 1].map(|a| (a..n).step_by(2).collect::<Vec<_>>());
        for (way, tabled) in [likely, odd].into_iter().enumerate() {
            let narrow =
                Tours::with_tabled(&inst, tabled.clone(), &AtomicBool::new(false)).unwrap();
            for (a, own) in tabled.iter().enumerate() {
                let inside = own.iter().fold(0usize, |m, &t| m | 1 << t);
                for x in 0..1usize << n {
                    for &s in &ends(&inst, a) {
                        let (g, h) = narrow.arm(a, x, s);
                        let (eg, eh) = exact.arm(a, x, s);
                        assert!(
                            g <= eg + 1e-9 && h <= eh + 1e-9,
                            "seed {seed} way {way} arm {a} set {x:b} from {s}: {g}, {h} above {eg}, {eh}"
                        );
                        if x & !inside == 0 {
                            assert!(
                                (g == eg || (g - eg).abs() < 1e-9)
                                    && (h == eh || (h - eh).abs() < 1e-9),
                                "seed {seed} arm {a} set {x:b}: {g}, {h} against {eg}, {eh}"
                            );
                            equal += 1;
                        } else if g < eg - 1e-9 {
                            below += 1;
                        }
                    }
                }
            }
            for _ in 0..200 {
                let rest = rng.random_range(0..1usize << n);
                let at = [0, 1].map(|a| {
                    let e = ends_outside(&inst, a, rest);
                    e[rng.random_range(0..e.len())]
                });
                let time = [rng.random_range(0.0..8.0), rng.random_range(0.0..8.0)];
                let floor = rng.random_range(0.0..10.0);
                let want = exact.split(rest, at, time, floor, Aim::EXACT);
                let got = narrow.split(rest, at, time, floor, Aim::EXACT);
                assert!(
                    got <= want + 1e-9,
                    "seed {seed} way {way} set {rest:b}: {got} above {want}"
                );
                let short = exact.split_within(rest, at, time, floor, Aim::EXACT, 3);
                assert!(
                    short <= want + 1e-9,
                    "seed {seed} set {rest:b}: cut short {short} above {want}"
                );
                if short < want - 1e-9 {
                    cut += 1;
                }
            }
        }
    }
    // the narrow tables do leave something out, and the budget does cut searches short
    assert!(equal > 1000 && below > 1000, "{equal} equal, {below} below");
    assert!(cut > 50, "{cut} cut short");
}

/// At random task sets, arm positions an arm can stand at with them still to do, times
/// and floors, the split's branch and bound gives the least over every split tried one by
/// one, and with a `stop` it ends at or below `stop` only where the least is there too; a
/// position no arm can stand at gives no bound.
#[test]
fn the_split_is_the_least_over_every_split() {
    let g = board(9, 3);
    let inst = g.instance.metric_closure();
    let tours = Tours::new(&inst).unwrap();
    let n = inst.tasks.len();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..300 {
        let (rest, at, time, floor) = random_state(&inst, &mut rng, true);
        let end = |a: usize, x: usize| {
            let (g, h) = tours.arm(a, x, at[a]);
            if x == 0 {
                time[a] + g
            } else {
                (time[a] + g).max(floor + h)
            }
        };
        let mut want = f64::INFINITY;
        let mut x = rest;
        loop {
            want = want.min(end(0, x).max(end(1, rest ^ x)));
            if x == 0 {
                break;
            }
            x = (x - 1) & rest;
        }
        let got = tours.split(rest, at, time, floor, Aim::EXACT);
        assert!(
            (got - want).abs() < 1e-9,
            "set {rest:b}: {got} against {want}"
        );
        let stop = want + rng.random_range(-2.0..2.0);
        let aim = Aim {
            stop,
            cap: f64::INFINITY,
        };
        let early = tours.split(rest, at, time, floor, aim);
        assert!(
            early >= want - 1e-9,
            "set {rest:b}: {early} below the least {want}"
        );
        if early > stop + 1e-9 {
            assert!(
                (early - want).abs() < 1e-9,
                "set {rest:b}: {early} against {want}"
            );
        }
        let cap = want + rng.random_range(-2.0..2.0);
        let aim = Aim {
            stop: f64::NEG_INFINITY,
            cap,
        };
        let capped = tours.split(rest, at, time, floor, aim);
        assert!(
            (capped - want.min(cap)).abs() < 1e-9,
            "set {rest:b}: {capped} capped at {cap} against {want}"
        );
    }
    // No arm stands where only tasks still to do end: the tables leave those columns out,
    // and the split gives no bound from there.
    let all = (1usize << n) - 1;
    let nowhere = ends(&inst, 0).into_iter().find(|&s| s != HOME).unwrap();
    let v = tours.split(all, [nowhere, HOME], [0.0; 2], 0.0, Aim::EXACT);
    assert_eq!(
        v,
        f64::NEG_INFINITY,
        "from {nowhere} with every task left: {v}"
    );
}

/// Beyond [`EAGER_UP_TO`] tasks the bounds leave the tables out, and
/// [`Bounds::add_tours`] builds them only where their estimated time fits half of what is
/// left and they fit the memory given: then the bound rises to their root.
#[test]
fn tables_beyond_the_eager_width_come_only_where_their_time_fits() {
    let g = board(EAGER_UP_TO + 1, 2);
    let closed = g.instance.metric_closure();
    let mut bounds = Bounds::with_closure(&g.instance, &closed, None);
    assert!(bounds.tours.is_none());
    let before = bounds.lower_bound;
    let need = Tours::build_seconds(&closed, TABLE_WIDTH).unwrap();
    assert!(need > 0.0 && need.is_finite(), "{need} s");
    bounds.add_tours(&closed, 1.9 * need, TABLE_BYTES);
    assert!(
        bounds.tours.is_none(),
        "built in less than twice its estimate"
    );
    let bytes = Tours::bytes(&closed, TABLE_WIDTH);
    assert!(bytes > 1e6, "{bytes} bytes");
    bounds.add_tours(&closed, 2.1 * need, bytes as u64 - 1);
    assert!(
        bounds.tours.is_none(),
        "built in less memory than they take"
    );
    assert_eq!(bounds.lower_bound, before);
    bounds.add_tours(&closed, 2.1 * need, bytes.ceil() as u64);
    let root = Tours::new(&closed).unwrap().root();
    assert!(bounds.tours.is_some());
    assert_eq!(bounds.lower_bound, before.max(root));
    assert!(
        root > before,
        "{root} against {before}: the tables lift this board's bound"
    );
    let mut more = g.instance.clone();
    more.tasks
        .extend(more.tasks[..TOURS_UP_TO + 1 - more.tasks.len()].to_vec());
    assert!(
        Tours::build_seconds(&more, TABLE_WIDTH).is_none(),
        "beyond {TOURS_UP_TO} tasks"
    );
}

/// A solve builds the widest tables whose time fits: on a board of [`TOURS_UP_TO`] tasks
/// every task a table when any time does, the default width where only its time does,
/// none where no time does; each task more costs more time. The root bound never falls as
/// a table widens (a task left out adds only its margin where its tours would count).
#[test]
fn the_widest_tables_whose_time_fits_are_built() {
    let g = board(TOURS_UP_TO, 1);
    let closed = g.instance.metric_closure();
    let est = |w| Tours::build_seconds(&closed, w).unwrap();
    assert!(est(TABLE_WIDTH) < est(TABLE_WIDTH + 1) && est(TABLE_WIDTH + 1) < est(TOURS_UP_TO));
    assert_eq!(
        Tours::widest(&closed, |_| true).map(|c| c.width),
        Some(TOURS_UP_TO)
    );
    let narrow = est(TABLE_WIDTH);
    assert_eq!(
        Tours::widest(&closed, |c| c.seconds <= narrow).map(|c| (c.width, c.seconds)),
        Some((TABLE_WIDTH, narrow))
    );
    assert_eq!(Tours::widest(&closed, |_| false), None);
    let mut more = g.instance.clone();
    more.tasks.push(more.tasks[0].clone());
    assert_eq!(Tours::widest(&more.metric_closure(), |_| true), None);
    // the root over widths 8 to 12 of a 12-task board
    let g = board(12, 1);
    let closed = g.instance.metric_closure();
    let roots: Vec<f64> = (8..=12)
        .map(|w| {
            Tours::with_width(&closed, w, &AtomicBool::new(false))
                .unwrap()
                .root()
        })
        .collect();
    assert!(
        roots.windows(2).all(|r| r[0] <= r[1] + 1e-9) && roots[0] < roots[4] - 1e-6,
        "{roots:?}"
    );
}

/// The tables built on their own thread (waited for with no deadline, or with one) are
/// those built in place; a build told to stop gives none, and one dropped unfinished
/// leaves no thread behind.
#[test]
fn a_build_beside_gives_the_same_tables_or_stops() {
    let g = board(12, 3);
    let closed = g.instance.metric_closure();
    let here = Tours::new(&closed).unwrap();
    let far = Instant::now() + Duration::from_secs(3600);
    // waited for with no deadline
    let there = TourBuild::start(&closed, TABLE_WIDTH)
        .unwrap()
        .finish_by(None)
        .unwrap();
    assert_eq!(here.root(), there.root());
    for (a, b) in here.arms.iter().zip(&there.arms) {
        assert_eq!(a.g[..], b.g[..]);
        assert_eq!(a.h[..], b.h[..]);
    }
    assert!(Tours::with_width(&closed, TABLE_WIDTH, &AtomicBool::new(true)).is_none());
    drop(TourBuild::start(&closed, TABLE_WIDTH).unwrap());
    // 16 tasks, a build of 0.1 s or more: not done at once, and stopped within 4096 sets
    let big = board(EAGER_UP_TO, 3).instance.metric_closure();
    assert!(
        TourBuild::start(&big, TABLE_WIDTH)
            .unwrap()
            .finish_by(Some(Instant::now()))
            .is_none(),
        "not done at once"
    );
    let mut bounds = Bounds::with_closure(&g.instance, &closed, None);
    assert!(
        bounds.tours.is_some(),
        "12 tasks: built with the other bounds"
    );
    assert!(
        bounds.start_tours(&closed, |_| true).is_none(),
        "built already"
    );
    bounds.tours = None;
    let build = bounds.start_tours(&closed, |_| true).unwrap();
    bounds.finish_tours(build, Some(far));
    assert!(bounds.tours.is_some());
    assert_eq!(bounds.lower_bound.max(here.root()), bounds.lower_bound);
}

/// The root bound searches every split: on this 18-task board (each arm's table leaves
/// out none, its splits near ties) a search cut at the node bound's step budget stopped
/// at 10.07 s, under half of the least split (26.64 s).
#[test]
fn the_root_is_the_least_over_every_split() {
    let g = board(18, 7);
    let inst = g.instance.metric_closure();
    let tours = Tours::new(&inst).unwrap();
    let all = (1usize << inst.tasks.len()) - 1;
    let end = |a: usize, x: usize| {
        let (g, h) = tours.arm(a, x, HOME);
        if x == 0 { g } else { g.max(h) }
    };
    let want = (0..=all)
        .map(|x| end(0, x).max(end(1, all ^ x)))
        .fold(f64::INFINITY, f64::min);
    assert!(want > 26.0, "{want}");
    let got = tours.root();
    assert!((got - want).abs() < 1e-9, "{got} against {want}");
}

/// A build beside busy threads: at its share of the cores while they run, alone after.
#[test]
fn a_build_beside_busy_threads_slows_while_they_run() {
    // two busy threads on two cores: two thirds of a core each
    assert!((beside_seconds(0.2, 0.5, 2, 2) - 0.3).abs() < 1e-12);
    assert!((beside_seconds(0.6, 0.5, 2, 2) - (0.5 + 0.6 - 0.5 * 2.0 / 3.0)).abs() < 1e-12);
    // enough cores: full speed
    assert!((beside_seconds(0.6, 0.5, 2, 4) - 0.6).abs() < 1e-12);
    assert!((beside_seconds(0.6, 0.0, 2, 2) - 0.6).abs() < 1e-12);
}

/// A task adds at least its margin to every tour of the exact tables: from every station
/// a tour can start at, through every set with the task and without it (its `own`
/// margin where the start is home or a task that need not follow it, else its `any`
/// one). The margins are worth having: on the generated boards they average more than
/// the processing less the straight travel across the task, which is all a tour must add
/// on metric travel alone.
#[test]
fn a_task_adds_its_margin_to_every_tour() {
    let (mut checked, mut own_used) = (0, 0);
    let (mut margins, mut floors) = (0.0, 0.0);
    for seed in 0..3 {
        let g = board(12, seed);
        let inst = g.instance.metric_closure();
        let tours = Tours::new(&inst).unwrap();
        let n = inst.tasks.len();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        for a in 0..2 {
            let arm = &tours.arms[a];
            for t in 0..n {
                if !inst.can_do(t, a) {
                    assert!(arm.margins.own[t].is_infinite(), "task {t} on arm {a}");
                    continue;
                }
                let floor = chains(&inst, t, a)
                    .iter()
                    .map(|&(e, x, p)| (p - inst.arms[a].travel(e, x)).max(0.0))
                    .fold(f64::INFINITY, f64::min);
                assert!(arm.margins.any[t] >= floor - 1e-9, "task {t} arm {a}");
                assert!(arm.margins.any[t] <= arm.margins.own[t] + 1e-9);
                margins += arm.margins.own[t];
                floors += floor;
            }
            for s in ends(&inst, a) {
                let c = arm.col[s] as usize;
                let col = arm.column(s).unwrap();
                for _ in 0..200 {
                    let x = rng.random_range(0..1usize << n);
                    for t in (0..n).filter(|&t| x >> t & 1 == 0 && inst.can_do(t, a)) {
                        let m = arm.margins.of(t, c);
                        if m == arm.margins.own[t] && m > arm.margins.any[t] {
                            own_used += 1;
                        }
                        let (with, without) = (col[x | 1 << t], col[x]);
                        assert!(
                            with >= without + m - 1e-9,
                            "seed {seed} arm {a} from {s}, set {x:b} + task {t}: \
                             {with} below {without} + {m}"
                        );
                        checked += 1;
                    }
                }
            }
        }
    }
    assert!(
        checked > 10_000 && own_used > 1000,
        "{checked} checked, {own_used} own"
    );
    assert!(
        margins > floors + 0.1 * 12.0 * 6.0,
        "margins {margins} against floors {floors}"
    );
}

/// The split never falls as an arm is free later or the floor rises: what lets the branch
/// and bound keep a state the tours pruned as a proof for every later state with the same
/// tasks left and stations (`exact/proofs.rs`).
#[test]
fn the_split_grows_with_time_and_floor() {
    let g = board(10, 6);
    let inst = g.instance.metric_closure();
    let tours = Tours::new(&inst).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    let mut rose = 0;
    for _ in 0..300 {
        let (rest, at, time, floor) = random_state(&inst, &mut rng, false);
        let v = tours.split(rest, at, time, floor, Aim::EXACT);
        let a = rng.random_range(0..2);
        let mut later = time;
        later[a] += rng.random_range(0.0..3.0);
        let higher = floor + rng.random_range(0.0..3.0);
        let w = tours.split(rest, at, later, higher, Aim::EXACT);
        assert!(w >= v - 1e-9, "set {rest:b}: {w} below {v}");
        if w > v + 1e-9 {
            rose += 1;
        }
    }
    assert!(rose > 100, "{rose} rose");
}

/// Beyond 20 tasks (up to [`TOURS_UP_TO`]) the tables hold some of the tasks: they are
/// built, and their root stays below a plan of the board (the plan from the
/// earliest-completion construction, timed with its clashes: no shorter than the optimum
/// without them, which the root bounds); one task more and none are built.
#[test]
fn tables_of_some_tasks_hold_beyond_20_tasks() {
    use crate::staams::{Rule, construct, evaluate};
    for n in [21, TOURS_UP_TO] {
        let g = board(n, 1);
        let closed = g.instance.metric_closure();
        let tours = Tours::with_width(&closed, 10, &AtomicBool::new(false));
        let root = tours.map(|t| t.root()).unwrap();
        let plan = construct(&g.instance, Rule::EarliestCompletion, None).unwrap();
        let makespan = evaluate(&g.instance, &plan).unwrap().schedule.makespan;
        let load = Bounds::with_closure(&g.instance, &closed, None).lower_bound;
        assert!(
            root > 0.5 * load && root <= makespan + 1e-9,
            "{n} tasks: root {root}, load bound {load}, a plan {makespan}"
        );
    }
    let g = board(TOURS_UP_TO + 1, 1);
    let closed = g.instance.metric_closure();
    assert!(Tours::with_width(&closed, 10, &AtomicBool::new(false)).is_none());
}
