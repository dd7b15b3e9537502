//! A bound for cells where the arms' bodies leave little room to work at the same time.
//!
//! Let `W_x` be the instants at which arm `x` works or travels (never at home: no action is
//! at home). Both fit in `[0, makespan]`, so `makespan >= |W_0| + |W_1| - |W_0 ∩ W_1|`.
//! While both arms work or travel, both are away from home, in one *overlap*: a maximal
//! interval with both arms away. An overlap starts when one arm leaves home (travels
//! `home → q`) while the other is away, and it evolves one occupancy change at a time
//! (dwell → travel out of it, travel → dwell at, or travel on from, its end), every pair
//! along the way clash-free. [`overlap`] collects every pair of occupancies reachable that
//! way; the occupancies of arm `x` in them are its *overlap set* `O_x`. So
//! `|W_0 ∩ W_1| <= w_x(O_x)`, the time arm `x` works or travels in `O_x`, and
//!
//! `makespan >= |W_0| + |W_1| - w_d(O_d)` for either arm `d`.
//!
//! That is a load in which arm `d`'s travels along `O_d` and its actions at `O_d` stations
//! cost nothing and everything else counts in full, serially. When every departure from
//! home clashes with everything the other arm can do away from home, no overlap exists and
//! the arms are strictly serial; showcases 1 and 2 at the bench are nearly so. The load is
//! bounded like the parallel one ([`super::bounds`]): least processing per task plus a
//! Held–Karp bound on the hops, over the case where both arms work (the single-arm cases
//! are bounded by the caller).
//!
//! The same holds within any *region* (a set of stations per arm, never home): with `W_x`
//! the instants arm `x` works at a region station or travels from or to one, an overlap
//! (both arms in the region) starts when an arm enters the region while the other is in
//! it. Two regions are tried: every station but home, and the workpiece's stations (not
//! the storages), where arms that pick in parallel may still have to take turns on the
//! board.
//!
//! Any set `C` of occupancies meeting every reachable pair works as well as `O_d`: at an
//! instant in `W_0 ∩ W_1` one arm is in `C`, so `|W_0 ∩ W_1| <= w(C)`. Besides the uniform
//! shares above, minimum weight covers (`Overlap::covers`) are tried; the best bound
//! counts. `w(C)` counts some instants that are surely no overlap, or twice: where the
//! first phase of every way into the region and the last of every way out, of both arms,
//! are in `C`, while the arm that comes in first is in its first phase the other is
//! outside or in its own first phase (and likewise backwards from the last way out), so
//! the load adds the least first and the least last phase (`Overlap::slack`); one cover is
//! built with those phases in it for that.
//!
//! The load's Held–Karp bound relaxes how the tasks split between the arms' tours, and
//! where the arms take turns that costs a lot: on the best way of showcase 2 at cell-b
//! (split travels) the Held–Karp load is 42.95 s and the least sum of the two arms' exact
//! tours 47.85 s (all 20 tasks in the tables). So the best way of each region is
//! counted again on both arms' exact tour tables ([`super::bounds::Tours::serial_sum`],
//! the tables built on the way's shares): the least sum, over the splits where both arms
//! work, of each arm's least tour through its part with only the counted shares of its
//! travels and actions.
//! The tables are as wide as their estimated time allows (a tenth of a second per
//! million pairs the caller allows the search); a task they leave out adds what it must
//! add to any tour.
//!
//! A split travel (timed parts, [`super::PartTiming`]) is a chain of occupancies, its
//! *phases* ([`phases`]): cut at every part's window ends, each with the parts that may be
//! occupied in it. Two phases of the arms can be under way at once only where none of
//! their parts clash (what the schedule validator checks), so an overlap follows each arm
//! phase by phase, and a travel counts the shares of its phases outside the cover. The
//! search then runs to millions of pairs: the caller says how many (`states`).

mod bits;
mod cover;
mod overlap;
mod phases;
mod reach;

use std::sync::atomic::AtomicBool;

use super::bounds::{Costs, Tours};
use super::instance::{ArmId, HOME, Instance, StationId, TaskId};
use overlap::{Shares, overlap};

/// Pairs of occupancies an overlap search of split travels reaches before giving up, by
/// default ([`bound`]'s `states`): 0.2-0.35 s on the showcase cells.
pub(crate) const STATES: usize = 2_000_000;

