//! A clash-aware lower bound for fixed arm sequences (a leaf of the branch and bound).
//!
//! Whatever the timing of given sequences, and whatever route an arm takes between two
//! actions (direct, via home, via any station), each arm's timeline is a series of *stays*
//! (from the last arrival at a station to the first departure from it, its actions inside;
//! two actions in a row at one station make two stays, as the arm may step away between
//! them) joined by *hops*: a hop leaves its station at `d` on some travel out of it, which lasts
//! at least the shortest travel out; it arrives at `a >= d + closed travel`, its last travel
//! lasting at least the shortest travel in. Tasks wait for their predecessors and a
//! single-task `max_gap` caps the time between its two tasks. Two occupancies of the two
//! arms cannot overlap when they surely clash: two stays whose dwells clash, or a stay and
//! a hop's first (last) travel when *every* travel out of (into) that station clashes with
//! the dwell. A hop's route is branched on when its direct travel would clash: either it
//! is direct (the arm is on that travel from departure to arrival, which then clash with
//! the other arm's stays and direct travels as the oracle says), or it is any other route
//! and takes at least the detour (the least time through some other station). Whatever
//! else a route does in between is relaxed. The least makespan of that
//! relaxation is found by branching on the clashing overlaps (either one first), with
//! earliest times from a longest-path pass over the time lags at the root; a branch's new
//! lag raises only the times it moves (from the parent's, along the lags out of them), and
//! a positive cycle, which means no timing exists, shows as the new lag's own tail being
//! raised. The search stops at `cap` nodes, the bound then being the least value of
//! its open nodes. Where a node's timing has no overlap left and no hop on another route,
//! it may be a plan as it stands ([`super::leafplan`]).

use super::clash::Occupancy;
use super::instance::{ArmId, HOME, Instance, StationId};
use super::leafplan::{Step, realize};
use super::schedule::{Schedule, Sequences};

const EPS: f64 = 1e-9;

/// Per arm, which stations' travels out of (into) them all clash with a dwell of the
/// other arm: `out[a][p * n_other + r]` when every travel of arm `a` from `p` clashes with
/// the other arm dwelling at `r`; `into` the same for travels to `p`. Also the shortest
/// travel out of and into each station.
pub(super) struct LegTables {
    out: [Vec<bool>; 2],
    into: [Vec<bool>; 2],
    out_min: [Vec<f64>; 2],
    in_min: [Vec<f64>; 2],
    /// `detour[a][p * n + q]`: the least time from `p` to `q` by any route but the direct
    /// travel (through at least one other station).
    detour: [Vec<f64>; 2],
    n: [usize; 2],
}

impl LegTables {
    /// The tables of a two-arm instance (`None` otherwise).
    pub(super) fn new(inst: &Instance) -> Option<LegTables> {
        if inst.arms.len() != 2 {
            return None;
        }
        let n = [inst.arms[0].stations.len(), inst.arms[1].stations.len()];
        let mut t = LegTables {
            out: [vec![false; n[0] * n[1]], vec![false; n[1] * n[0]]],
            into: [vec![false; n[0] * n[1]], vec![false; n[1] * n[0]]],
            out_min: [vec![f64::INFINITY; n[0]], vec![f64::INFINITY; n[1]]],
            in_min: [vec![f64::INFINITY; n[0]], vec![f64::INFINITY; n[1]]],
            detour: [
                vec![f64::INFINITY; n[0] * n[0]],
                vec![f64::INFINITY; n[1] * n[1]],
            ],
            n,
        };
        let closed = inst.metric_closure();
        for a in 0..2 {
            let (na, nb) = (n[a], n[1 - a]);
            let arm = &inst.arms[a];
            for p in 0..na {
                for x in (0..na).filter(|&x| x != p) {
                    t.out_min[a][p] = t.out_min[a][p].min(arm.travel(p, x));
                    t.in_min[a][p] = t.in_min[a][p].min(arm.travel(x, p));
                }
                for q in (0..na).filter(|&q| q != p) {
                    t.detour[a][p * na + q] = (0..na)
                        .filter(|&x| x != p && x != q)
                        .map(|x| arm.travel(p, x) + closed.arms[a].travel(x, q))
                        .fold(f64::INFINITY, f64::min);
                }
                for r in 1..nb {
                    let dwell = Occupancy::Dwell(r);
                    t.out[a][p * nb + r] = (0..na)
                        .filter(|&x| x != p)
                        .all(|x| inst.clashes_surely(a, Occupancy::Travel(p, x), dwell));
                    t.into[a][p * nb + r] = (0..na)
                        .filter(|&x| x != p)
                        .all(|x| inst.clashes_surely(a, Occupancy::Travel(x, p), dwell));
                }
            }
        }
        Some(t)
    }
}

