//! Branch and bound over allocation, order and stations, for small instances.
//!
//! Tasks are appended one at a time, to either arm, in non-decreasing order of their
//! start time on relaxed timing (clashes and `max_gap`s dropped; only a task whose
//! `max_gap` predecessor is on the same arm with more work in between than the gap is
//! never appended, as no timing can make that feasible). Every pair of arm
//! sequences has exactly one such append order, so the tree holds each leaf once. A node is
//! pruned when its bound reaches the incumbent: the arms' return home, the critical path of
//! the remaining tasks (which all start no earlier than the last appended one), the
//! remaining load split over the arms that can take it, and up to 24 tasks the arms' tours
//! through the remaining tasks at the best split ([`super::bounds::Tours`]; exact where the
//! tables hold every task). Where the arms clash, a child also gets the clash-aware bound
//! of its prefix ([`prefix`]: the waits its clashes force count against the rest's
//! load and tours). A leaf's relaxed makespan bounds
//! every real timing of its sequences; its clash-aware bound ([`super::leafbound`]:
//! clashing stays never overlap, nor a stay and a travel that surely clashes with it;
//! single-task `max_gap`s hold) bounds them tighter, and where that reaches the incumbent
//! the leaf is done. Else the decoder times it for real, and the bound stays in the proven
//! bound unless a plan reaches it.
//!
//! The tree is cut, level by level, into subtrees that are searched least bound first on
//! the solver's workers ([`parallel`]).
//!
//! Two pruning rules compare on relaxed timing only: a state no earlier than one already
//! visited with the same tasks done, stations and storage slots (`dominated`), and a
//! storage-free station chain that ends where another ends sooner. Both also compare the
//! work since the first task of each `max_gap` still open, which the gap rule above reads
//! (session 32: without it, `f, x` took `x, f`'s place at their common station and lost
//! the only order that keeps `f`'s gap; `tests.rs`). Without clashes they lose nothing.
//! With clashes a pruned prefix can combine with the rest better than the kept one (the
//! generated 14-task board of seed 0 finished claiming 24.045 s where a 24.001 s plan
//! exists; `staams_bounds.rs` has a 5-task case), so they are used only
//! where the arms never clash ([`super::ClashOracle::never`]) or one arm does everything
//! (the other parked at home, a clash is static). Every claim is then a theorem of the
//! bounds alone.
//!
mod above;
mod bound;
mod parallel;
mod pending;
mod prefix;
mod proofs;
mod setup;
mod split;
mod visited;

use std::cell::RefCell;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use super::bounds::Bounds;
use super::decode::{Evaluation, evaluate};
use super::instance::{ArmId, HOME, Instance, StationId, TaskId};
use super::leafbound::{Effort, LegTables, leaf_bound};
use super::schedule::{Sequences, Stations, Visit};
pub use above::Above;
pub(super) use pending::Pending;
use pending::{OPEN_LEAVES, OpenLeaf};
use visited::{Memo, push_bits};

const EPS: f64 = 1e-9;
/// Search nodes of one clash-aware leaf bound. A hop's route branches three ways since
/// session 19 (direct, through the nearest station, through another), and at 256 nodes the
/// crowded cells' bound came within 20 % of the optimum on 12 of 24 boards (16 or more at
/// 1024; `serial_bound_holds_against_brute_force_on_crowded_cells`).
const LEAF_CAP: usize = 1024;
/// What the branch and bound achieved.
#[derive(Debug, Clone)]
pub struct ExactResult {
    /// Best feasible plan (the incumbent passed in, or better).
    pub best: Option<Evaluation>,
    /// Proven lower bound on the optimal makespan.
    pub lower_bound: f64,
    /// True when the search finished (not cut by the deadline).
    pub complete: bool,
    /// Nodes expanded.
    pub nodes: u64,
    /// Children the clash-aware prefix bound pruned ([`Search::prefix_clash_bound`]).
    pub prefix_cuts: u64,
    /// Where the run pruned below its incumbent: the bounds of the subtrees it pruned
    /// between its level and the incumbent.
    pub above: Above,
}

/// Done tasks (bits), arm stations, used storage slots (bits), in one word list.
type StateKey = Vec<u64>;

