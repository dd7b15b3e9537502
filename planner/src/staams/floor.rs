//! The floor of a plan's sequences: per arm and visit, the least time from the end of that
//! visit to being home with the rest of the sequence done. The local search's decoder
//! gives up on a neighbour once an arm's free time plus its floor passes the search's limit
//! (a neighbour that waits for the other arm is found out near where it changed, not at
//! the end of its timing), and skips timing neighbours whose floor from home already
//! passes it. 200-task board 2, 40 000 moves per worker: 1.95 s of search instead of 3.2
//! s; in 10 s, 1.40x the moves (boards 1-3 x seeds 0-3).
//!
//! A neighbour's floor is worked out only where its move changed the sequences
//! ([`Span`]): the rest is the current plan's, shifted.

use super::edit::Span;
use super::instance::{ArmId, HOME, Instance};
use super::schedule::{Sequences, Visit};

/// Rounding room for [`Floor`] checks: its sums and the decoder's add the same travels in
/// other orders.
pub(super) const FLOOR_SLACK: f64 = 1e-6;

/// Per arm, the least time from the end of each visit of a plan's sequence (or from home
/// before the first) to being home with the rest done: its durations and the travels
/// between its stations, on the metric closure, so that no timing of the rest takes less.
///
/// It is kept for a base plan (prefix sums of the least times from leaving home) and, for
/// a neighbour of it, the prefix sums over the window its move changed.
#[derive(Debug, Clone, Default)]
pub(super) struct Floor {
    /// `base[a][i]`: the least time from leaving home to the end of visit `i - 1` of arm
    /// `a`'s base sequence.
    base: Vec<Vec<f64>>,
    /// Per arm, the base's total (with the trip home).
    base_total: Vec<f64>,
    /// Per arm, the neighbour's changes.
    window: Vec<Window>,
}

/// An arm's neighbour prefix sums where they differ from the base's.
#[derive(Debug, Clone, Default)]
struct Window {
    /// The neighbour's prefix sums agree with the base's up to here.
    lo: usize,
    /// `sums[k]`: the neighbour's at `lo + k`, for `lo + k <= hi`.
    sums: Vec<f64>,
    /// Past `hi`, the neighbour's at `i` is the base's at `i - shift_len` plus `shift`.
    hi: usize,
    /// The neighbour's length less the base's.
    shift_len: isize,
    /// What the neighbour adds on the way to `hi`.
    shift: f64,
    /// The neighbour's total.
    total: f64,
}

/// The least time of `v`'s actions and the travels into and between them, from `at`.
fn visit_time(closed: &Instance, arm: ArmId, at: usize, v: &Visit) -> f64 {
    let travel = &closed.arms[arm];
    let mut at = at;
    let mut t = 0.0;
    for (k, &q) in v.stations.iter().enumerate() {
        t += travel.travel(at, q) + closed.duration(v.task, k);
        at = q;
    }
    t
}

/// The last station of visit `i - 1` of `seq` (home for `i = 0`).
fn before(seq: &[Visit], i: usize) -> usize {
    i.checked_sub(1)
        .and_then(|j| seq.get(j))
        .and_then(|v| v.stations.last().copied())
        .unwrap_or(HOME)
}

impl Floor {
    /// Makes `seqs` the base plan (on `closed`, the metric closure of the instance), with
    /// no neighbour; returns the longest arm's total, the least busy time of the arm that
    /// ends last.
    pub(super) fn fill(&mut self, closed: &Instance, seqs: &Sequences) -> f64 {
        self.base.resize_with(seqs.arms.len(), Vec::new);
        self.base_total.clear();
        self.window.clear();
        let mut worst: f64 = 0.0;
        for (a, seq) in seqs.arms.iter().enumerate() {
            let sums = &mut self.base[a];
            sums.clear();
            sums.push(0.0);
            if a >= closed.arms.len() {
                sums.resize(seq.len() + 1, 0.0);
                self.base_total.push(0.0);
                continue;
            }
            let mut t = 0.0;
            for (i, v) in seq.iter().enumerate() {
                t += visit_time(closed, a, before(seq, i), v);
                sums.push(t);
            }
            t += closed.arms[a].travel(before(seq, seq.len()), HOME);
            self.base_total.push(t);
            worst = worst.max(t);
        }
        worst
    }

