//! A bound for cells where the arms' bodies leave little room to work at the same time.
//!
//! Let `W_x` be the instants at which arm `x` works or travels (never at home: no action is
//! at home). Both fit in `[0, makespan]`, so `makespan >= |W_0| + |W_1| - |W_0 ∩ W_1|`.
//! While both arms work or travel, both are away from home, in one *overlap*: a maximal
//! interval with both arms away. An overlap starts when one arm leaves home (travels
//! `home → q`) while the other is away, and it evolves one occupancy change at a time
//! (dwell → travel out of it, travel → dwell at, or travel on from, its end), every pair
//! along the way clash-free. [`overlap()`] collects every pair of occupancies reachable that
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
/// doc), or `None` when [`overlap()`] claims nothing. `never` is [`super::bounds::never_next`];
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
mod tests;