struct Search<'a> {
    inst: &'a Instance,
    /// `inst` with metric-closed travel times ([`Instance::metric_closure`]): every
    /// relaxed time and bound uses these, so pruning stays sound when certified travel
    /// times break the triangle inequality; leaves are timed on `inst` itself.
    relax: &'a Instance,
    b: &'a Bounds,
    pmin: Vec<f64>,
    station: Vec<StationId>,
    time: Vec<f64>,
    end: Vec<f64>,
    done: Vec<bool>,
    used: Vec<bool>,
    seqs: Sequences,
    best: Option<Evaluation>,
    /// The makespan of `best` (infinite without one).
    found: f64,
    /// Where the search prunes: `found`, or less where a run searches only below a target
    /// ([`resume_branch_and_bound`]'s `target`).
    ub: f64,
    /// The least bound of the open leaves not in `open_leaves`.
    unresolved: f64,
    /// Leaves whose clash-aware bound stayed under the incumbent of the time and the
    /// decoder did not reach it: their sequences, their bound, and that incumbent.
    open_leaves: Vec<OpenLeaf>,
    open: f64,
    deadline: Instant,
    node_limit: Option<u64>,
    timed_out: bool,
    nodes: u64,
    /// Children whose prefix bound reached the incumbent where their full bound did not.
    prefix_cuts: u64,
    /// The bounds of the subtrees pruned between `ub` and `found`, where `ub` is lower.
    above: Above,
    /// `[d]`: the prefix timings' arm ends of the current node at depth `d` (tasks done),
    /// where its prefix bound searched them ([`prefix`]); its children start from them.
    fronts: Vec<Option<Vec<[f64; 2]>>>,
    progress: &'a mut dyn FnMut(f64, f64),
    /// Visited states by (done set, arm stations, used slots): their time vectors (shared
    /// by the threads of a parallel run).
    seen: Arc<Memo>,
    /// `[t]`: `(f, max_gap)` of every `starts_after_end(f, t, max_gap)` with one task on
    /// each side.
    gaps_into: Vec<Vec<(TaskId, f64)>>,
    /// `[t][a]`: [`Instance::can_do`].
    cando: Vec<Vec<bool>>,
    /// `[a][t]`: the finite `b.edge[a][u][t]` as `(value, u)`, least first.
    into: Vec<Vec<Vec<(f64, TaskId)>>>,
    /// Which travels surely clash with which dwells (for the leaf bound).
    legs: Option<LegTables>,
    /// `[t][a]`: every station chain of `t` on arm `a` (in the order of the actions'
    /// station lists) with the storage locations it uses; a chain using a location twice is
    /// left out. A node keeps those whose storage is still free.
    all_chains: Vec<Vec<Vec<(Stations, Stations)>>>,
    /// `[a][st * n + t]`: from arm `a`'s station `st` (closed travel), the least travel to a
    /// first station of `t` and the least such travel plus `t`'s processing from there.
    go: Vec<Vec<(f64, f64)>>,
    /// `[u * n + t]`: `b.io[u][t]` plus the root's Held–Karp penalties of `u`'s exit and
    /// `t`'s entry ([`Bounds::node_pi`]; empty without them).
    pio: Vec<f64>,
    /// Reused buffers of [`Search::bound`], [`Search::forest`] and [`Search::dominated`].
    scratch: RefCell<Scratch>,
    /// The states the tours proved no better than the incumbent ([`proofs`]).
    proofs: RefCell<proofs::TourProofs>,
    /// The incumbent makespan's bits, shared by the searches of a parallel run.
    shared_ub: Option<&'a AtomicU64>,
    /// While splitting a parallel run: the depth at which nodes become jobs instead of
    /// being searched, the path to the current node, and the jobs so far.
    split: Option<usize>,
    /// The instance's arms never clash ([`super::ClashOracle::never`]) or only one arm
    /// works: only then are the two dominance rules (a visited state no later, a
    /// storage-free chain ending sooner) theorems, so only then are they used.
    dominance: bool,
    path: Vec<Child>,
    jobs: Vec<parallel::Job>,
}