/// Per arm, the least time of every route between two stations that counts on the serial
/// load: arm `a`'s travel `f → t` counts `shares.travel[a][f * n + t]` of its time. Legs
/// are the instance's own (unclosed) travels, closed here under stops (Floyd–Warshall).
fn serial_travel(inst: &Instance, shares: &Shares) -> Vec<Vec<f64>> {
    (0..inst.arms.len())
        .map(|a| {
            let arm = &inst.arms[a];
            let n = arm.stations.len();
            let mut d = vec![0.0; n * n];
            for f in 0..n {
                for t in 0..n {
                    d[f * n + t] = if f == t {
                        0.0
                    } else {
                        shares.travel[a][f * n + t] * arm.travel(f, t)
                    };
                }
            }
            for k in 0..n {
                for f in 0..n {
                    let dfk = d[f * n + k];
                    if !dfk.is_finite() {
                        continue;
                    }
                    for t in 0..n {
                        let via = dfk + d[k * n + t];
                        if via < d[f * n + t] {
                            d[f * n + t] = via;
                        }
                    }
                }
            }
            d
        })
        .collect()
}

/// The share of arm `a`'s action time at station `s` that counts on the serial load.
fn share(shares: &Shares, a: ArmId, s: StationId) -> f64 {
    shares.dwell[a].get(s).copied().unwrap_or(1.0)
}

/// The serial bound of a two-arm instance for the case where both arms work (see the module
/// doc), or `None` when [`overlap`] claims nothing. `never` is [`super::bounds::never_next`];
/// `upper`, a known plan's makespan, steers the Held–Karp ascent.
pub(super) fn bound(
    inst: &Instance,
    never: &[Vec<bool>],
    upper: Option<f64>,
    states: usize,
    table_bytes: u64,
) -> Option<f64> {
    // each region's tour tables: a tenth of a second per million pairs the caller allows
    // the searches, and half the memory (the regions build theirs at once)
    let tables = (
        states as f64 * SERIAL_SECONDS_PER_STATE,
        (table_bytes as f64 / 2.0).min(SERIAL_BYTES),
    );
    if inst.arms.len() != 2 {
        return None;
    }
    // Regions: every station but home; the stations of workpiece locations (not storages).
    let region = |board: bool| -> [Vec<bool>; 2] {
        [0, 1].map(|a| {
            (0..inst.arms[a].stations.len())
                .map(|s| {
                    s != HOME
                        && (!board
                            || inst
                                .location_of(a, s)
                                .is_some_and(|l| inst.locations[l].storage.is_none()))
                })
                .collect()
        })
    };
    let all = region(false);
    let board = region(true);
    // The ways of a region: with split travels only the covers (the uniform shares came
    // out 1-40 s below them on all eight showcase cases, and each way is a Held-Karp bound).
    let ways_of = |r: &[Vec<bool>; 2]| -> Vec<Shares> {
        let Some(o) = overlap(inst, r, states) else {
            return Vec::new();
        };
        let mut ways: Vec<Shares> = if o.split() {
            Vec::new()
        } else {
            [0.0, 0.5, 1.0].iter().map(|&l| o.uniform(l)).collect()
        };
        if !o.is_empty() {
            let n = inst.arms[0].stations.len().max(2) as f64;
            ways.extend(o.covers(inst, &[1.0, 1.0 / (n - 1.0), 0.0]));
        }
        ways
    };
    // Each way's load; and the best one's again with exact tours in place of the
    // Held-Karp bound on its hops.
    let best = |ways: &[Shares]| -> Option<f64> {
        let mut top: Option<(f64, &Shares)> = None;
        for w in ways {
            let x = load(inst, never, upper, w)?;
            if top.is_none_or(|t| x > t.0) {
                top = Some((x, w));
            }
        }
        let Some((x, w)) = top else {
            return Some(0.0);
        };
        // (where the load reaches the known plan, no tables can claim more that counts)
        if upper.is_some_and(|u| x >= u) {
            return Some(x);
        }
        Some(tour_load(inst, w, tables).map_or(x, |t| t.max(x)))
    };
    // Each region on a thread of its own, its ways' loads too: with split travels a search
    // runs to hundreds of thousands of pairs (0.1-0.5 s on the showcase cells). A panic is
    // re-raised: the search is deterministic, running it again would repeat it.
    fn join<T>(h: std::thread::ScopedJoinHandle<'_, T>) -> T {
        h.join().unwrap_or_else(|e| std::panic::resume_unwind(e))
    }
    let one = if board == all {
        ways_of(&all)
    } else {
        Vec::new()
    };
    let (found, bound) = std::thread::scope(|scope| {
        if board == all {
            let ways = &one;
            let (first, second) = ways.split_at(ways.len() / 2);
            let other = scope.spawn(|| best(second));
            let mine = best(first);
            let theirs: Option<f64> = join(other);
            (!ways.is_empty(), mine.zip(theirs).map(|(a, b)| a.max(b)))
        } else {
            let other = scope.spawn(|| {
                let ways = ways_of(&board);
                (!ways.is_empty(), best(&ways))
            });
            let ways = ways_of(&all);
            let mine = best(&ways);
            let (found, theirs): (bool, Option<f64>) = join(other);
            (
                found || !ways.is_empty(),
                mine.zip(theirs).map(|(a, b)| a.max(b)),
            )
        }
    });
    if !found {
        return None;
    }
    bound
}

