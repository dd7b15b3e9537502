//! What a search leaves open: the children a search its budget cut did not reach, and the
//! leaves it did not close.
//!
//! A run its budget cuts leaves what it did not search as jobs ([`Pending`]): the jobs no
//! thread took, and where a search stopped inside a job, the children it did not search
//! (their paths known, as every search keeps the path to its node; each gets the full bound
//! it would have had first, from its parent's prefix timings). A later run on the same
//! instance and bounds goes on from them ([`super::resume_branch_and_bound`]) instead of from
//! the root: the solver's first tenth of the branch and bound is not searched again in its
//! last stage, nor the tree cut into jobs again, which on 14-16 tasks took 0.05-0.12 s of
//! the last stage's 0.25 s at 1 s (its top nodes cost about a millisecond each).
//!
//! A leaf whose clash-aware bound stays under the incumbent, and which the decoder does not
//! time at that bound, stays open ([`Search::leaf`]). Its bound's search prunes at the
//! incumbent of the time and stops at a node cap; a run bounds its open leaves again at its
//! end where a better incumbent came after them, and harder ([`HARD`]: every detour's first
//! station named) where they alone hold the proof back ([`Search::close_leaves`]); a run
//! that goes on from another takes its open leaves too.

use std::time::Instant;

use super::super::leafbound::{Effort, leaf_bound};
use super::super::schedule::Sequences;
use super::parallel::Job;
use super::{Child, EPS, LEAF_CAP, Search};

/// Open leaves a search keeps, to bound again at its end where a better incumbent came
/// after them, or harder where they alone hold the proof back ([`Search::close_leaves`]);
/// beyond, a leaf is bounded hard at once, against the incumbent then, and goes into the
/// proven bound where it stays open ([`Search::leaf`]; they went in as they were, and from
/// a local search of 2 000 moves, 14-task board 6 finished 107 832 nodes with a bound of
/// 21.830 against its 21.912 s plan, the leaves beyond at 21.768 s: now proven, in 4.7
/// against 4.1 s). It was 256: 14-task board 6 finishes with 863 open leaves, which the
/// hard bound closes, at 37 857 nodes (1.7 s single-threaded, as long as with 256 where it
/// stayed at 21.768 against 21.912 s).
pub(super) const OPEN_LEAVES: usize = 4096;

/// A leaf the decoder did not time at its clash-aware bound ([`Search::leaf`]).
#[derive(Clone)]
pub(super) struct OpenLeaf {
    pub(super) seqs: Sequences,
    /// No timing of `seqs` is shorter.
    pub(super) bound: f64,
    /// The incumbent `bound` was searched against.
    pub(super) against: f64,
    /// The incumbent it was last bounded against with [`HARD`] (infinite: never).
    pub(super) hard_against: f64,
}

/// The effort of a leaf's bound where it alone holds a proof back ([`Search::close_leaves`]):
/// every first station of a hop's other routes named, and 8 times the node cap. With the
/// quick one of the search ([`super::LEAF_CAP`], one station named), 12-task board 0
/// finished every node and stayed 0.3 % short (19.114 against 19.169 s, which it then
/// proves): a hop left free to go "some other way" for 0.2 s more passes the other arm
/// unseen, and its leaves, which the decoder times at 23.3-25.8 s, stayed at 19.11-19.16 s.
/// Naming three stations in every leaf's bound proved it too, at a fifth more time per
/// leaf; 14/6 needed five (12/5, which has thousands of open leaves, then took 60 % longer
/// for its nodes).
pub(super) const HARD: Effort = Effort::every(8 * LEAF_CAP);

/// What a branch and bound cut by its budget left unsearched, for a later run on the same
/// instance and bounds to go on from ([`super::resume_branch_and_bound`]): every node of
/// the tree is in a searched subtree, pruned by a plan (whose makespan the later run's
/// incumbent is at most), or below one of these jobs.
pub(in crate::staams) struct Pending {
    /// (Where some are shallower than the tree is cut, the later run cuts them first.)
    pub(super) jobs: Vec<Job>,
    /// The least bound of the leaves the searched subtrees left open (the decoder's timing
    /// of them above their clash-aware bound) but `leaves`.
    pub(super) unresolved: f64,
    /// Open leaves, to bound again against a better incumbent.
    pub(super) leaves: Vec<OpenLeaf>,
    /// The incumbent's makespan then: the nodes pruned hold no better plan.
    pub(super) ub: f64,
    /// The instance's tasks (a check that the run goes on on the same instance).
    pub(super) tasks: usize,
}

