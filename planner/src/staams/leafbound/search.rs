//! The search of the leaf relaxation ([`super`]): least times under the time lags, kept
//! incrementally as branches add lags, and the branching on clashing overlaps and on hops'
//! routes.

use super::super::instance::{HOME, StationId};
use super::{At, EPS, Hop, Iv, Leaf, Piece, Route, surely_apart};

/// How many first stations on the way a hop's other routes branch on by name in the quick
/// bound of every leaf (see [`Leaf::ways`]; the branch and bound's hard bound, where open
/// leaves alone hold a proof back, names all). One proves the 10-task board of seed 6 (0.1 %
/// short without); two, four and eight changed no other board's result (seed 8 stays 3 %
/// short; with a 32 times larger [`super::super::exact`] leaf cap, four and eight raise its
/// bound from 16.57 to 16.74 and 16.80 s, against its best plan's 17.09 s). Session 39, in
/// node-limited runs: three in every leaf proves 12-task board 0, five 14/6, at 10-60 % more
/// time per node, where the hard bound at the end closes both at no cost beyond the scatter.
pub(super) const VIA: usize = 1;

/// How deep the search's branches may nest (it recurses once per branch): a node this deep
/// counts at its value, like the nodes left at the cap. Every branch adds a lag, and each
/// route through a station first a hop of its own, so without it the depth is bounded by
/// the cap alone, and below a loose incumbent a 16 384-node search of a 10-task leaf
/// overflowed a test thread's 2 MB stack.
pub(super) const DEPTH: usize = 400;