/// A time point of the relaxation plus an offset.
type At = (usize, f64);

/// An interval of one arm's timeline, with what it occupies.
struct Iv {
    arm: ArmId,
    from: At,
    to: At,
    what: Piece,
    /// For a hop's direct travel: the hop (the interval exists only if the hop is direct).
    hop: Option<usize>,
}

/// A hop between two stays: departure and arrival nodes, its direct travel time and the
/// least time of any other route.
struct Hop {
    dep: usize,
    arr: usize,
    direct: f64,
    detour: f64,
}

/// What a hop's route is known to be.
#[derive(Clone, Copy, PartialEq)]
enum Route {
    Open,
    Direct,
    Other,
}

#[derive(Clone, Copy)]
enum Piece {
    /// A stay at a station (not home).
    Stay(StationId),
    /// The first travel of a hop out of the station.
    Out(StationId),
    /// The last travel of a hop into the station.
    In(StationId),
    /// A hop's direct travel.
    Travel(StationId, StationId),
}

struct Leaf {
    nodes: usize,
    /// `t[v] >= t[u] + lag`: the base lags of every node of the search.
    edges: Vec<(usize, usize, f64)>,
    /// The base lags by their tail: `out[first[u]..first[u + 1]]` leave `u`.
    first: Vec<usize>,
    out: Vec<(usize, f64)>,
    /// Per time point, the lags the current search node adds out of it.
    extra: Vec<Vec<(usize, f64)>>,
    /// Scratch for [`Leaf::add_lag`].
    stack: Vec<usize>,
    /// Each arm's final arrival home.
    ends: Vec<usize>,
    ivs: Vec<Iv>,
    /// Pairs of intervals (arm 0, arm 1) that cannot overlap.
    clashing: Vec<(usize, usize)>,
    hops: Vec<Hop>,
    /// Per hop, its route in the current search node.
    routes: Vec<Route>,
    searched: usize,
    cap: usize,
    /// Timings of the searched nodes with no overlap left and no hop on another route,
    /// with their values: candidate plans.
    terminals: Vec<(f64, Vec<f64>)>,
    /// Per arm, its hops and actions in the time points above (to build a plan from a
    /// timing).
    steps: Vec<Vec<Step>>,
}

impl Leaf {
    /// Earliest times of the base lags alone (from zero), or `None` on a positive cycle.
    fn times(&self) -> Option<Vec<f64>> {
        let mut es = vec![0.0; self.nodes];
        for _round in 0..=self.nodes {
            let mut changed = false;
            for &(u, v, lag) in &self.edges {
                if es[u] + lag > es[v] + EPS {
                    es[v] = es[u] + lag;
                    changed = true;
                }
            }
            if !changed {
                return Some(es);
            }
        }
        None
    }

