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
//! Against the build before, alternating, boards 0-7 of 14 and 16 tasks at 3 s with a
//! 300 000-move local search (`staams_probe -- N K 3 0.06 0.4 2 10 300000`): 1.4-10
//! times fewer nodes; 14/1 0.4 % short (before 1.7 %), 16/7 proven (before 0.05 % short),
//! the proofs of 14/3, 16/3 and 16/5 13-21 % sooner, 16/2's 6 % later. Reproducibly
//! (`STAAMS_NODES=300000`, 200 000 moves, one thread): 14/1 and 14/7 proven in 122 066
//! and 179 339 nodes, which the build before does not do in 300 000; a node costs 1.3-5
//! times as much. The leaf search of a prefix stops at [`PREFIX_CAP`] nodes: at 64, 14/3
//! took 38 s for its 300 000 nodes, at 16 18 s (before: 3.4-5.6 s).

use super::super::leafbound::prefix_bound;
use super::{EPS, Search};

/// Search nodes of one clash-aware prefix bound ([`Search::prefix_clash_bound`]): 6, 16
/// and 64 on 14-task boards 0, 1, 3, 6 and 7 under the node limit above, 16 took the
/// least time on four of them.
const PREFIX_CAP: usize = 16;
/// At most this many timings of a prefix get the tours from their ends.
const PREFIX_POINTS: usize = 8;
/// Up to this many tasks: beyond, a split of the tours takes 0.1-1 ms, and each timing
/// of a prefix would take one more for every child.
const PREFIX_TOURS_UP_TO: usize = 16;

impl Search<'_> {
    /// The clash-aware bound of the node's prefix ([`prefix_bound`]): where the arms
    /// clash and both have begun, the waits the prefix's clashes force, against the least
    /// load still to come (its processing and a Held–Karp bound on its travel).
    pub(super) fn prefix_clash_bound(&mut self, floor: f64, fb: f64) -> f64 {
        let n = self.inst.tasks.len();
        if self.dominance
            || self.inst.arms.len() != 2
            || self.b.node_pi.len() != 2 * n
            || self.seqs.arms.iter().any(Vec::is_empty)
        {
            return f64::NEG_INFINITY;
        }
        let work = self.rest_work();
        let time = [self.time[0], self.time[1]];
        let (mut v, points) = prefix_bound(
            self.inst,
            self.relax,
            self.legs.as_ref(),
            &self.seqs,
            self.ub,
            PREFIX_CAP,
            time,
            work,
        );
        // The tours from where each timing leaves the arms, the least over the timings.
        if v < self.ub - EPS
            && self.b.tours.is_some()
            && n <= PREFIX_TOURS_UP_TO
            && points.len() <= PREFIX_POINTS
        {
            let mut least = f64::INFINITY;
            for &(value, ends) in &points {
                let late = ends[0] > time[0] + EPS || ends[1] > time[1] + EPS;
                // (the split search ends where it comes to what stands anyway)
                let stands = value.max(fb);
                let at = if late {
                    self.tours_at(ends, floor, stands)
                } else {
                    fb
                };
                least = least.min(stands.max(at));
                if least < fb + EPS {
                    break;
                }
            }
            v = v.max(least);
        }
        v
    }
}
