//! What each task adds at least to any of one arm's tours: the margins that let the split
//! search bound a partial split by the work still to place ([`super::split`]).
//!
//! Taking task `t` (entered at `e`, left at `x` after processing `p`) out of a tour that
//! goes `s → e … x → s'` leaves a tour `s → s'` (its other tasks in the same order, so
//! their precedences still hold) and saves `travel(s, e) + p + travel(x, s') - travel(s, s')`,
//! which is at least `p - travel(e, x)` on metric travel. Over the stations `s` a tour can
//! come from before `t` (home and the exits of the tasks that need not follow `t`) and
//! those `s'` it can go to after (home and the entries of the tasks that need not precede
//! it), the least of that is `t`'s margin: a tour through `X ∪ Y` is at least the tour
//! through `X` plus the margins of `Y`. On the generated boards the travel's 0.2 s per hop
//! and a bolt's way from its glue point to its storage come in where `p - travel(e, x)`
//! had only the processing.

use super::super::super::instance::{ArmId, HOME, Instance, StationId};
use super::Costs;

/// One way a task ends: the column of its last station, and per entry station the least
/// processing from there to that last station.
pub(super) type Exit = (usize, Vec<(StationId, f64)>);

/// One arm's margins.
#[derive(Debug, Clone, Default)]
pub(super) struct Margins {
    /// `own[t]`: task `t`'s margin where the tour starts at home or at the exit of a task
    /// that need not follow `t` (infinite where the arm cannot do `t`).
    pub(super) own: Vec<f64>,
    /// `any[t]`: the same from any station, for a tour starting where the margin's
    /// stations leave out (at most `own[t]`).
    pub(super) any: Vec<f64>,
    /// `from[c]`: bit `t` set where a tour from column `c`'s station may use `own[t]`.
    pub(super) from: Vec<u32>,
}

impl Margins {
    /// The margins of arm `a`'s tasks on `costs`; `exits[t]`: how task `t` ends on the arm,
    /// `station_of[c]`: column `c`'s station, `pred[t]`: the tasks that must end before `t`.
    pub(super) fn new(
        inst: &Instance,
        costs: &dyn Costs,
        a: ArmId,
        exits: &[Vec<Exit>],
        station_of: &[StationId],
        pred: &[u32],
    ) -> Margins {
        let n = inst.tasks.len();
        let travel = |p: StationId, q: StationId| costs.travel(a, p, q);
        let inf = f64::INFINITY;
        let entries = |u: usize| -> Vec<StationId> {
            exits[u]
                .iter()
                .flat_map(|(_, from)| from.iter().map(|f| f.0))
                .collect()
        };
        let ends =
            |u: usize| -> Vec<StationId> { exits[u].iter().map(|(c, _)| station_of[*c]).collect() };
        let mut own = vec![inf; n];
        let mut any = vec![inf; n];
        for t in 0..n {
            if exits[t].is_empty() {
                continue;
            }
            let follows = |u: usize| pred[u] >> t & 1 == 1;
            let precedes = |u: usize| pred[t] >> u & 1 == 1;
            let mut before = vec![HOME];
            let mut after = vec![HOME];
            for u in (0..n).filter(|&u| u != t) {
                if !follows(u) {
                    before.extend(ends(u));
                }
                if !precedes(u) {
                    after.extend(entries(u));
                }
            }
            for list in [&mut before, &mut after] {
                list.sort_unstable();
                list.dedup();
            }
            // the least saving over the given stations before `t`, of one way through it
            let least = |from: &mut dyn Iterator<Item = StationId>, e: StationId, x: StationId| {
                from.map(|s| {
                    after
                        .iter()
                        .map(|&s2| travel(s, e) + travel(x, s2) - travel(s, s2))
                        .fold(inf, f64::min)
                })
                .fold(inf, f64::min)
            };
            for (xc, from) in &exits[t] {
                let x = station_of[*xc];
                for &(e, p) in from {
                    let floor = (p - travel(e, x)).max(0.0);
                    let o = (p + least(&mut before.iter().copied(), e, x)).max(floor);
                    let y = (p + least(&mut station_of.iter().copied(), e, x)).max(floor);
                    own[t] = own[t].min(o);
                    any[t] = any[t].min(y.min(o));
                }
            }
        }
        // which tasks' `own` margins a tour from each column may use
        let from = station_of
            .iter()
            .map(|&s| {
                (0..n)
                    .filter(|&t| {
                        s == HOME
                            || (0..n)
                                .any(|u| u != t && pred[u] >> t & 1 == 0 && ends(u).contains(&s))
                    })
                    .fold(0u32, |m, t| m | 1 << t)
            })
            .collect();
        Margins { own, any, from }
    }

    /// Task `t`'s margin on a tour from column `c`.
    pub(super) fn of(&self, t: usize, c: usize) -> f64 {
        if self.from.get(c).is_some_and(|m| m >> t & 1 == 1) {
            self.own[t]
        } else {
            self.any[t]
        }
    }
}