    /// Adds the lag `t[v] >= t[u] + lag` to the node's lags and raises `es` (the least
    /// times of the lags before) to the least times with it, visiting only what it moves.
    /// `false` on a positive cycle, which must run through the new lag: then `u` itself
    /// is raised. The lag stays in `extra` either way; the caller pops it.
    fn add_lag(&mut self, es: &mut [f64], (u, v, lag): (usize, usize, f64)) -> bool {
        self.extra[u].push((v, lag));
        if es[u] + lag <= es[v] + EPS {
            return true;
        }
        es[v] = es[u] + lag;
        let mut stack = std::mem::take(&mut self.stack);
        stack.clear();
        stack.push(v);
        let mut feasible = true;
        'walk: while let Some(x) = stack.pop() {
            let (lo, hi) = (self.first[x], self.first[x + 1]);
            for &(y, l) in self.out[lo..hi].iter().chain(&self.extra[x]) {
                if es[x] + l > es[y] + EPS {
                    if y == u {
                        feasible = false;
                        break 'walk;
                    }
                    es[y] = es[x] + l;
                    stack.push(y);
                }
            }
        }
        self.stack = stack;
        feasible
    }

    /// Removes the last lag added out of `u`.
    fn pop_lag(&mut self, u: usize) {
        self.extra[u].pop();
    }

    /// Searches the child with lags `lags` added to the node whose least times are `es`.
    fn child(&mut self, es: &[f64], lags: &[(usize, usize, f64)], ub: f64) -> f64 {
        let mut es = es.to_vec();
        let mut added = 0;
        let mut feasible = true;
        for &lag in lags {
            added += 1;
            if !self.add_lag(&mut es, lag) {
                feasible = false;
                break;
            }
        }
        let value = if feasible {
            self.search(es, ub)
        } else {
            self.searched += 1;
            f64::INFINITY
        };
        for &(u, _, _) in lags[..added].iter().rev() {
            self.pop_lag(u);
        }
        value
    }

    /// Indexes the base lags by their tail ([`Leaf::out`]).
    fn index_lags(&mut self) {
        self.first = vec![0; self.nodes + 1];
        for &(u, _, _) in &self.edges {
            self.first[u + 1] += 1;
        }
        for u in 0..self.nodes {
            self.first[u + 1] += self.first[u];
        }
        let mut next = self.first.clone();
        self.out = vec![(0, 0.0); self.edges.len()];
        for &(u, v, lag) in &self.edges {
            self.out[next[u]] = (v, lag);
            next[u] += 1;
        }
        self.extra = vec![Vec::new(); self.nodes];
    }

    fn makespan(&self, es: &[f64]) -> f64 {
        self.ends.iter().map(|&e| es[e]).fold(0.0, f64::max)
    }

    fn at(es: &[f64], p: At) -> f64 {
        es[p.0] + p.1
    }

    /// Whether interval `i` exists in the current node (a direct travel only once its hop
    /// is known to be direct).
    fn live(&self, i: usize) -> bool {
        self.ivs[i]
            .hop
            .is_none_or(|h| self.routes[h] == Route::Direct)
    }

    fn overlaps(x: (f64, f64), y: (f64, f64)) -> bool {
        x.0 < y.1 - EPS && y.0 < x.1 - EPS
    }

    fn span(es: &[f64], iv: &Iv) -> (f64, f64) {
        (Self::at(es, iv.from), Self::at(es, iv.to))
    }

    /// Searches the node whose least times are `es`.
    fn search(&mut self, es: Vec<f64>, ub: f64) -> f64 {
        self.searched += 1;
        let value = self.makespan(&es);
        if value >= ub - EPS || self.searched >= self.cap {
            return value;
        }
        let overlap = self.clashing.iter().find(|&&(i, j)| {
            self.live(i)
                && self.live(j)
                && Self::overlaps(Self::span(&es, &self.ivs[i]), Self::span(&es, &self.ivs[j]))
        });
        if let Some(&(i, j)) = overlap {
            let mut best = f64::INFINITY;
            for (a, b) in [(i, j), (j, i)] {
                // a ends before b starts: t[b.from] + off >= t[a.to] + off'.
                let (x, y) = (&self.ivs[a], &self.ivs[b]);
                let lag = (x.to.0, y.from.0, x.to.1 - y.from.1);
                best = best.min(self.child(&es, &[lag], ub.min(best)));
            }
            return best.max(value);
        }
        // An open hop whose direct travel, left at its departure now, would clash: it is
        // either direct (arrival exactly one direct travel after departure) or another route
        // (at least the detour's time).
        // The other side may be an open hop's direct travel too (where it would be now).
        let candidate = |i: usize| -> Option<(f64, f64)> {
            match self.ivs[i].hop {
                Some(h) if self.routes[h] == Route::Open => {
                    let d = es[self.hops[h].dep];
                    Some((d, d + self.hops[h].direct))
                }
                _ => self.live(i).then(|| Self::span(&es, &self.ivs[i])),
            }
        };
        let open = self.clashing.iter().find_map(|&(i, j)| {
            for (m, o) in [(i, j), (j, i)] {
                let Some(h) = self.ivs[m].hop else { continue };
                if self.routes[h] != Route::Open {
                    continue;
                }
                if let (Some(x), Some(y)) = (candidate(m), candidate(o))
                    && Self::overlaps(x, y)
                {
                    return Some(h);
                }
            }
            None
        });
        let Some(h) = open else {
            if !self.routes.contains(&Route::Other) {
                self.terminals.push((value, es));
            }
            return value;
        };
        let (dep, arr, direct, detour) = {
            let hop = &self.hops[h];
            (hop.dep, hop.arr, hop.direct, hop.detour)
        };
        let mut best = f64::INFINITY;
        self.routes[h] = Route::Direct;
        let lags = [(dep, arr, direct), (arr, dep, -direct)];
        best = best.min(self.child(&es, &lags, ub.min(best)));
        if detour.is_finite() {
            self.routes[h] = Route::Other;
            best = best.min(self.child(&es, &[(dep, arr, detour)], ub.min(best)));
        }
        self.routes[h] = Route::Open;
        best.max(value)
    }
}