impl Leaf<'_> {
    /// The least value of the relaxation (searched below `ub`), infinite where its lags
    /// admit no timing.
    pub(super) fn least(&mut self, ub: f64) -> f64 {
        match self.times() {
            Some(es) => self.search(es, ub),
            None => f64::INFINITY,
        }
    }

    /// Earliest times of the base lags alone (from zero), or `None` on a positive cycle.
    pub(super) fn times(&self) -> Option<Vec<f64>> {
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
            let (lo, hi) = if x < self.base {
                (self.first[x], self.first[x + 1])
            } else {
                (0, 0)
            };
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
            self.depth += 1;
            let v = self.search(es, ub);
            self.depth -= 1;
            v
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
    pub(super) fn index_lags(&mut self) {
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
        self.base = self.nodes;
    }

    /// A timing's value: its makespan, and for a prefix what the rest adds
    /// ([`super::prefix_bound`]).
    fn value(&self, es: &[f64]) -> f64 {
        let home = self.ends.iter().map(|&e| es[e]).fold(0.0, f64::max);
        match self.prefix_ends(es) {
            Some((ends, work)) => super::prefix_value(home, ends, work),
            None => home,
        }
    }

    /// For a prefix ([`super::prefix_bound`]): the arms' prefix ends in timing `es` (at
    /// least their relaxed free times), and the work still to come.
    fn prefix_ends(&self, es: &[f64]) -> Option<([f64; 2], f64)> {
        let s = self.shift.as_ref()?;
        let end = |a: usize| s.last[a].map_or(s.time[a], |p| s.time[a].max(Self::at(es, p)));
        Some(([end(0), end(1)], s.work))
    }

    /// What a child is searched under: the best value so far, or for a prefix `ub`, as
    /// a bound taken at each timing the search stops at needs them all below `ub`.
    fn cut(&self, ub: f64, best: f64) -> f64 {
        if self.shift.is_some() {
            ub
        } else {
            ub.min(best)
        }
    }

    /// Keeps a timing the search stops at below `ub` (for a prefix).
    fn stop_at(&mut self, es: &[f64], value: f64) {
        if let Some((ends, _)) = self.prefix_ends(es)
            && let Some(s) = self.shift.as_mut()
        {
            s.frontier.push((value, ends));
        }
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

    /// The least times from hop `h`'s station to its destination through each other
    /// station first (its travel there, then the closed travel on), the `via + 1` least
    /// ([`super::Effort::via`]), least first.
    fn ways(&self, h: usize) -> Vec<(f64, StationId)> {
        let Some(cx) = self.cx else {
            return Vec::new();
        };
        let hop = &self.hops[h];
        let arm = &cx.inst.arms[hop.arm];
        let closed = &cx.relax.arms[hop.arm];
        let mut ways: Vec<(f64, StationId)> = (0..arm.stations.len())
            .filter(|&x| x != hop.from && x != hop.to)
            .map(|x| (arm.travel(hop.from, x) + closed.travel(x, hop.to), x))
            .filter(|w| w.0.is_finite())
            .collect();
        let keep = self.via.saturating_add(1).min(ways.len());
        if keep < ways.len() {
            ways.select_nth_unstable_by(keep, |x, y| x.0.total_cmp(&y.0));
            ways.truncate(keep);
        }
        ways.sort_by(|x, y| x.0.total_cmp(&y.0));
        ways
    }

    /// Searches the child where hop `h` goes to station `x` first: its direct travel
    /// there, a stay at `x`, and a hop of its own from `x` on (open like any other).
    fn via(&mut self, es: &[f64], h: usize, x: StationId, ub: f64) -> f64 {
        let Some(cx) = self.cx else {
            return f64::INFINITY;
        };
        let Hop {
            arm: a,
            from: p,
            to: q,
            dep,
            arr,
            ..
        } = self.hops[h];
        let t = cx.inst.arms[a].travel(p, x);
        let marks = (self.ivs.len(), self.clashing.len(), self.hops.len());
        let (ax, dx) = (self.nodes, self.nodes + 1);
        self.nodes += 2;
        self.extra.resize(self.nodes, Vec::new());
        let mut es = es.to_vec();
        es.extend([0.0, 0.0]);
        self.push_iv(Iv {
            arm: a,
            from: (dep, 0.0),
            to: (dep, t),
            what: Piece::Travel(p, x),
            hop: None,
        });
        if x != HOME {
            self.push_iv(Iv {
                arm: a,
                from: (ax, 0.0),
                to: (dx, 0.0),
                what: Piece::Stay(x),
                hop: None,
            });
        }
        if let Some(l) = cx.legs {
            self.push_iv(Iv {
                arm: a,
                from: (dx, 0.0),
                to: (dx, l.out_min[a][x]),
                what: Piece::Out(x),
                hop: None,
            });
        }
        let on = cx.inst.arms[a].travel(x, q);
        if on.is_finite() {
            let h2 = self.hops.len();
            self.hops.push(Hop {
                arm: a,
                from: x,
                to: q,
                dep: dx,
                arr,
                direct: on,
            });
            self.routes.push(Route::Open);
            self.push_iv(Iv {
                arm: a,
                from: (dx, 0.0),
                to: (dx, on),
                what: Piece::Travel(x, q),
                hop: Some(h2),
            });
        }
        let lags = [
            (dep, ax, t),
            (ax, dep, -t),
            (ax, dx, 0.0),
            (dx, arr, cx.relax.arms[a].travel(x, q)),
        ];
        let value = self.child(&es, &lags, ub);
        self.ivs.truncate(marks.0);
        self.clashing.truncate(marks.1);
        self.hops.truncate(marks.2);
        self.routes.truncate(marks.2);
        self.nodes -= 2;
        self.extra.truncate(self.nodes);
        value
    }

    /// Adds an interval, and the pairs it makes with the other arm's intervals that cannot
    /// overlap.
    fn push_iv(&mut self, iv: Iv) {
        self.ivs.push(iv);
        self.pair_with_earlier(self.ivs.len() - 1);
    }

    /// Adds the pairs (arm 0's interval, arm 1's) that interval `i` makes with the other
    /// arm's intervals before it and that cannot overlap.
    pub(super) fn pair_with_earlier(&mut self, i: usize) {
        let Some(cx) = self.cx else {
            return;
        };
        let x = &self.ivs[i];
        for (j, y) in self.ivs[..i].iter().enumerate() {
            if y.arm != x.arm && surely_apart(cx.inst, cx.legs, x, y) {
                self.clashing.push(if x.arm == 0 { (i, j) } else { (j, i) });
            }
        }
    }

    /// Searches the node whose least times are `es`.
    pub(super) fn search(&mut self, es: Vec<f64>, ub: f64) -> f64 {
        self.searched += 1;
        let value = self.value(&es);
        if value >= ub - EPS {
            return value;
        }
        if self.searched >= self.cap || self.depth >= DEPTH {
            self.stop_at(&es, value);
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
                best = best.min(self.child(&es, &[lag], self.cut(ub, best)));
            }
            return best.max(value);
        }
        // An open hop whose direct travel, left at its departure now, would clash: it is
        // either direct (arrival exactly one direct travel after departure) or another route
        // (through a named first station, or at least the time through the next).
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
            self.stop_at(&es, value);
            if self.shift.is_none()
                && self
                    .routes
                    .iter()
                    .all(|r| matches!(r, Route::Open | Route::Direct))
            {
                self.terminals.push((value, es));
            }
            return value;
        };
        let (dep, arr, direct) = {
            let hop = &self.hops[h];
            (hop.dep, hop.arr, hop.direct)
        };
        let mut best = f64::INFINITY;
        self.routes[h] = Route::Direct;
        let lags = [(dep, arr, direct), (arr, dep, -direct)];
        best = best.min(self.child(&es, &lags, self.cut(ub, best)));
        // Any other route has a first station on the way: one of the VIA nearest (by the
        // time through it), each a branch, or another, which takes at least the time
        // through the next nearest.
        let ways = self.ways(h);
        self.routes[h] = Route::Via;
        for &(_, x) in ways.iter().take(self.via) {
            best = best.min(self.via(&es, h, x, self.cut(ub, best)));
        }
        if let Some(&(rest, _)) = ways.get(self.via) {
            self.routes[h] = Route::Other;
            best = best.min(self.child(&es, &[(dep, arr, rest)], self.cut(ub, best)));
        }
        self.routes[h] = Route::Open;
        best.max(value)
    }
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};

    use super::super::super::clash::Occupancy;
    use rand_chacha::ChaCha8Rng;

    use super::super::Effort;
    use super::*;

    /// Arm 1 glues `r` from 6 s to 8 s. Arm 0 glues `p` until 7 s, then `q`: its direct
    /// travel `p -> q` (1 s) and a stay at `x` (on the way, 0.5 s + 0.6 s) clash with arm 1
    /// at `r`; the other way, through home, takes 10 s. Homes are 5 s (arm 1: 6 s) away.
    struct PastR;

    impl crate::staams::ClashOracle for PastR {
        fn clash(&self, arm0: Occupancy, arm1: Occupancy) -> bool {
            arm1 == Occupancy::Dwell(1)
                && matches!(arm0, Occupancy::Travel(1, 2) | Occupancy::Dwell(3))
        }
    }

    /// Without naming `x` the relaxation lets arm 0 take "some other route" of 1.1 s
    /// while arm 1 stays at `r` (15.1 s); through `x` it must wait for arm 1 (or arm 1 for
    /// it), and the best timing is a plan: arm 1 arrives at `r` at 7.5 s, as arm 0 leaves
    /// `x` for `q`, and is home at 15.5 s.
    #[test]
    fn a_route_through_a_clashing_station_is_not_free() {
        use std::sync::Arc;

        use super::super::super::schedule::{Stations, Visit};
        use super::super::{LegTables, leaf_bound};
        use crate::staams::{ActionSpec, InstanceBuilder, Sequences};

        let mut b = InstanceBuilder::new();
        let arms = [b.arm("left"), b.arm("right")];
        let [p, q, x, r] = ["p", "q", "x", "r"].map(|n| b.location(n, None));
        for l in [p, q, x] {
            b.station(arms[0], l);
        }
        b.station(arms[1], r);
        let glue = |l| vec![ActionSpec::new("glue", Some([2.0, 2.0]), vec![l])];
        for (name, l) in [("o1", p), ("o2", q), ("o3", r)] {
            b.task(name, vec![], glue(l));
        }
        // arm 0: 1 = p, 2 = q, 3 = x; arm 1: 1 = r
        let travel = |a: usize, f: usize, t: usize| -> f64 {
            let (f, t) = (f.min(t), f.max(t));
            match (a, f, t) {
                (1, 0, 1) => 6.0,
                (0, 0, _) => 5.0,
                (0, 1, 2) => 1.0,
                (0, 1, 3) => 0.5,
                (0, 2, 3) => 0.6,
                _ => 0.0,
            }
        };
        let inst = b.build(travel, Arc::new(PastR)).unwrap();
        let relax = inst.metric_closure();
        let legs = LegTables::new(&inst).unwrap();
        let visit = |task, st| Visit {
            task,
            stations: Stations::from_slice(&[st]),
        };
        let mut seqs = Sequences::default();
        seqs.arms.push(vec![visit(0, 1), visit(1, 2)]);
        seqs.arms.push(vec![visit(2, 1)]);
        let (bound, plan) = leaf_bound(
            &inst,
            &relax,
            Some(&legs),
            &seqs,
            f64::INFINITY,
            Effort::quick(1024),
        );
        assert!((bound - 15.5).abs() < 1e-6, "bound {bound}");
        // The bound's best timing routes a hop through x, which a plan of direct hops
        // cannot take; the best of those waits for arm 1 (16 s).
        assert!(plan.is_none_or(|p| p.makespan >= 16.0 - 1e-6));
    }

    /// A leaf with base lags `edges` over `nodes` time points and nothing else.
    fn graph(nodes: usize, edges: Vec<(usize, usize, f64)>) -> Leaf<'static> {
        let mut leaf = Leaf::new(None, Effort::quick(0), 0);
        leaf.nodes = nodes;
        leaf.edges = edges;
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
