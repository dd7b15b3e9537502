//! The clash-aware bound of a node's prefix: the sequences appended so far, timed with
//! their clashes ([`super::super::leafbound::prefix_bound`]), against what the rest needs.
//!
//! The node bounds of [`super::bound`] read the arms' relaxed free times, which no clash
//! delays. Where the prefix's clashes make an arm wait (or take a longer way), every plan
//! below the node starts its rest later than those times. The prefix's relaxation with
//! its clashes finds the least such ends, as a few timings none later than another in
//! both arms, and each is counted against the rest in two ways: half of both arms' ends
//! plus the least work still to come (its processing and the Held–Karp bound on its
//! travel), and, up to [`PREFIX_TOURS_UP_TO`] tasks, the arms' exact tours from those
//! ends. The least over the timings bounds every plan below the node. It is used only
//! where the dominance rules are not (the arms clash) and both arms have begun.
//!
//! A child first tries its parent's timings extended by its own task (no search: its
//! arm's end no sooner than its travel after the parent's end there); its own search runs
//! where those do not reach the incumbent, at every [`FULL_EVERY`]-th depth (between, the
//! child goes on from the extended timings).
//!
//! Against the build before, alternating, boards 0-7 of 14 and 16 tasks at 3 s with a
//! 300 000-move local search (`staams_probe -- N K 3 0.06 0.4 2 10 300000`): 1.2-9 times
//! fewer nodes; 14/1 proven (before 1.7 % short), 14/6's search finished (before cut),
//! 14/7 1.6 % short (before 3.2 %), the proofs of 14/3, 16/2, 16/3 and 16/7 4-19 % sooner,
//! 16/5's 6 % later. Reproducibly (`STAAMS_NODES=300000`, 200 000 moves, one thread):
//! 14/1 and 14/7 proven in 129 978 and 212 609 nodes, which the build before does not do
//! in 300 000; a node costs 1.3-3 times as much (14/3: 9.0 s for its 300 000 nodes against
//! 3.2 s).

use super::super::instance::{HOME, StationId};
use super::super::leafbound::{Effort, prefix_bound, prefix_value};
use super::{Child, EPS, Search};

/// Search nodes of one clash-aware prefix bound ([`Search::prefix_clash_bound`]): 6, 16
/// and 64 on 14-task boards 0, 1, 3, 6 and 7 under the node limit above, 16 took the
/// least time on four of them.
const PREFIX_CAP: usize = 16;
/// A prefix's own search runs at every this many depths; between, a child goes on from
/// its parent's timings extended by its task. 14-task boards 0, 1, 3, 6 and 7 under the
/// node limit below, 1 against 2: 2-41 % less time on four of them (14/3 15.4 -> 9.0 s),
/// 4 % more on 14/6, with 0-19 % more nodes; 3 was no better than 2.
const FULL_EVERY: usize = 2;
/// At most this many timings of a prefix get the tours from their ends.
const PREFIX_POINTS: usize = 8;
/// Up to this many tasks: beyond, a split of the tours takes 0.1-1 ms, and each timing
/// of a prefix would take one more for every child.
const PREFIX_TOURS_UP_TO: usize = 16;

impl Search<'_> {
    /// The clash-aware bound of the node's prefix ([`prefix_bound`]) after child `k`
    /// (applied; its arm was at `from` before): where the arms clash and both have begun,
    /// the waits the prefix's clashes force, against the least load still to come (its
    /// processing and a Held–Karp bound on its travel). First from the parent's timings,
    /// which the child's task only extends (no search); where that does not reach the
    /// incumbent, by a search of the child's own, whose timings its children then start
    /// from.
    pub(super) fn prefix_clash_bound(&mut self, k: &Child, from: StationId, fb: f64) -> f64 {
        let n = self.inst.tasks.len();
        let depth = self.done.iter().filter(|&&d| d).count();
        if let Some(f) = self.fronts.get_mut(depth) {
            *f = None;
        }
        if self.dominance
            || self.inst.arms.len() != 2
            || self.b.node_pi.len() != 2 * n
            || self.seqs.arms.iter().any(Vec::is_empty)
        {
            return f64::NEG_INFINITY;
        }
        let work = self.rest_work();
        let time = [self.time[0], self.time[1]];
        // The parent's timings, the child's task appended on its arm: no sooner than its
        // relaxed start, nor than its travel after the arm's end there.
        if let Some(Some(parent)) = depth.checked_sub(1).and_then(|d| self.fronts.get(d)) {
            let a = k.arm;
            let first = k.stations.first().copied().unwrap_or(HOME);
            let go = self.relax.arms[a].travel(from, first);
            let span = k.end - k.start;
            let points: Vec<(f64, [f64; 2])> = parent
                .iter()
                .map(|&p| {
                    let mut ends = [time[0].max(p[0]), time[1].max(p[1])];
                    ends[a] = k.end.max((p[a] + go).max(k.start) + span);
                    (self.prefix_value(ends, work), ends)
                })
                .collect();
            let v = self.at_timings(&points, k.start, fb, time);
            if v >= self.ub - EPS {
                return v;
            }
            // every other depth the child goes on from these timings, its own clashes
            // left to its children's search
            if depth % FULL_EVERY != 0 {
                if let Some(f) = self.fronts.get_mut(depth) {
                    *f = Some(points.iter().map(|p| p.1).collect());
                }
                return v;
            }
        }
        let (mut v, points) = prefix_bound(
            self.inst,
            self.relax,
            self.legs.as_ref(),
            &self.seqs,
            self.ub,
            Effort::quick(PREFIX_CAP),
            time,
            work,
        );
        if v < self.ub - EPS {
            v = v.max(self.at_timings(&points, k.start, fb, time));
            if let Some(f) = self.fronts.get_mut(depth) {
                *f = Some(points.iter().map(|p| p.1).collect());
            }
        }
        v
    }

    /// A timing's value as [`prefix_bound`] counts it, from the arms' prefix ends: their
    /// return home, and half of both ends plus the rest's `work`.
    fn prefix_value(&self, ends: [f64; 2], work: f64) -> f64 {
        let home = (0..2)
            .map(|a| ends[a] + self.relax.arms[a].travel(self.station[a], HOME))
            .fold(0.0, f64::max);
        prefix_value(home, ends, work)
    }

    /// The least over `points` (values and arm ends, none sooner than `time`) of each
    /// one's value, the node's bound `fb`, and up to [`PREFIX_TOURS_UP_TO`] tasks the
    /// arms' tours from its ends, no remaining task starting before `floor` (the child's
    /// start: the tree's order); `f64::INFINITY` for none.
    fn at_timings(&self, points: &[(f64, [f64; 2])], floor: f64, fb: f64, time: [f64; 2]) -> f64 {
        let tours = self.b.tours.is_some()
            && self.inst.tasks.len() <= PREFIX_TOURS_UP_TO
            && points.len() <= PREFIX_POINTS;
        let mut least = f64::INFINITY;
        for &(value, ends) in points {
            let late = ends[0] > time[0] + EPS || ends[1] > time[1] + EPS;
            // (the split search ends where it comes to what stands anyway)
            let stands = value.max(fb);
            let at = if tours && late {
                self.tours_at(ends, floor, stands)
            } else {
                stands
            };
            least = least.min(stands.max(at));
            if least < fb + EPS {
                break;
            }
        }
        least
    }
}