/// A lower bound on the makespan of every timing of `seqs` (see the module doc); `relax` is
/// `inst` with closed travel times, `legs` its [`LegTables`]. Values at or above `ub` are
/// not refined further. Also the best plan among the searched timings that are plans as
/// they stand (validated), if any is below `ub`.
pub(super) fn leaf_bound(
    inst: &Instance,
    relax: &Instance,
    legs: Option<&LegTables>,
    seqs: &Sequences,
    ub: f64,
    cap: usize,
) -> (f64, Option<Schedule>) {
    let n = inst.tasks.len();
    let mut leaf = Leaf {
        nodes: 0,
        edges: Vec::new(),
        first: Vec::new(),
        out: Vec::new(),
        extra: Vec::new(),
        stack: Vec::new(),
        ends: Vec::new(),
        ivs: Vec::new(),
        clashing: Vec::new(),
        hops: Vec::new(),
        routes: Vec::new(),
        searched: 0,
        cap,
        terminals: Vec::new(),
        steps: vec![Vec::new(); seqs.arms.len()],
    };
    let node = |leaf: &mut Leaf| {
        leaf.nodes += 1;
        leaf.nodes - 1
    };
    // [task] -> (start node of its first action, (start node, duration) of its last)
    let mut span = vec![(usize::MAX, (usize::MAX, 0.0)); n];
    for (a, seq) in seqs.arms.iter().enumerate() {
        let acts: Vec<(usize, usize, StationId, f64)> = seq
            .iter()
            .flat_map(|v| {
                v.stations
                    .iter()
                    .enumerate()
                    .map(move |(k, &s)| (v.task, k, s, inst.duration(v.task, k)))
            })
            .collect();
        if acts.is_empty() {
            continue;
        }
        // Leave home: departure at d >= 0.
        let mut at = HOME;
        let mut depart = node(&mut leaf);
        let mut stay_from: Option<At> = None;
        let mut prev_end: Option<At> = None;
        for (i, &(task, k, s, dur)) in acts.iter().enumerate() {
            let start = node(&mut leaf);
            if s != at || prev_end.is_none() {
                let arrive = hop(
                    &mut leaf,
                    legs,
                    inst,
                    relax,
                    a,
                    (at, s),
                    depart,
                    prev_end,
                    stay_from,
                );
                leaf.edges.push((arrive, start, 0.0));
                stay_from = Some((arrive, 0.0));
                at = s;
            } else if let Some(end) = prev_end {
                // Same station again: the arm may step away in between, so the stay ends
                // with the last action and a new one starts with this one.
                leaf.edges.push((end.0, start, end.1));
                if let Some(from) = stay_from {
                    leaf.ivs.push(Iv {
                        arm: a,
                        from,
                        to: end,
                        what: Piece::Stay(at),
                        hop: None,
                    });
                }
                stay_from = Some((start, 0.0));
            }
            leaf.steps[a].push(Step::Act {
                task,
                k,
                station: s,
                start,
            });
            if span[task].0 == usize::MAX {
                span[task].0 = start;
            }
            span[task].1 = (start, dur);
            prev_end = Some((start, dur));
            // The next hop's departure (or the trip home after the last action).
            let last = i + 1 == acts.len();
            if last || acts[i + 1].2 != s {
                depart = node(&mut leaf);
            }
        }
        // Home after the last action.
        if prev_end.is_some() {
            let home = hop(
                &mut leaf,
                legs,
                inst,
                relax,
                a,
                (at, HOME),
                depart,
                prev_end,
                stay_from,
            );
            leaf.ends.push(home);
        }
    }
    for t in 0..n {
        let (first, _) = span[t];
        if first == usize::MAX {
            continue;
        }
        for &p in inst.preds(t) {
            let (last, dur) = span[p].1;
            if last != usize::MAX {
                leaf.edges.push((last, first, dur));
            }
        }
    }
    for p in &inst.precedences {
        if let (Some(g), [f], [t]) = (p.max_gap, p.first.as_slice(), p.then.as_slice()) {
            let ((last, dur), first) = (span[*f].1, span[*t].0);
            if last != usize::MAX && first != usize::MAX {
                // start(t) <= end(f) + g
                leaf.edges.push((first, last, -(g + dur)));
            }
        }
    }
    if inst.arms.len() == 2 {
        let clash = |x: &Iv, y: &Iv| -> bool {
            match (x.what, y.what) {
                (Piece::Stay(p), Piece::Stay(r)) => {
                    inst.clashes_surely(x.arm, Occupancy::Dwell(p), Occupancy::Dwell(r))
                }
                (Piece::Stay(r), Piece::Out(p)) | (Piece::Out(p), Piece::Stay(r)) => {
                    let (mover, other) = if matches!(x.what, Piece::Out(_)) {
                        (x.arm, y.arm)
                    } else {
                        (y.arm, x.arm)
                    };
                    legs.is_some_and(|l| r != HOME && l.out[mover][p * l.n[other] + r])
                }
                (Piece::Stay(r), Piece::In(p)) | (Piece::In(p), Piece::Stay(r)) => {
                    let (mover, other) = if matches!(x.what, Piece::In(_)) {
                        (x.arm, y.arm)
                    } else {
                        (y.arm, x.arm)
                    };
                    legs.is_some_and(|l| r != HOME && l.into[mover][p * l.n[other] + r])
                }
                (Piece::Travel(f, t), Piece::Stay(r)) if r != HOME => {
                    inst.clashes_surely(x.arm, Occupancy::Travel(f, t), Occupancy::Dwell(r))
                }
                (Piece::Stay(r), Piece::Travel(f, t)) if r != HOME => {
                    inst.clashes_surely(x.arm, Occupancy::Dwell(r), Occupancy::Travel(f, t))
                }
                (Piece::Travel(f, t), Piece::Travel(g, u)) => {
                    inst.clashes_surely(x.arm, Occupancy::Travel(f, t), Occupancy::Travel(g, u))
                }
                _ => false,
            }
        };
        for (i, x) in leaf.ivs.iter().enumerate().filter(|(_, x)| x.arm == 0) {
            for (j, y) in leaf.ivs.iter().enumerate().filter(|(_, y)| y.arm == 1) {
                if clash(x, y) {
                    leaf.clashing.push((i, j));
                }
            }
        }
    }
    leaf.routes = vec![Route::Open; leaf.hops.len()];
    leaf.index_lags();
    let bound = match leaf.times() {
        Some(es) => leaf.search(es, ub),
        None => f64::INFINITY,
    };
    let mut terminals = std::mem::take(&mut leaf.terminals);
    terminals.sort_by(|x, y| x.0.total_cmp(&y.0));
    let plan = terminals
        .iter()
        .filter(|(v, _)| *v < ub - EPS)
        .find_map(|(_, es)| realize(inst, seqs, &leaf.steps, es))
        .filter(|p| p.makespan < ub - EPS);
    (bound, plan)
}