    /// Takes `seqs`, the base plan edited where `spans` say, as the neighbour; returns its
    /// longest arm's total (as [`Floor::fill`] would).
    pub(super) fn neighbour(&mut self, closed: &Instance, seqs: &Sequences, spans: &[Span]) -> f64 {
        self.window.resize_with(seqs.arms.len(), Window::default);
        let mut worst: f64 = 0.0;
        for (a, seq) in seqs.arms.iter().enumerate() {
            let base = &self.base[a];
            let old_len = base.len() - 1;
            let w = &mut self.window[a];
            let span = spans.get(a).copied().unwrap_or(Span::SAME);
            if span.lo == usize::MAX || a >= closed.arms.len() {
                // Unchanged.
                w.lo = old_len;
                w.hi = old_len;
                w.shift_len = 0;
                w.shift = 0.0;
                w.total = self.base_total[a];
                w.sums.clear();
                worst = worst.max(w.total);
                continue;
            }
            let lo = span.lo.min(seq.len()).min(old_len);
            let keep = span.keep.min(seq.len() - lo).min(old_len - lo);
            // Visits from `seq.len() - keep` on are the base's from `old_len - keep` on; the
            // sums change up to and including the end of the first of them.
            let first_kept = seq.len() - keep;
            let hi = if keep == 0 { seq.len() } else { first_kept + 1 };
            w.lo = lo;
            w.hi = hi;
            w.shift_len = seq.len() as isize - old_len as isize;
            w.sums.clear();
            let mut t = base[lo];
            w.sums.push(t);
            for i in lo..hi {
                t += visit_time(closed, a, before(seq, i), &seq[i]);
                w.sums.push(t);
            }
            if keep == 0 {
                w.total = t + closed.arms[a].travel(before(seq, seq.len()), HOME);
                w.shift = 0.0;
            } else {
                let old_hi = old_len - keep + 1;
                w.shift = t - base[old_hi];
                w.total = self.base_total[a] + w.shift;
            }
            worst = worst.max(w.total);
        }
        worst
    }

    /// From the end of arm `a`'s visit `i - 1`: of the neighbour, if there is one, else of
    /// the base plan.
    pub(super) fn rest(&self, a: ArmId, i: usize) -> f64 {
        let Some(base) = self.base.get(a) else {
            return 0.0;
        };
        let Some(w) = self.window.get(a) else {
            let (Some(total), Some(at)) = (self.base_total.get(a), base.get(i)) else {
                return 0.0;
            };
            return total - at;
        };
        let at = if i <= w.lo {
            base.get(i).copied()
        } else if i <= w.hi {
            w.sums.get(i - w.lo).copied()
        } else {
            let j = i as isize - w.shift_len;
            usize::try_from(j)
                .ok()
                .and_then(|j| base.get(j))
                .map(|b| b + w.shift)
        };
        at.map_or(0.0, |at| w.total - at)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    use super::Floor;
    use crate::staams::edit::Work;
    use crate::staams::moves::neighbour_in_place;
    use crate::staams::{GeneratorConfig, Rule, construct, generate};

    /// Along a seeded walk of moves, a neighbour's floor worked out from its move's spans
    /// equals the floor of the neighbour worked out whole, at every visit.
    #[test]
    fn a_neighbour_floor_from_its_spans_equals_the_whole_one() {
        for (seed, tasks) in [(1, 30), (4, 60)] {
            let g = generate(&GeneratorConfig {
                tasks,
                seed,
                ..GeneratorConfig::default()
            })
            .unwrap();
            let inst = &g.instance;
            let closed = inst.metric_closure();
            let start = construct(inst, Rule::EarliestCompletion, None).unwrap();
            let mut work = Work::new(inst, start.clone());
            let mut floor = Floor::default();
            floor.fill(&closed, &start);
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut checked = 0;
            for step in 0..3000 {
                if !neighbour_in_place(inst, &mut work, &mut rng) {
                    continue;
                }
                let got = floor.neighbour(&closed, work.seqs(), work.spans());
                let mut whole = Floor::default();
                let want = whole.fill(&closed, work.seqs());
                assert!(
                    (got - want).abs() < 1e-9,
                    "step {step}: {got} against {want}"
                );
                for (a, seq) in work.seqs().arms.iter().enumerate() {
                    for i in 0..=seq.len() {
                        let (x, y) = (floor.rest(a, i), whole.rest(a, i));
                        assert!(
                            (x - y).abs() < 1e-9,
                            "step {step} arm {a} visit {i}: {x} {y}"
                        );
                        checked += 1;
                    }
                }
                if step % 4 == 0 {
                    work.commit();
                    floor.fill(&closed, work.seqs());
                } else {
                    work.undo();
                }
            }
            assert!(checked > 10_000, "{checked} floors compared");
        }
    }
}