impl Pending {
    /// The level the run that left these jobs pruned at (its target, where that was below
    /// its incumbent): a run going on from them proves no more.
    pub(in crate::staams) fn level(&self) -> f64 {
        self.ub
    }
}

impl Search<'_> {
    /// The children `kids` of the current node that its search did not reach (the budget
    /// ran out; `remaining` tasks after each, `bound` the node's): counted in the open
    /// bound, and kept as jobs where the incumbent does not prune them.
    pub(super) fn leave(&mut self, kids: &[Child], remaining: usize, bound: f64) {
        let depth = self.path.len();
        let front = self.fronts.get(depth).cloned().flatten();
        for r in kids {
            let lb = r.lb.max(bound);
            self.open = self.open.min(lb);
            if lb < self.ub - EPS {
                let mut path = Vec::with_capacity(self.path.len() + 1);
                path.extend_from_slice(&self.path);
                path.push(r.clone());
                self.jobs.push(Job {
                    path,
                    remaining,
                    last: (r.start, r.arm),
                    lb,
                    origin: 0,
                    fresh: true,
                    front: front.clone(),
                });
            }
        }
    }

    /// The least bound of the open `leaves` against the incumbent now: a leaf whose bound
    /// reaches it is closed, and one bounded against a worse incumbent is bounded again
    /// (its bound search prunes more, and within its node cap may reach further). Where
    /// the least leaves are below `rest` (the least bound of all else the run left open)
    /// they alone hold the proof back: least first, each is bounded again with [`HARD`]
    /// (within the deadline, where the run has no node limit) until one stays under both.
    /// Those still open are kept in `leaves`; also whether the deadline cut the hard
    /// bounds short (the run is then not complete: a later one goes on with its leaves).
    pub(super) fn close_leaves(&self, leaves: &mut Vec<OpenLeaf>, rest: f64) -> (f64, bool) {
        let ub = self.ub;
        leaves.retain_mut(|l| {
            if l.bound < ub - EPS && l.against > ub + EPS {
                let (v, _) = leaf_bound(
                    self.inst,
                    self.relax,
                    self.legs.as_ref(),
                    &l.seqs,
                    ub,
                    Effort::quick(LEAF_CAP),
                );
                l.bound = l.bound.max(v);
                l.against = ub;
            }
            l.bound < ub - EPS
        });
        let stop = ub.min(rest);
        leaves.sort_by(|x, y| x.bound.total_cmp(&y.bound));
        let mut cut = false;
        for l in leaves.iter_mut() {
            if l.bound >= stop - EPS {
                break;
            }
            if l.hard_against > ub + EPS {
                if self.node_limit.is_none() && Instant::now() >= self.deadline {
                    cut = true;
                    break;
                }
                let (v, _) =
                    leaf_bound(self.inst, self.relax, self.legs.as_ref(), &l.seqs, ub, HARD);
                l.bound = l.bound.max(v);
                l.hard_against = ub;
            }
            if l.bound < stop - EPS {
                break;
            }
        }
        leaves.retain(|l| l.bound < ub - EPS);
        let least = leaves.iter().map(|l| l.bound).fold(f64::INFINITY, f64::min);
        (least, cut)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::super::resume_branch_and_bound;
    use super::super::tests::{board, budget, one_thread};
    use super::super::{Budget, ExactResult};
    use super::Pending;
    use crate::staams::decode::Evaluation;
    use crate::staams::{Bounds, Instance};

    /// One run going on from `from` at `level`, its plan kept in `best` where it found
    /// one: the run, what it left, and the best makespan so far.
    fn go_on(
        inst: &Instance,
        bounds: &Bounds,
        best: &mut Option<Evaluation>,
        b: Budget,
        from: Option<Pending>,
        level: f64,
    ) -> (ExactResult, Option<Pending>, f64) {
        let (r, left) =
            resume_branch_and_bound(inst, bounds, best.clone(), b, from, level, &mut |_, _| {});
        if r.best.is_some() {
            best.clone_from(&r.best);
        }
        let m = best.as_ref().map_or(f64::INFINITY, |b| b.schedule.makespan);
        (r, left, m)
    }

    /// A search cut into slices of a few nodes, each going on from where the one before left
    /// off (its incumbent the best so far), ends where one complete search ends: the same
    /// optimum, proven, with no node searched twice over (at most the slices' cuts more).
    /// With clashes (no dominance rules) and without, on one thread and on two.
    #[test]
    fn a_search_cut_into_slices_proves_what_one_search_proves() {
        for seed in 0..4 {
            for clash in [true, false] {
                let inst = board(seed, clash);
                let bounds = Bounds::new(&inst);
                let full = one_thread(&inst, &bounds);
                assert!(full.complete, "seed {seed}");
                let opt = full.best.as_ref().map(|b| b.schedule.makespan).unwrap();
                for (slice, workers) in [(Some(7), 1), (Some(40), 1), (None, 2)] {
                    let mut best = None;
                    let mut from = None;
                    let (mut nodes, mut runs) = (0, 0);
                    let last = loop {
                        runs += 1;
                        assert!(runs < 100_000, "seed {seed}: no end");
                        let b = match slice {
                            Some(k) => budget(60.0, Some(k), 1),
                            // a few milliseconds a slice, the clock deciding where it stops
                            None => budget(0.003, None, workers),
                        };
                        let (r, left, m) =
                            go_on(&inst, &bounds, &mut best, b, from.take(), f64::INFINITY);
                        nodes += r.nodes;
                        assert!(
                            r.lower_bound <= opt + 1e-9 && m >= opt - 1e-9,
                            "seed {seed}, clash {clash}, run {runs}: bound {} plan {m} \
                             optimum {opt}",
                            r.lower_bound
                        );
                        if r.complete {
                            assert!(left.is_none());
                            break r;
                        }
                        assert!(left.is_some(), "seed {seed}: a cut run leaves its jobs");
                        from = left;
                    };
                    let m = best.as_ref().map(|b| b.schedule.makespan).unwrap();
                    assert!(
                        (m - opt).abs() < 1e-9 && last.lower_bound >= full.lower_bound - 1e-9,
                        "seed {seed}, clash {clash}, slices {slice:?}: {m} proven to {} \
                         against {opt}",
                        last.lower_bound
                    );
                    if slice.is_some() {
                        // each slice redoes at most the node it stopped in, and the
                        // children it left get their full bound again
                        assert!(
                            nodes <= 2 * full.nodes + 2 * runs,
                            "seed {seed}, clash {clash}, slices {slice:?}: {nodes} nodes in \
                             {runs} runs against {}",
                            full.nodes
                        );
                    }
                }
            }
        }
    }

    /// A run below a target proves no more than the least of the target and the optimum,
    /// and where the target is below the optimum it proves the target itself (on these
    /// boards no leaf stays open there); above the optimum it finds a plan under the
    /// target. Cut into slices and gone on from by runs at the incumbent's level, it still
    /// proves no more than the target: what it pruned stays pruned at its level.
    #[test]
    fn a_run_below_a_target_proves_at_most_the_target() {
        let mut reached = 0;
        for seed in 0..4 {
            let inst = board(seed, true);
            let bounds = Bounds::new(&inst);
            let full = one_thread(&inst, &bounds);
            let opt = full.best.as_ref().map(|b| b.schedule.makespan).unwrap();
            for (target, below) in [(opt - 0.3, true), (opt + 0.2, false)] {
                let (r, left) = resume_branch_and_bound(
                    &inst,
                    &bounds,
                    None,
                    budget(60.0, Some(50_000_000), 1),
                    None,
                    target,
                    &mut |_, _| {},
                );
                assert!(r.complete && left.is_none(), "seed {seed}");
                assert!(
                    r.lower_bound <= target.min(opt) + 1e-9,
                    "seed {seed}: {} proven below {target} (optimum {opt})",
                    r.lower_bound
                );
                let m = r
                    .best
                    .as_ref()
                    .map_or(f64::INFINITY, |b| b.schedule.makespan);
                assert!(m >= opt - 1e-9, "seed {seed}: a plan of {m} under {opt}");
                if below {
                    reached += usize::from(r.lower_bound >= target - 1e-9);
                } else {
                    assert!(m < target, "seed {seed}: no plan under {target}");
                }
                // the same run in slices of 5 nodes, then at the incumbent's level
                let mut from = None;
                let mut best = None;
                for run in 0..100_000 {
                    let level = if run < 3 { target } else { f64::INFINITY };
                    let b = budget(60.0, Some(5), 1);
                    let (r, left, m) = go_on(&inst, &bounds, &mut best, b, from.take(), level);
                    assert!(
                        r.lower_bound <= target.min(opt) + 1e-9 || (r.complete && run < 3),
                        "seed {seed}, run {run}: {} proven, {m} found, below {target}",
                        r.lower_bound
                    );
                    if r.complete {
                        break;
                    }
                    from = left;
                }
            }
        }
        assert!(reached >= 3, "{reached} of 4 boards proved their target");
    }
}