/// Adds arm `a`'s hop `from → to` leaving at node `depart`: the departure after the last
/// action (`prev_end`), the stay it ends (from `stay_from`), the arrival node (returned) at
/// least the closed travel later, and with `legs` its first and last travel and its direct
/// travel; and the hop as a step of the arm's plan.
#[allow(clippy::too_many_arguments)]
fn hop(
    leaf: &mut Leaf,
    legs: Option<&LegTables>,
    inst: &Instance,
    relax: &Instance,
    a: ArmId,
    (from, to): (StationId, StationId),
    depart: usize,
    prev_end: Option<At>,
    stay_from: Option<At>,
) -> usize {
    leaf.steps[a].push(Step::Hop {
        from,
        to,
        dep: depart,
    });
    if let Some(end) = prev_end {
        leaf.edges.push((end.0, depart, end.1));
        if let Some(start) = stay_from {
            leaf.ivs.push(Iv {
                arm: a,
                from: start,
                to: (depart, 0.0),
                what: Piece::Stay(from),
                hop: None,
            });
        }
    }
    leaf.nodes += 1;
    let arrive = leaf.nodes - 1;
    leaf.edges
        .push((depart, arrive, relax.arms[a].travel(from, to)));
    if let Some(l) = legs {
        add_hop(leaf, l, inst, a, from, to, depart, arrive);
        leaf.ivs.push(Iv {
            arm: a,
            from: (depart, 0.0),
            to: (depart, l.out_min[a][from]),
            what: Piece::Out(from),
            hop: None,
        });
        leaf.ivs.push(Iv {
            arm: a,
            from: (arrive, -l.in_min[a][to]),
            to: (arrive, 0.0),
            what: Piece::In(to),
            hop: None,
        });
    }
    arrive
}