/// Buffers [`Search::bound`], [`Search::forest`] and [`Search::dominated`] reuse from
/// node to node.
#[derive(Default)]
struct Scratch {
    head: Vec<f64>,
    forced: Vec<f64>,
    capable: Vec<bool>,
    rem: Vec<TaskId>,
    dist: Vec<f64>,
    inside: Vec<bool>,
    key: Vec<u64>,
    times: Vec<f64>,
    /// Per remaining task, its least entry plus processing on each of two arms.
    split: Vec<[f64; 2]>,
    /// [`split::best_split`]'s buffers.
    halves: split::SplitScratch,
    /// The current child's [`Search::rest_work`], once its full bound computed it.
    rest_work: Option<f64>,
}

#[derive(Clone)]
struct Child {
    task: TaskId,
    arm: ArmId,
    stations: Stations,
    start: f64,
    end: f64,
    /// The node's bound without the spanning forest ([`Search::bound`]).
    lb: f64,
    /// What the forest form of the load adds the forest to, and over how many arms.
    base: f64,
    arms: usize,
}

impl Search<'_> {
    /// The station chains of `t` on arm `a` whose storage slots are still free.
    fn chains(&self, t: TaskId, a: ArmId) -> impl Iterator<Item = &Stations> {
        self.all_chains[t][a]
            .iter()
            .filter(|(_, slots)| slots.iter().all(|&l| !self.used[l]))
            .map(|(c, _)| c)
    }

    /// True when `t` (first station `s0`) appended to arm `a` misses a `max_gap` whatever the
    /// timing: its `first` task is on the same arm, and the work and (closed) travel in
    /// between alone take longer than the gap. No schedule with these sequences exists.
    fn misses_gap(&self, t: TaskId, a: ArmId, s0: StationId) -> bool {
        let arm = &self.relax.arms[a];
        self.gaps_into[t].iter().any(|&(f, gap)| {
            self.work_since(a, f)
                .is_some_and(|w| w + arm.travel(self.station[a], s0) > gap + 1e-7)
        })
    }

    /// The work and (closed) travel on arm `a` since `f` ended there; `None` when `f` is
    /// not on `a`.
    fn work_since(&self, a: ArmId, f: TaskId) -> Option<f64> {
        let seq = &self.seqs.arms[a];
        let arm = &self.relax.arms[a];
        let i = seq.iter().rposition(|v| v.task == f)?;
        let mut at = *seq[i].stations.last().unwrap_or(&HOME);
        let mut elapsed = 0.0;
        for v in &seq[i + 1..] {
            for (k, &s) in v.stations.iter().enumerate() {
                elapsed += arm.travel(at, s) + self.inst.duration(v.task, k);
                at = s;
            }
        }
        Some(elapsed)
    }

    fn timing(&self, t: TaskId, a: ArmId, chain: &[StationId]) -> (f64, f64) {
        let arm = &self.relax.arms[a];
        let release = self
            .inst
            .preds(t)
            .iter()
            .map(|&p| self.end[p])
            .fold(0.0, f64::max);
        let mut at = self.station[a];
        let mut time = self.time[a];
        let mut start = 0.0;
        for (k, &s) in chain.iter().enumerate() {
            time += arm.travel(at, s);
            if k == 0 {
                time = time.max(release);
                start = time;
            }
            time += self.inst.duration(t, k);
            at = s;
        }
        (start, time)
    }

    fn leaf(&mut self) {
        let relaxed = (0..self.inst.arms.len())
            .map(|a| self.time[a] + self.relax.arms[a].travel(self.station[a], HOME))
            .fold(0.0, f64::max);
        if relaxed >= self.ub - EPS {
            self.above.add(relaxed);
            return;
        }
        // The clash-aware leaf bound first: where it reaches the incumbent, no timing of
        // these sequences can beat it and the decoder need not run. Else the decoder's
        // timing, and the bound's best timing, may be better plans.
        let ub = self.ub;
        let (v, plan) = leaf_bound(
            self.inst,
            self.relax,
            self.legs.as_ref(),
            &self.seqs,
            ub,
            Effort::quick(LEAF_CAP),
        );
        if v >= ub - EPS {
            self.above.add(v);
            return;
        }
        if let Some(p) = plan {
            self.improve(Evaluation {
                schedule: p,
                violation: 0.0,
                unusable_travels: 0,
            });
        }
        if let Ok(ev) = evaluate(self.inst, &self.seqs)
            && ev.feasible()
        {
            self.improve(ev);
        }
        // Any timing of these sequences is at least `v`: the leaf stays open at `v`
        // (the proof's bound is the least of that and the incumbent). The leaf bound's
        // search prunes at the incumbent and stops at its node cap: where a better one
        // comes later, the leaf is bounded again against it at the end.
        let v = v.max(relaxed);
        if v < self.ub - EPS {
            if self.open_leaves.len() < OPEN_LEAVES {
                self.open_leaves.push(OpenLeaf {
                    seqs: self.seqs.clone(),
                    bound: v,
                    against: ub,
                    hard_against: f64::INFINITY,
                });
            } else {
                // No room to bound it again later: bounded hard now, against the
                // incumbent now, and what stays open goes into the proven bound.
                let (hard, _) = leaf_bound(
                    self.inst,
                    self.relax,
                    self.legs.as_ref(),
                    &self.seqs,
                    self.ub,
                    pending::HARD,
                );
                let v = v.max(hard);
                if v < self.ub - EPS {
                    self.unresolved = self.unresolved.min(v);
                }
            }
        }
    }

    /// Keeps `ev` (feasible) if it beats the incumbent.
    fn improve(&mut self, ev: Evaluation) {
        let v = ev.schedule.makespan;
        if v < self.found - EPS {
            self.found = v;
            self.best = Some(ev);
            if v < self.ub - EPS {
                self.ub = v;
                if let Some(u) = self.shared_ub {
                    // A positive f64's bits order as the number does.
                    u.fetch_min(v.to_bits(), Ordering::Relaxed);
                }
            }
            // the static bound: the leaves left open so far say nothing of the subtrees
            // not yet searched (the proven bound is known at the end)
            (self.progress)(v, self.b.lower_bound.min(v));
        }
    }

    /// True when a visited state with the same tasks done, the same arm stations and the
    /// same storage slots used was at least as early in every respect (arm times, last
    /// start, the releases of the remaining tasks): everything reachable from here is
    /// reachable from there no later (relaxed timing).
    fn dominated(&mut self, last: (f64, ArmId)) -> bool {
        let mut sc = self.scratch.borrow_mut();
        let Scratch { key, times, .. } = &mut *sc;
        times.clear();
        times.extend_from_slice(&self.time);
        times.push(last.0);
        for t in 0..self.inst.tasks.len() {
            if !self.done[t] && !self.inst.preds(t).is_empty() {
                let r = self
                    .inst
                    .preds(t)
                    .iter()
                    .filter(|&&p| self.done[p])
                    .map(|&p| self.end[p])
                    .fold(0.0, f64::max);
                times.push(r);
            }
        }
        // The state key in one word list: done tasks, arm stations, used slots.
        key.clear();
        push_bits(key, &self.done);
        key.extend(self.station.iter().map(|&s| s as u64));
        push_bits(key, &self.used);
        // Each `max_gap` from a done task to one not done: the arm it is on and the work
        // since, as `misses_gap` reads them. A state with more work since `f` may miss the
        // gap where this one keeps it, so it does not dominate (`f, x` against `x, f`
        // with both at `x`'s station: `a_state_that_misses_a_gap_later_...`).
        for t in 0..self.inst.tasks.len() {
            if self.done[t] {
                continue;
            }
            for &(f, _) in &self.gaps_into[t] {
                if !self.done[f] {
                    continue;
                }
                let on =
                    (0..self.inst.arms.len()).find_map(|a| self.work_since(a, f).map(|w| (a, w)));
                if let Some((a, w)) = on {
                    key.push(a as u64);
                    times.push(w);
                }
            }
        }
        self.seen.dominated(key, times)
    }

    /// Searches below the current node, whose subtree no plan beats `bound` in (its full
    /// bound, or the job's): at the deadline the children not searched count in the open
    /// bound with their own bound, but never below `bound`.
    fn dfs(&mut self, remaining: usize, last: (f64, ArmId), bound: f64) {
        self.sync();
        if remaining > 0 && self.dominance && !self.seen.full() && self.dominated(last) {
            return;
        }
        self.nodes += 1;
        let out = match self.node_limit {
            Some(limit) => self.nodes >= limit,
            // at every node: on 17-20 tasks a node's bound can take milliseconds, and a
            // clock read (~25 ns) is a small part of the cheapest node (~10 µs)
            None => Instant::now() >= self.deadline,
        };
        if out {
            self.timed_out = true;
        }
        if remaining == 0 {
            self.leaf();
            return;
        }
        let inst = self.inst;
        let gaps = self.gaps_into.iter().any(|g| !g.is_empty());
        let mut kids: Vec<Child> = Vec::new();
        for t in 0..inst.tasks.len() {
            if self.done[t] || !inst.preds(t).iter().all(|&p| self.done[p]) {
                continue;
            }
            for a in 0..inst.arms.len() {
                if !inst.can_do(t, a) {
                    continue;
                }
                // (last station, end, travel) of the storage-free chains kept so far
                let mut seen: Vec<(StationId, f64, f64)> = Vec::new();
                for chain in self.chains(t, a) {
                    if self.misses_gap(t, a, *chain.first().unwrap_or(&HOME)) {
                        continue;
                    }
                    let (s, e) = self.timing(t, a, chain);
                    if s < last.0 - EPS || (s <= last.0 + EPS && a < last.1) {
                        continue;
                    }
                    // A storage-free chain is dominated by one ending at the same station
                    // sooner, and, where a `max_gap` may span it, with no more travel: the
                    // sooner one may have waited less and travelled more, and the work
                    // since a gap's first task is what `misses_gap` reads.
                    let free = chain.iter().all(|&x| {
                        inst.location_of(a, x)
                            .is_none_or(|l| inst.locations[l].storage.is_none())
                    });
                    let lastst = *chain.last().unwrap_or(&HOME);
                    if free && self.dominance {
                        let travel = if gaps {
                            let arm = &self.relax.arms[a];
                            let mut at = self.station[a];
                            chain.iter().fold(0.0, |sum, &x| {
                                let d = arm.travel(at, x);
                                at = x;
                                sum + d
                            })
                        } else {
                            0.0
                        };
                        if seen
                            .iter()
                            .any(|p| p.0 == lastst && p.1 <= e && p.2 <= travel)
                        {
                            continue;
                        }
                        seen.push((lastst, e, travel));
                    }
                    kids.push(Child {
                        task: t,
                        arm: a,
                        stations: chain.clone(),
                        start: s,
                        end: e,
                        lb: 0.0,
                        base: 0.0,
                        arms: 0,
                    });
                }
            }
        }
        for k in &mut kids {
            let undo = self.apply(k);
            (k.lb, k.base, k.arms) = self.bound(k.start);
            self.revert(k, undo);
        }
        kids.sort_by(|x, y| x.lb.total_cmp(&y.lb).then(x.end.total_cmp(&y.end)));
        for (i, k) in kids.iter().enumerate() {
            if k.lb >= self.ub - EPS {
                for r in &kids[i..] {
                    self.above.add(r.lb.max(bound));
                }
                break;
            }
            // and before each child's full bound: at 19-20 tasks the children of one node
            // can take 50-90 ms of tour splits, which ran the search past its deadline
            if self.node_limit.is_none() && i > 0 && Instant::now() >= self.deadline {
                self.timed_out = true;
            }
            if self.timed_out {
                self.leave(&kids[i..], remaining - 1, bound);
                return;
            }
            let undo = self.apply(k);
            let fb = self.full_bound(k, undo.0, remaining - 1);
            if fb >= self.ub - EPS {
                self.above.add(fb.max(bound));
            } else if self.split.is_some() {
                self.split_at(k, fb.max(bound), remaining - 1);
            } else {
                // (the path to the node, for the children a cut search leaves)
                self.path.push(k.clone());
                self.dfs(remaining - 1, (k.start, k.arm), fb.max(bound));
                self.path.pop();
            }
            self.revert(k, undo);
        }
    }

    /// Child `k`'s full bound (applied, its arm at `from` before, `remaining` tasks after
    /// it): the forest or Held–Karp load and the tours ([`Search::forest_bound`]), and
    /// where it has children, its prefix's clash-aware bound ([`Search::prefix_clash_bound`];
    /// a child that is a leaf gets the leaf bound, on the same sequences, first).
    fn full_bound(&mut self, k: &Child, from: StationId, remaining: usize) -> f64 {
        let mut fb = self.forest_bound(k);
        if fb < self.ub - EPS && remaining > 0 {
            fb = fb.max(self.prefix_clash_bound(k, from, fb));
            if fb >= self.ub - EPS {
                self.prefix_cuts += 1;
            }
        }
        fb
    }

    fn apply(&mut self, k: &Child) -> (StationId, f64) {
        let undo = (self.station[k.arm], self.time[k.arm]);
        for &s in &k.stations {
            if let Some(l) = self.inst.location_of(k.arm, s)
                && self.inst.locations[l].storage.is_some()
            {
                self.used[l] = true;
            }
        }
        self.station[k.arm] = *k.stations.last().unwrap_or(&HOME);
        self.time[k.arm] = k.end;
        self.end[k.task] = k.end;
        self.done[k.task] = true;
        self.seqs.arms[k.arm].push(Visit {
            task: k.task,
            stations: k.stations.clone(),
        });
        undo
    }

    fn revert(&mut self, k: &Child, undo: (StationId, f64)) {
        for &s in &k.stations {
            if let Some(l) = self.inst.location_of(k.arm, s)
                && self.inst.locations[l].storage.is_some()
            {
                self.used[l] = false;
            }
        }
        self.station[k.arm] = undo.0;
        self.time[k.arm] = undo.1;
        self.done[k.task] = false;
        self.seqs.arms[k.arm].pop();
    }
}