/// The shares of a way of counting as tour costs: the counted travels (closed under
/// stops, [`serial_travel`]) and the counted shares of the actions.
struct ShareCosts<'a> {
    inst: &'a Instance,
    dist: Vec<Vec<f64>>,
    shares: &'a Shares,
}

impl Costs for ShareCosts<'_> {
    fn travel(&self, a: ArmId, p: StationId, q: StationId) -> f64 {
        let m = self.inst.arms[a].stations.len();
        if p < m && q < m {
            self.dist[a][p * m + q]
        } else {
            f64::INFINITY
        }
    }

    fn duration(&self, t: TaskId, k: usize, a: ArmId, s: StationId) -> f64 {
        share(self.shares, a, s) * self.inst.duration(t, k)
    }
}

/// The serial load of `shares` on both arms' exact tours ([`Tours::serial_sum`]): the
/// least over the splits where both arms work of their tours' counted time, plus the
/// slack, plus what the arms' turns add ([`Turns`]); `None` where the tables are out of
/// reach (more than 32 tasks, or more than 24 that both arms can do: [`Tours::serial_sum`]).
fn tour_load(inst: &Instance, shares: &Shares, (seconds, bytes): (f64, f64)) -> Option<f64> {
    let width = Tours::serial_width(inst, seconds, bytes)?;
    let costs = ShareCosts {
        inst,
        dist: serial_travel(inst, shares),
        shares,
    };
    let tours = Tours::serial_tables(inst, &costs, width, &AtomicBool::new(false))?;
    let turns = shares
        .turns
        .as_ref()
        .and_then(|nested| Turns::new(inst, &costs.dist, nested));
    let extra = |arm: &[ArmId]| turns.as_ref().map_or(0.0, |t| t.extra(inst, arm));
    Some(tours.serial_sum(&extra)? + shares.slack)
}

/// What the arms' excursions from home add ([`overlap::Overlap::turns`]). Let `u ≺ y ≺ v`
/// be a chain of precedences (each ends before the next starts) with `u` and `v` on arm
/// `a` and `y` on the other arm at stations where it never dwells inside an excursion of
/// `a`: then `u` and `v` are on two excursions of `a`, as `a` is between excursions or on
/// its way out or back while `y` is done. So a chain with `r` runs of `a`'s tasks
/// separated so takes `a` at least `r` excursions. Each beyond the first adds at least
/// `detour[a]` to the arm's counted tour: it goes home between a last station `p` of one
/// task and a first station `q` of the next, where the table's tour may go `p → q` on the
/// closed travel `d`, so it adds `d(p, home) + d(home, q) - d(p, q)`, the least over such
/// `p`, `q`.
struct Turns {
    detour: [f64; 2],
    /// `[a][t]`: on arm `a`, task `t` may be done inside an excursion of the other arm
    /// (some station of it is one where `a` may dwell so).
    nested: [Vec<bool>; 2],
    /// The tasks in an order of their precedences.
    topo: Vec<TaskId>,
}

impl Turns {
    /// `None` where no task has a predecessor (no chain changes arms) or a task has no
    /// actions (it has no arm to count runs by). `nested[a][s]`: arm `a` may dwell at
    /// station `s` inside an excursion of the other.
    fn new(inst: &Instance, dist: &[Vec<f64>], nested: &[Vec<bool>; 2]) -> Option<Turns> {
        let n = inst.tasks.len();
        if (0..n).all(|t| inst.preds(t).is_empty())
            || inst.tasks.iter().any(|t| t.actions.is_empty())
        {
            return None;
        }
        let topo = super::topo_order(inst).ok()?;
        let stations = |t: TaskId, a: ArmId| {
            (0..inst.tasks[t].actions.len()).flat_map(move |k| inst.stations(t, a, k).iter())
        };
        let nested = [0, 1].map(|a| {
            (0..n)
                .map(|t| stations(t, a).any(|&s| nested[a].get(s).copied().unwrap_or(true)))
                .collect()
        });
        let detour = [0, 1].map(|a| {
            let m = inst.arms[a].stations.len();
            let d = &dist[a];
            let mut exits = vec![false; m];
            let mut entries = vec![false; m];
            for t in (0..n).filter(|&t| inst.can_do(t, a)) {
                let k = inst.tasks[t].actions.len() - 1;
                for &s in inst.stations(t, a, k) {
                    exits[s] = true;
                }
                for &s in inst.stations(t, a, 0) {
                    entries[s] = true;
                }
            }
            let mut least = f64::INFINITY;
            for p in (0..m).filter(|&p| exits[p] && p != HOME) {
                for q in (0..m).filter(|&q| entries[q] && q != HOME) {
                    let via = d[p * m + HOME] + d[HOME * m + q] - d[p * m + q];
                    if via.is_finite() {
                        least = least.min(via);
                    }
                }
            }
            if least.is_finite() {
                least.max(0.0)
            } else {
                0.0
            }
        });
        Some(Turns {
            detour,
            nested,
            topo,
        })
    }

