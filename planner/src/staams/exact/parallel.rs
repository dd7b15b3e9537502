//! The branch and bound on several threads.
//!
//! The tree is cut into *jobs* (the paths of appends that reach the nodes of one depth),
//! level by level, until there are enough of them or they are [`SPLIT_DEPTH`] deep; a node
//! the bound prunes makes none. Every level of more than one job is cut on every thread at
//! once, in the same order as one thread would (10-task boards: the last level took
//! 0.1-0.26 s of a 0.6-0.8 s search when one thread cut it, the other idle; since session
//! 37 the levels above it too, whose nodes on 14-16 tasks cost about a millisecond each:
//! at 1 s, 16-task boards 2, 3, 5 and 7 and 14/4, two runs each, proven in 0.37-0.94 s
//! against 0.42-0.96 s with those levels on one thread, 16/2 in 2 915-2 945 nodes against
//! 9 552-19 397).
//! The jobs are searched least bound first: the plans that prune best are found sooner than
//! in depth-first order (on one thread too, which is how a node-limited, reproducible search
//! runs). The threads take jobs from that list in turn, each with its own [`Search`] (its own buffers), and share
//! two things: the memo of visited states (in locked shards), and the incumbent's makespan:
//! a thread that finds a better plan lowers it, and every node reads it before it expands.
//! Whatever the timing, every job is either searched to the end, pruned by an incumbent
//! some plan achieves, or (at the deadline) counted in the open bound: the proof holds as
//! on one thread.
//!
//! A run its budget cuts leaves what it did not search as jobs, for a later run to go on
//! from ([`super::pending`]).
//!
//! What differs from one thread: which of several plans of equal makespan is kept, and the
//! order in which the memo sees states, so a complete run's plan and node count may vary
//! from run to run (the node-limited, reproducible search stays on one thread).

use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, mpsc};

use super::super::bounds::Bounds;
use super::super::decode::Evaluation;
use super::super::instance::{ArmId, Instance};
use super::pending::{OpenLeaf, Pending};
use super::{Above, Budget, Child, EPS, ExactResult, Search};

/// The deepest the tree is cut into jobs. On the 10-task boards of seeds 0–9, one thread,
/// node counts: no cut 1 783 059 in all; cut at 2, 3, 4, 5, 6 and searched least
/// bound first 1 586 355, 1 446 446, 1 295 430, 1 191 651, 1 250 507, but from 5 on the
/// time per node grows faster than the count falls (4: −16 to −23 % time in all).
const SPLIT_DEPTH: usize = 4;

/// Jobs enough to cut no deeper: the levels grow by the tasks times the arms, and a
/// level's expansion runs on this thread alone (10 tasks: depth 4, 20 000 to 90 000 jobs;
/// 14 tasks: depth 3, 24 000; 20 tasks: depth 3, 67 000).
const JOBS: usize = 20_000;

/// A node where the tree is cut: the appends that reach it, and what its search starts
/// from.
#[derive(Clone)]
pub(super) struct Job {
    pub(super) path: Vec<Child>,
    pub(super) remaining: usize,
    pub(super) last: (f64, ArmId),
    /// The node's full bound when it was cut.
    pub(super) lb: f64,
    /// The position of the job it was cut from in its level (ties of `lb` keep that order,
    /// whichever thread cut them).
    pub(super) origin: usize,
    /// A child a cut search left before its full bound (`lb` is the cheap one): the full
    /// bound comes first when the job is searched.
    pub(super) fresh: bool,
    /// Where `fresh`: its parent's prefix timings ([`Search::prefix_clash_bound`]), which
    /// its own extends as it would have then.
    pub(super) front: Option<Vec<[f64; 2]>>,
}

/// Least bound first, ties in the order of the jobs they were cut from (a stable sort:
/// one job's cuts stay in the order of the search), so the order is the same whether one
/// thread cut them or several.
fn sort(jobs: &mut [Job]) {
    jobs.sort_by(|a, b| a.lb.total_cmp(&b.lb).then(a.origin.cmp(&b.origin)));
}