/// When the branch and bound stops: at a deadline, or after a number of nodes (then the
/// clock is ignored and the search is reproducible).
#[derive(Debug, Clone, Copy)]
pub struct Budget {
    /// Wall-clock deadline (used when `nodes` is `None`).
    pub deadline: Instant,
    /// Node limit.
    pub nodes: Option<u64>,
    /// Threads searching at once under a deadline (a node-limited search runs on one, so
    /// that it is reproducible).
    pub workers: usize,
}

/// Runs the branch and bound until it finishes or its budget is spent: on
/// `budget.workers` threads ([`parallel`]) under a deadline, on this one under a node limit
/// (then the search is the same on any machine). `progress` gets each better plan's
/// makespan with the static bound (`bounds.lower_bound`, at most that makespan): what the
/// search proves is known only when it ends.
pub fn branch_and_bound(
    inst: &Instance,
    bounds: &Bounds,
    incumbent: Option<Evaluation>,
    budget: Budget,
    progress: &mut dyn FnMut(f64, f64),
) -> ExactResult {
    resume_branch_and_bound(
        inst,
        bounds,
        incumbent,
        budget,
        None,
        f64::INFINITY,
        progress,
    )
    .0
}

/// [`branch_and_bound`] from where an earlier run on the same instance and bounds left off
/// (`from`; from the root where `None`, or where it came from another instance), and what
/// this run leaves where its budget cuts it: a solve's later stage goes on from its first
/// stage's run instead of searching the same nodes again. The later run's bound counts
/// the earlier one's open leaves; nodes it pruned stay pruned, and the jobs it left are
/// searched at the level it pruned at, where that is below this run's incumbent.
///
/// Where `target` is below the incumbent, the run prunes at it, as if a plan of that
/// makespan were known: its tree is the nodes whose bound is under `target`; a plan it
/// finds is kept wherever it beats the incumbent, and where it finishes without one under
/// `target`, its bound is the least of `target` and its open leaves' (the solve's first
/// search goes below the incumbent first, `solve/climb.rs`).
pub(super) fn resume_branch_and_bound(
    inst: &Instance,
    bounds: &Bounds,
    incumbent: Option<Evaluation>,
    budget: Budget,
    from: Option<Pending>,
    target: f64,
    progress: &mut dyn FnMut(f64, f64),
) -> (ExactResult, Option<Pending>) {
    let closed = inst.metric_closure();
    let workers = if budget.nodes.is_some() {
        1
    } else {
        budget.workers.max(1)
    };
    parallel::run(
        inst, &closed, bounds, incumbent, budget, workers, from, target, progress,
    )
}

#[cfg(test)]
mod tests;