    /// What the turns add to the split `arm` (`arm[t]`: the arm of task `t`): per arm,
    /// the detour times the most runs of it in a chain of precedences, less one.
    fn extra(&self, inst: &Instance, arm: &[ArmId]) -> f64 {
        (0..2)
            .map(|a| f64::from(self.runs(inst, arm, a).saturating_sub(1)) * self.detour[a])
            .sum()
    }

    /// The most runs of arm `a`'s tasks in a chain of precedences under the split `arm`,
    /// two runs counting apart only where a task of the other arm that is never done inside
    /// an excursion of `a` comes between them. Per task, over the chains ending there: on
    /// `a`, the most runs; on the other arm, the most runs with such a task since `a`'s
    /// last (`sep`), and without (`open`).
    fn runs(&self, inst: &Instance, arm: &[ArmId], a: ArmId) -> u32 {
        const NONE: i64 = -1;
        let n = arm.len();
        // (runs, sep, open) per task, NONE where no chain is of that kind
        let mut at = vec![(NONE, NONE, NONE); n];
        let mut most: i64 = 0;
        for &t in &self.topo {
            let preds = inst.preds(t);
            let v = if arm[t] == a {
                let mut r = 1;
                for &p in preds {
                    let (pr, ps, po) = at[p];
                    r = r.max(pr).max(ps + 1).max(po);
                }
                (r, NONE, NONE)
            } else if self.nested[arm[t]][t] {
                // inside an excursion of `a` maybe: the kind of chain carries on
                let (mut sep, mut open) = (NONE, 0);
                for &p in preds {
                    let (pr, ps, po) = at[p];
                    sep = sep.max(ps);
                    open = open.max(po).max(pr);
                }
                (NONE, sep, open)
            } else {
                let mut sep = 0;
                for &p in preds {
                    let (pr, ps, po) = at[p];
                    sep = sep.max(pr).max(ps).max(po);
                }
                (NONE, sep, NONE)
            };
            most = most.max(v.0);
            at[t] = v;
        }
        u32::try_from(most).unwrap_or(0)
    }
}

/// The estimated time of one region's tour tables ([`tour_load`]) per pair of
/// occupancies the caller allows its search: 0.2 s at the 2 million of work limits (the
/// estimate is the tour bound's, [`Tours::build_seconds`]; on the showcase cells those
/// tables took 0.12-0.29 s), 0.32 s at a 2 s solve's 3.2 million, 0.03 s at 0.3 s, 0.8 s
/// at the most, 8 million.
const SERIAL_SECONDS_PER_STATE: f64 = 1e-7;

/// The most memory one region's tour tables take ([`tour_load`]), within half the
/// caller's.
const SERIAL_BYTES: f64 = 300e6;

/// The serial load of one way of counting (`shares`): least processing per task plus a
/// Held-Karp bound on the hops, the counted shares only; `None` where a task cannot be done.
fn load(inst: &Instance, never: &[Vec<bool>], upper: Option<f64>, shares: &Shares) -> Option<f64> {
    let n = inst.tasks.len();
    let dist = serial_travel(inst, shares);
    let travel = |a: ArmId, p: StationId, q: StationId| {
        let m = inst.arms[a].stations.len();
        if p < m && q < m {
            dist[a][p * m + q]
        } else {
            f64::INFINITY
        }
    };
    // Least processing per task: counted durations plus counted travel between actions.
    let mut sum_p = 0.0;
    for t in 0..n {
        if inst.tasks[t].actions.is_empty() {
            continue;
        }
        let mut least = f64::INFINITY;
        for a in (0..2).filter(|&a| inst.can_do(t, a)) {
            let ends = super::bounds::chain_with(
                inst,
                t,
                a,
                &|_| 0.0,
                &|p, q| travel(a, p, q),
                &|k, s| share(shares, a, s) * inst.duration(t, k),
            );
            least = ends.iter().map(|e| e.1).fold(least, f64::min);
        }
        if !least.is_finite() {
            return None;
        }
        sum_p += least;
    }
    let (hops, _) = super::bounds::two_arm_travel(
        inst,
        never,
        &travel,
        upper.map(|u| u - sum_p - shares.slack),
    );
    Some(sum_p + hops + shares.slack)
}

#[cfg(test)]
mod tests {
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
            // `tests/staams_bounds.rs` hold the whole bound against the optimum)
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
}