/// What the other threads are sent: a level to expand (the jobs, the counter that hands
/// them out, the depth to cut them to), or the jobs to search (`None`: the budget ran out
/// while the tree was cut, nothing to search).
enum Work {
    Level(Arc<Vec<Job>>, Arc<AtomicUsize>, usize),
    Search(Option<Arc<Vec<Job>>>),
}

/// What one thread's search leaves.
struct Share {
    best: Option<Evaluation>,
    unresolved: f64,
    open_leaves: Vec<OpenLeaf>,
    open: f64,
    nodes: u64,
    prefix_cuts: u64,
    above: Above,
    timed_out: bool,
    /// The children its search did not reach before its budget ran out, as jobs.
    left: Vec<Job>,
}

impl Search<'_> {
    /// Takes up the incumbent another thread found.
    pub(super) fn sync(&mut self) {
        if let Some(u) = self.shared_ub {
            let v = f64::from_bits(u.load(Ordering::Relaxed));
            if v < self.ub - EPS {
                self.ub = v;
                (self.progress)(v, self.b.lower_bound.min(v));
            }
        }
    }

    /// Child `k` (applied, full bound `lb`, `remaining` tasks after it) while splitting: a
    /// job at the split depth, searched on above it.
    pub(super) fn split_at(&mut self, k: &Child, lb: f64, remaining: usize) {
        self.path.push(k.clone());
        if Some(self.path.len()) == self.split || remaining == 0 {
            self.jobs.push(Job {
                path: self.path.clone(),
                remaining,
                last: (k.start, k.arm),
                lb,
                origin: 0,
                fresh: false,
                front: None,
            });
        } else {
            self.dfs(remaining, (k.start, k.arm), lb);
        }
        self.path.pop();
    }

    /// Expands the jobs of `level` that `next` hands out into their children at `depth`
    /// (unsorted); at the deadline the jobs not yet expanded stay as they are.
    fn expand(&mut self, level: &[Job], next: &AtomicUsize, depth: usize) -> Vec<Job> {
        self.split = Some(depth);
        loop {
            let i = next.fetch_add(1, Ordering::Relaxed);
            let Some(job) = level.get(i) else { break };
            let from = self.jobs.len();
            if self.timed_out || job.path.len() >= depth {
                // (a job a resumed cut had reached already stays as it is)
                self.jobs.push(job.clone());
            } else {
                self.search_job(job);
            }
            for cut in &mut self.jobs[from..] {
                cut.origin = i;
            }
        }
        self.split = None;
        std::mem::take(&mut self.jobs)
    }

    /// Searches the jobs `next` hands out until none is left or the deadline passes.
    fn run_jobs(&mut self, jobs: &[Job], next: &AtomicUsize) {
        while !self.timed_out {
            let Some(job) = jobs.get(next.fetch_add(1, Ordering::Relaxed)) else {
                break;
            };
            self.search_job(job);
        }
    }

    /// Searches below `job`'s node, unless the incumbent (another thread's, maybe) prunes
    /// it: applies its path, searches, and reverts the path in reverse.
    fn search_job(&mut self, job: &Job) {
        self.sync();
        if job.lb >= self.ub - EPS {
            self.above.add(job.lb);
            return;
        }
        // (the prefix timings kept are those of another job's nodes)
        self.fronts.iter_mut().for_each(|f| *f = None);
        let undo: Vec<_> = job.path.iter().map(|k| self.apply(k)).collect();
        self.path.clone_from(&job.path);
        // a child a cut search left gets the full bound it would have had then
        let lb = match (job.fresh, job.path.last(), undo.last()) {
            (true, Some(k), Some(u)) => {
                if let Some(f) = self.fronts.get_mut(job.path.len() - 1) {
                    f.clone_from(&job.front);
                }
                self.full_bound(k, u.0, job.remaining)
            }
            _ => job.lb,
        };
        if lb < self.ub - EPS {
            self.dfs(job.remaining, job.last, lb.max(job.lb));
        } else {
            self.above.add(lb.max(job.lb));
        }
        self.path.clear();
        for (k, u) in job.path.iter().zip(undo).rev() {
            self.revert(k, u);
        }
    }

    fn share(self) -> Share {
        Share {
            best: self.best,
            unresolved: self.unresolved,
            open_leaves: self.open_leaves,
            open: self.open,
            nodes: self.nodes,
            prefix_cuts: self.prefix_cuts,
            above: self.above,
            timed_out: self.timed_out,
            left: self.jobs,
        }
    }
}