/// Registers the hop of arm `a` from `p` (departure node `dep`) to `q` (arrival `arr`):
/// its direct travel as an interval that exists once the hop is known to be direct.
#[allow(clippy::too_many_arguments)]
fn add_hop(
    leaf: &mut Leaf,
    legs: &LegTables,
    inst: &Instance,
    a: ArmId,
    p: StationId,
    q: StationId,
    dep: usize,
    arr: usize,
) {
    let direct = inst.arms[a].travel(p, q);
    if p == q || !direct.is_finite() {
        return;
    }
    leaf.ivs.push(Iv {
        arm: a,
        from: (dep, 0.0),
        to: (dep, direct),
        what: Piece::Travel(p, q),
        hop: Some(leaf.hops.len()),
    });
    leaf.hops.push(Hop {
        dep,
        arr,
        direct,
        detour: legs.detour[a][p * legs.n[a] + q],
    });
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;

    /// A leaf with base lags `edges` over `nodes` time points and nothing else.
    fn graph(nodes: usize, edges: Vec<(usize, usize, f64)>) -> Leaf {
        let mut leaf = Leaf {
            nodes,
            edges,
            first: Vec::new(),
            out: Vec::new(),
            extra: Vec::new(),
            stack: Vec::new(),
            ends: Vec::new(),
            ivs: Vec::new(),
            clashing: Vec::new(),
            hops: Vec::new(),
            routes: Vec::new(),
            searched: 0,
            cap: 0,
            terminals: Vec::new(),
            steps: Vec::new(),
        };
        leaf.index_lags();
        leaf
    }

    /// Lags added one at a time ([`Leaf::add_lag`]) give the least times that
    /// Bellman–Ford from zero gives for all of them together, and a positive cycle exactly
    /// when it finds one; popping them restores the base.
    #[test]
    fn added_lags_give_the_least_times_of_all_lags() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let (mut cycles, mut checked) = (0, 0);
        for _case in 0..400 {
            let n = rng.random_range(2..12);
            // A chain-like base (forward lags, some backward caps as max_gaps make).
            let mut base = Vec::new();
            for v in 1..n {
                base.push((rng.random_range(0..v), v, rng.random_range(0.0..3.0)));
            }
            for _ in 0..rng.random_range(0..3) {
                let (u, v) = (rng.random_range(0..n), rng.random_range(0..n));
                if u > v {
                    base.push((u, v, -rng.random_range(2.0..9.0)));
                }
            }
            let mut leaf = graph(n, base.clone());
            let Some(start) = leaf.times() else { continue };
            let mut es = start.clone();
            let mut all = base.clone();
            let mut added = Vec::new();
            for _ in 0..rng.random_range(1..6) {
                let (u, v) = (rng.random_range(0..n), rng.random_range(0..n));
                if u == v {
                    continue;
                }
                let lag = (u, v, rng.random_range(-2.0..4.0));
                all.push(lag);
                added.push(u);
                let feasible = leaf.add_lag(&mut es, lag);
                let reference = graph(n, all.clone()).times();
                assert_eq!(feasible, reference.is_some(), "lags {all:?}");
                checked += 1;
                let Some(want) = reference else {
                    cycles += 1;
                    break;
                };
                for (x, (&got, &want)) in es.iter().zip(&want).enumerate() {
                    assert!((got - want).abs() < 1e-6, "t[{x}] {got} against {want}");
                }
            }
            for &u in added.iter().rev() {
                leaf.pop_lag(u);
            }
            assert!(leaf.extra.iter().all(Vec::is_empty));
            assert_eq!(leaf.times(), Some(start));
        }
        assert!(
            cycles >= 20 && checked >= 600,
            "{cycles} cycles, {checked} checks"
        );
    }
}
