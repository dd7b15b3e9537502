//! The floor of a plan's sequences: per arm and visit, the least time from the end of that
//! visit to being home with the rest of the sequence done. The local search's decoder
//! gives up on a neighbour once an arm's free time plus its floor passes the search's limit
//! (a neighbour that waits for the other arm is found out near where it changed, not at
//! the end of its timing), and skips timing neighbours whose floor from home already
//! passes it. 200-task board 2, 40 000 moves per worker: 1.95 s of search instead of 3.2
//! s; in 10 s, 1.40x the moves (boards 1-3 x seeds 0-3).

use super::instance::{ArmId, HOME, Instance};
use super::schedule::Sequences;

/// Rounding room for [`Floor`] checks: its sums and the decoder's add the same travels in
/// other orders.
pub(super) const FLOOR_SLACK: f64 = 1e-6;

/// Per arm, the least time from the end of each visit of a plan's sequence (or from home
/// before the first) to being home with the rest done: its durations and the travels
/// between its stations, on the metric closure, so that no timing of the rest takes less.
#[derive(Debug, Clone, Default)]
pub(super) struct Floor {
    /// `rest[a][i]`: from the end of arm `a`'s visit `i - 1` (home for `i = 0`).
    rest: Vec<Vec<f64>>,
}

impl Floor {
    /// Fills `self` for `seqs` on `closed` (the metric closure of the instance); returns
    /// the longest arm's total, the least busy time of the arm that ends last.
    pub(super) fn fill(&mut self, closed: &Instance, seqs: &Sequences) -> f64 {
        self.rest.resize_with(seqs.arms.len(), Vec::new);
        let mut worst: f64 = 0.0;
        for (a, seq) in seqs.arms.iter().enumerate() {
            let rest = &mut self.rest[a];
            rest.clear();
            rest.resize(seq.len() + 1, 0.0);
            let Some(arm) = closed.arms.get(a) else {
                continue;
            };
            // Backwards: rest[i] = the travel into visit i, its actions and the travels
            // between them, then rest[i + 1]; rest[len] the trip home.
            if let Some(last) = seq.last() {
                rest[seq.len()] = arm.travel(*last.stations.last().unwrap_or(&HOME), HOME);
            }
            for (i, v) in seq.iter().enumerate().rev() {
                let mut at = if i == 0 {
                    HOME
                } else {
                    *seq[i - 1].stations.last().unwrap_or(&HOME)
                };
                let mut t = rest[i + 1];
                for (k, &q) in v.stations.iter().enumerate() {
                    t += arm.travel(at, q) + closed.duration(v.task, k);
                    at = q;
                }
                rest[i] = t;
            }
            worst = worst.max(rest[0]);
        }
        worst
    }

    /// From the end of arm `a`'s visit `i - 1`.
    pub(super) fn rest(&self, a: ArmId, i: usize) -> f64 {
        self.rest
            .get(a)
            .and_then(|r| r.get(i))
            .copied()
            .unwrap_or(0.0)
    }
}