/// [`super::branch_and_bound`] on `workers` threads (this one included), from the root or
/// from where an earlier run on the same instance and bounds left off (`from`); `closed`
/// is `inst`'s metric closure; pruning at `target` where it is below the incumbent (and
/// at the earlier run's level where that is lower). Also what this run leaves unsearched,
/// where its budget cut it (none where a thread failed).
#[allow(clippy::too_many_arguments)]
pub(super) fn run(
    inst: &Instance,
    closed: &Instance,
    bounds: &Bounds,
    incumbent: Option<Evaluation>,
    budget: Budget,
    workers: usize,
    from: Option<Pending>,
    target: f64,
    progress: &mut dyn FnMut(f64, f64),
) -> (ExactResult, Option<Pending>) {
    let ub = AtomicU64::new(f64::INFINITY.to_bits());
    let next = AtomicUsize::new(0);
    let mut s = Search::new(inst, closed, bounds, incumbent, budget, progress);
    s.ub = s.ub.min(target);
    let from = from.filter(|p| p.tasks == inst.tasks.len());
    let start = match from {
        Some(mut p) => {
            // (nothing pruned then is below its incumbent, were a worse one passed now;
            // the jobs it left are searched at the level it pruned at, no higher)
            s.unresolved = p.unresolved.min(p.ub);
            s.ub = s.ub.min(p.ub);
            s.open_leaves = p.leaves;
            sort(&mut p.jobs);
            p.jobs
        }
        None => vec![Job {
            path: Vec::new(),
            remaining: inst.tasks.len(),
            last: (0.0, 0),
            lb: f64::NEG_INFINITY,
            origin: 0,
            fresh: false,
            front: None,
        }],
    };
    // Where this run prunes: the incumbent's makespan, or a target below it.
    let level = s.ub;
    let found = s.found;
    s.above = Above::new(level, found);
    ub.store(level.to_bits(), Ordering::Relaxed);
    s.shared_ub = Some(&ub);
    // Every level on every thread (a level of one job on this one), in the order one
    // thread gives.
    let parallel = workers > 1;
    let memo = Arc::clone(&s.seen);
    let (mut shares, lost, jobs) = std::thread::scope(|scope| {
        // Each thread expands the levels it is sent, sends back the jobs it cut (and
        // whether its budget ran out), and at the end searches the jobs of all.
        let (cut_tx, cut_rx) = mpsc::channel::<(Vec<Job>, bool)>();
        let mut all_tx = Vec::new();
        let others: Vec<_> = (1..workers)
            .map(|_| {
                let (tx, rx) = mpsc::channel::<Work>();
                all_tx.push(tx);
                let cut_tx = cut_tx.clone();
                let (next, ub, memo) = (&next, &ub, &memo);
                scope.spawn(move || {
                    let mut quiet = |_: f64, _: f64| {};
                    let mut w = Search::new(inst, closed, bounds, None, budget, &mut quiet);
                    w.shared_ub = Some(ub);
                    w.above = Above::new(level, found);
                    w.seen = Arc::clone(memo);
                    w.sync();
                    // A send or a receive fails only when the other thread is gone.
                    while let Ok(work) = rx.recv() {
                        match work {
                            Work::Level(level, from, depth) => {
                                let cut = w.expand(&level, &from, depth);
                                if cut_tx.send((cut, w.timed_out)).is_err() {
                                    break;
                                }
                            }
                            Work::Search(Some(jobs)) => {
                                w.run_jobs(&jobs, next);
                                break;
                            }
                            Work::Search(None) => break,
                        }
                    }
                    w.share()
                })
            })
            .collect();
        drop(cut_tx);
        let mut lost = false;
        let mut jobs = start;
        let mut depth = jobs
            .iter()
            .map(|j| j.path.len())
            .min()
            .unwrap_or(SPLIT_DEPTH);
        while depth < SPLIT_DEPTH && jobs.len() < JOBS && !s.timed_out && !lost {
            depth += 1;
            let from = Arc::new(AtomicUsize::new(0));
            jobs = if parallel && jobs.len() > 1 {
                let level = Arc::new(jobs);
                for tx in &all_tx {
                    if tx
                        .send(Work::Level(Arc::clone(&level), Arc::clone(&from), depth))
                        .is_err()
                    {
                        lost = true;
                    }
                }
                let mut cut = s.expand(&level, &from, depth);
                for _ in 1..workers {
                    match cut_rx.recv() {
                        Ok((more, out)) => {
                            cut.extend(more);
                            // (a thread's budget ran out: so has this one's)
                            s.timed_out |= out;
                        }
                        // A thread that panicked before it sent took jobs with it: no proof.
                        Err(_) => lost = true,
                    }
                }
                cut
            } else {
                s.expand(&jobs, &from, depth)
            };
            sort(&mut jobs);
        }
        let jobs = Arc::new(jobs);
        for tx in &all_tx {
            // A thread that is gone has panicked: counted below.
            let _ = tx.send(Work::Search(
                (!s.timed_out && !lost).then(|| Arc::clone(&jobs)),
            ));
        }
        if !lost {
            s.run_jobs(&jobs, &next);
        }
        let mut all = Vec::new();
        for h in others {
            match h.join() {
                Ok(r) => all.push(r),
                // A thread that panicked leaves its jobs unsearched: no proof.
                Err(_) => lost = true,
            }
        }
        (all, lost, jobs)
    });
    // Jobs no thread took (the deadline passed first) stay open.
    let taken = next.load(Ordering::Relaxed).min(jobs.len());
    let mut open = jobs[taken..]
        .iter()
        .map(|j| j.lb)
        .fold(f64::INFINITY, f64::min);
    if lost {
        open = f64::NEG_INFINITY;
    }
    // The open leaves of every thread, bounded again against the incumbent now, and
    // harder where they alone hold the proof back (below what else is open).
    s.sync();
    let mut leaves = std::mem::take(&mut s.open_leaves);
    leaves.extend(
        shares
            .iter_mut()
            .flat_map(|sh| std::mem::take(&mut sh.open_leaves)),
    );
    let rest = shares
        .iter()
        .map(|sh| sh.open.min(sh.unresolved))
        .fold(open.min(s.open).min(s.unresolved), f64::min);
    let (open_leaves, cut) = s.close_leaves(&mut leaves, rest);
    s.timed_out |= cut;
    shares.push(s.share());
    let mut best: Option<Evaluation> = None;
    let (mut unresolved, mut nodes, mut timed_out) = (f64::INFINITY, 0, lost);
    let mut prefix_cuts = 0;
    let mut above = Above::new(level, found);
    let mut lefts = Vec::new();
    for sh in shares.drain(..) {
        above.merge(&sh.above);
        lefts.push(sh.left);
        unresolved = unresolved.min(sh.unresolved);
        open = open.min(sh.open);
        nodes += sh.nodes;
        prefix_cuts += sh.prefix_cuts;
        timed_out |= sh.timed_out;
        if let Some(b) = sh.best
            && best
                .as_ref()
                .is_none_or(|x| b.schedule.makespan < x.schedule.makespan - EPS)
        {
            best = Some(b);
        }
    }
    let ub = best
        .as_ref()
        .map_or(f64::INFINITY, |b| b.schedule.makespan)
        .min(level);
    let lb = ub
        .min(unresolved)
        .min(open_leaves)
        .min(open)
        .max(bounds.lower_bound.min(ub));
    // What is left: the jobs no thread took, and the children the searches left.
    let pending = (timed_out && !lost).then(|| {
        let mut left: Vec<Job> = jobs[taken..].to_vec();
        left.extend(lefts.into_iter().flatten());
        Pending {
            jobs: left,
            unresolved,
            leaves,
            ub,
            tasks: inst.tasks.len(),
        }
    });
    let result = ExactResult {
        best,
        lower_bound: lb,
        complete: !timed_out,
        nodes,
        prefix_cuts,
        above,
    };
    (result, pending)
}

#[cfg(test)]
mod tests {
    use super::super::branch_and_bound;
    use super::super::tests::{board, budget, one_thread};
    use crate::staams::{Bounds, evaluate};

    /// Without clashes the search's dominance rules are exact, so every complete run, on
    /// any number of threads and however the jobs fall to them, proves the one optimum:
    /// two threads find the makespan one thread finds, with a plan the decoder times at
    /// that makespan.
    #[test]
    fn two_threads_prove_the_optimum_one_thread_proves() {
        for seed in 0..4 {
            let inst = board(seed, false);
            let bounds = Bounds::new(&inst);
            let one = one_thread(&inst, &bounds);
            let two = branch_and_bound(&inst, &bounds, None, budget(60.0, None, 2), &mut |_, _| {});
            assert!(one.complete && two.complete, "seed {seed}");
            let m1 = one.best.as_ref().map(|b| b.schedule.makespan).unwrap();
            let plan = two.best.as_ref().unwrap();
            let m2 = plan.schedule.makespan;
            assert!(
                (m1 - m2).abs() < 1e-9,
                "seed {seed}: one thread {m1}, two {m2}"
            );
            assert!(
                (one.lower_bound - m1).abs() < 1e-9,
                "seed {seed}: {}",
                one.lower_bound
            );
            assert!(
                (two.lower_bound - m2).abs() < 1e-9,
                "seed {seed}: {}",
                two.lower_bound
            );
            let timed = evaluate(&inst, &plan.schedule.sequences).unwrap();
            assert!(timed.feasible() && (timed.schedule.makespan - m2).abs() < 1e-9);
        }
    }

    /// A run whose deadline has passed stops within a few hundred nodes, leaving most jobs
    /// untaken: their bounds stay open, so the bound it reports is still at or below the
    /// optimum, and it says it did not finish.
    #[test]
    fn a_cut_run_keeps_its_bound_below_the_optimum() {
        for seed in 0..4 {
            let inst = board(seed, true);
            let bounds = Bounds::new(&inst);
            let full = one_thread(&inst, &bounds);
            assert!(full.complete, "seed {seed}");
            let opt = full.best.as_ref().map(|b| b.schedule.makespan).unwrap();
            let cut = branch_and_bound(&inst, &bounds, None, budget(0.0, None, 2), &mut |_, _| {});
            assert!(!cut.complete, "seed {seed}: {} nodes", cut.nodes);
            assert!(cut.nodes < full.nodes, "seed {seed}");
            assert!(
                cut.lower_bound <= full.lower_bound + 1e-9,
                "seed {seed}: cut bound {} above the full search's {}",
                cut.lower_bound,
                full.lower_bound
            );
            assert!(cut.lower_bound >= bounds.lower_bound.min(opt) - 1e-9);
        }
    }
}
