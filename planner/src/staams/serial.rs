//! A bound for cells where the arms' bodies leave little room to work at the same time.
//!
//! Let `W_x` be the instants at which arm `x` works or travels (never at home: no action is
//! at home). Both fit in `[0, makespan]`, so `makespan >= |W_0| + |W_1| - |W_0 ∩ W_1|`.
//! While both arms work or travel, both are away from home, in one *overlap*: a maximal
//! interval with both arms away. An overlap starts when one arm leaves home (travels
//! `home → q`) while the other is away, and it evolves one occupancy change at a time
//! (dwell → travel out of it, travel → dwell at, or travel on from, its end), every pair
//! along the way clash-free. [`overlap`] collects every pair of occupancies reachable that
//! way; the occupancies of arm `x` in them are its *overlap set* `O_x`. So
//! `|W_0 ∩ W_1| <= w_x(O_x)`, the time arm `x` works or travels in `O_x`, and
//!
//! `makespan >= |W_0| + |W_1| - w_d(O_d)` for either arm `d`.
//!
//! That is a load in which arm `d`'s travels along `O_d` and its actions at `O_d` stations
//! cost nothing and everything else counts in full, serially. When every departure from
//! home clashes with everything the other arm can do away from home, no overlap exists and
//! the arms are strictly serial; showcases 1 and 2 at the bench are nearly so. The load is
//! bounded like the parallel one ([`super::bounds`]): least processing per task plus a
//! Held–Karp bound on the hops, over the case where both arms work (the single-arm cases
//! are bounded by the caller).
//!
//! Any set `C` of occupancies meeting every reachable pair works as well as `O_d`: at an
//! instant in `W_0 ∩ W_1` one arm is in `C`, so `|W_0 ∩ W_1| <= w(C)`. Besides the uniform
//! shares above, minimum weight covers ([`Overlap::cover`]) are tried; the best bound
//! counts.

use std::collections::VecDeque;

use super::clash::Occupancy;
use super::instance::{ArmId, HOME, Instance, StationId};

/// Pair states explored before giving up (then no serial bound is claimed).
const STATE_CAP: usize = 20_000;
/// Occupancy pair tables up to this size are always searched; larger ones only when at
/// most a quarter of the departures from home can start an overlap.
const SMALL: usize = 1 << 16;
/// Largest occupancy pair table built (arm 0 occupancies × arm 1 occupancies).
const PAIR_CAP: usize = 1 << 21;

/// Occupancies of each arm that can be part of an overlap.
#[derive(Debug, Clone)]
pub(super) struct Overlap {
    /// `[arm][s]`: dwelling at station `s` can overlap.
    pub dwell: [Vec<bool>; 2],
    /// `[arm][f * n + t]`: travelling `f → t` can overlap.
    pub travel: [Vec<bool>; 2],
    /// Every reachable pair `(arm 0 occupancy, arm 1 occupancy)`, numbered as [`occ`].
    pairs: Vec<(usize, usize)>,
    /// Stations per arm.
    n: [usize; 2],
}

/// How much of each occupancy's time counts on a serial load, per arm: `dwell[a][s]` of
/// actions at station `s`, `travel[a][f * n + t]` of travelling `f → t`.
#[derive(Debug, Clone)]
pub(super) struct Shares {
    dwell: [Vec<f64>; 2],
    travel: [Vec<f64>; 2],
}

/// Occupancy `i` of an arm with `n` stations: `0..n` dwell at `i` (0, home, unused),
/// `n + f * n + t` travel `f → t`.
fn occ(n: usize, i: usize) -> Occupancy {
    if i < n {
        Occupancy::Dwell(i)
    } else {
        let k = i - n;
        Occupancy::Travel(k / n, k % n)
    }
}

/// The occupancies that follow occupancy `i` (itself included): a dwell's travels out of
/// its station, a travel's dwell at its end and travels on from there. Arriving home ends
/// the overlap, so nothing follows a travel home.
fn next(n: usize, i: usize, out: &mut Vec<usize>) {
    out.clear();
    out.push(i);
    let from = if i < n {
        i
    } else {
        let t = (i - n) % n;
        if t == HOME {
            return;
        }
        out.push(t);
        t
    };
    for t in 0..n {
        if t != from {
            out.push(n + from * n + t);
        }
    }
}

fn away(n: usize, i: usize) -> bool {
    i != HOME && (i < n || (i - n) / n != (i - n) % n)
}

/// The overlap sets of a two-arm instance, or `None` when the arms overlap freely (in a
/// large instance more than a quarter of the departures from home can start an overlap,
/// or the search grows too large): such cells gain nothing from this bound.
pub(super) fn overlap(inst: &Instance) -> Option<Overlap> {
    if inst.arms.len() != 2 {
        return None;
    }
    let n = [inst.arms[0].stations.len(), inst.arms[1].stations.len()];
    let m = [n[0] + n[0] * n[0], n[1] + n[1] * n[1]];
    if m[0].saturating_mul(m[1]) > PAIR_CAP {
        return None;
    }
    // state[i * m1 + j]: 0 not looked at, 1 clash (or not both away), 2 reached.
    let mut state = vec![0u8; m[0] * m[1]];
    let mut queue = VecDeque::new();
    let mut push = |i: usize, j: usize, queue: &mut VecDeque<_>| -> bool {
        let k = i * m[1] + j;
        if state[k] == 0 {
            let free =
                away(n[0], i) && away(n[1], j) && !inst.clashes(0, occ(n[0], i), occ(n[1], j));
            state[k] = if free { 2 } else { 1 };
            if free {
                queue.push_back((i, j));
            }
        }
        state[k] == 2
    };
    // An overlap starts with a departure from home while the other arm is away. Where
    // many departures allow that, the arms overlap freely: give up early.
    let mut open = 0;
    for q in 1..n[0] {
        let mut any = false;
        for j in 0..m[1] {
            any |= push(n[0] + q, j, &mut queue);
        }
        open += usize::from(any);
    }
    for r in 1..n[1] {
        let mut any = false;
        for i in 0..m[0] {
            any |= push(i, n[1] + r, &mut queue);
        }
        open += usize::from(any);
    }
    if 4 * open > n[0] + n[1] && m[0] * m[1] > SMALL {
        return None;
    }
    let (mut ni, mut nj) = (Vec::new(), Vec::new());
    let mut states = 0;
    while let Some((i, j)) = queue.pop_front() {
        states += 1;
        if states > STATE_CAP {
            return None;
        }
        next(n[0], i, &mut ni);
        next(n[1], j, &mut nj);
        for &a in &ni {
            for &b in &nj {
                push(a, b, &mut queue);
            }
        }
    }
    let mut o = Overlap {
        dwell: [vec![false; n[0]], vec![false; n[1]]],
        travel: [vec![false; n[0] * n[0]], vec![false; n[1] * n[1]]],
        pairs: Vec::new(),
        n,
    };
    for i in 0..m[0] {
        for j in 0..m[1] {
            if state[i * m[1] + j] == 2 {
                o.pairs.push((i, j));
                for (x, k) in [(0, i), (1, j)] {
                    if k < n[x] {
                        o.dwell[x][k] = true;
                    } else {
                        o.travel[x][k - n[x]] = true;
                    }
                }
            }
        }
    }
    Some(o)
}

impl Overlap {
    /// `|W_0 ∩ W_1| <= λ w_0(O_0) + (1 - λ) w_1(O_1)`: arm 0's overlap parts count
    /// `1 - λ`, arm 1's `λ`, the rest in full.
    pub(super) fn uniform(&self, lambda: f64) -> Shares {
        let w = [1.0 - lambda, lambda];
        let pick = |a: usize, v: &[bool]| v.iter().map(|&x| if x { w[a] } else { 1.0 }).collect();
        Shares {
            dwell: [pick(0, &self.dwell[0]), pick(1, &self.dwell[1])],
            travel: [pick(0, &self.travel[0]), pick(1, &self.travel[1])],
        }
    }

    /// Any set `C` of occupancies that meets every reachable pair bounds the overlap:
    /// at an instant in `W_0 ∩ W_1` one of the two arms is in `C`, so
    /// `|W_0 ∩ W_1| <= w(C)`. Occupancies in `C` count nothing, the rest in full. `C` is
    /// a minimum weight cover (a minimum cut, König), weighing a dwell by the longest action
    /// at its station and a travel by `travel_factor` times its time.
    pub(super) fn cover(&self, inst: &Instance, travel_factor: f64) -> Shares {
        let n = self.n;
        let weight = |a: usize, k: usize| -> f64 {
            if k < n[a] {
                let mut w: f64 = 0.0;
                for t in 0..inst.tasks.len() {
                    for (i, _) in inst.tasks[t].actions.iter().enumerate() {
                        if inst.stations(t, a, i).contains(&k) {
                            w = w.max(inst.duration(t, i));
                        }
                    }
                }
                w
            } else {
                let (f, t) = ((k - n[a]) / n[a], (k - n[a]) % n[a]);
                travel_factor * inst.arms[a].travel(f, t)
            }
        };
        let mut left: Vec<usize> = self.pairs.iter().map(|p| p.0).collect();
        let mut right: Vec<usize> = self.pairs.iter().map(|p| p.1).collect();
        left.sort_unstable();
        left.dedup();
        right.sort_unstable();
        right.dedup();
        let caps: Vec<f64> = left
            .iter()
            .map(|&k| weight(0, k))
            .chain(right.iter().map(|&k| weight(1, k)))
            .collect();
        let edges: Vec<(usize, usize)> = self
            .pairs
            .iter()
            .filter_map(|&(i, j)| {
                Some((
                    left.binary_search(&i).ok()?,
                    left.len() + right.binary_search(&j).ok()?,
                ))
            })
            .collect();
        let cut = min_cover(left.len(), &caps, &edges);
        let mut sh = self.uniform(0.0);
        for a in 0..2 {
            sh.dwell[a].iter_mut().for_each(|x| *x = 1.0);
            sh.travel[a].iter_mut().for_each(|x| *x = 1.0);
        }
        for (idx, &k) in left.iter().chain(&right).enumerate() {
            if cut[idx] {
                let a = usize::from(idx >= left.len());
                if k < n[a] {
                    sh.dwell[a][k] = 0.0;
                } else {
                    sh.travel[a][k - n[a]] = 0.0;
                }
            }
        }
        sh
    }
}

/// A minimum weight vertex cover of a bipartite graph: nodes `0..split` on the left,
/// `split..caps.len()` on the right, `edges` left → right. Max flow (augmenting paths,
/// shortest first) from a source through the left nodes (capacity = weight) and the edges
/// (unbounded) to the right nodes and a sink; the cover is the left nodes the source cannot
/// reach in the residual graph and the right nodes it can.
fn min_cover(split: usize, caps: &[f64], edges: &[(usize, usize)]) -> Vec<bool> {
    let m = caps.len();
    let (src, sink) = (m, m + 1);
    // arcs: (to, residual capacity); arc k's reverse is k ^ 1.
    let mut to: Vec<usize> = Vec::new();
    let mut cap: Vec<f64> = Vec::new();
    let mut adj: Vec<Vec<usize>> = vec![Vec::new(); m + 2];
    let mut arc = |u: usize, v: usize, c: f64, to: &mut Vec<usize>, cap: &mut Vec<f64>| {
        adj[u].push(to.len());
        to.push(v);
        cap.push(c);
        adj[v].push(to.len());
        to.push(u);
        cap.push(0.0);
    };
    for (i, &c) in caps.iter().enumerate() {
        if i < split {
            arc(src, i, c, &mut to, &mut cap);
        } else {
            arc(i, sink, c, &mut to, &mut cap);
        }
    }
    for &(u, v) in edges {
        arc(u, v, f64::INFINITY, &mut to, &mut cap);
    }
    let reach = |cap: &[f64], prev: &mut Vec<usize>| -> bool {
        prev.iter_mut().for_each(|p| *p = usize::MAX);
        let mut queue = VecDeque::from([src]);
        let mut seen = vec![false; m + 2];
        seen[src] = true;
        while let Some(u) = queue.pop_front() {
            for &k in &adj[u] {
                let v = to[k];
                if !seen[v] && cap[k] > 1e-12 {
                    seen[v] = true;
                    prev[v] = k;
                    queue.push_back(v);
                }
            }
        }
        seen[sink]
    };
    let mut prev = vec![usize::MAX; m + 2];
    while reach(&cap, &mut prev) {
        let mut push = f64::INFINITY;
        let mut v = sink;
        while v != src {
            let k = prev[v];
            push = push.min(cap[k]);
            v = to[k ^ 1];
        }
        let mut v = sink;
        while v != src {
            let k = prev[v];
            cap[k] -= push;
            cap[k ^ 1] += push;
            v = to[k ^ 1];
        }
    }
    reach(&cap, &mut prev);
    let reached: Vec<bool> = (0..m).map(|v| prev[v] != usize::MAX).collect();
    (0..m)
        .map(|v| if v < split { !reached[v] } else { reached[v] })
        .collect()
}

/// Per arm, the least time of every route between two stations that counts on the serial
/// load: arm `a`'s travel `f → t` counts `shares.travel[a][f * n + t]` of its time. Legs
/// are the instance's own (unclosed) travels, closed here under stops (Floyd–Warshall).
pub(super) fn serial_travel(inst: &Instance, shares: &Shares) -> Vec<Vec<f64>> {
    (0..inst.arms.len())
        .map(|a| {
            let arm = &inst.arms[a];
            let n = arm.stations.len();
            let mut d = vec![0.0; n * n];
            for f in 0..n {
                for t in 0..n {
                    d[f * n + t] = if f == t {
                        0.0
                    } else {
                        shares.travel[a][f * n + t] * arm.travel(f, t)
                    };
                }
            }
            for k in 0..n {
                for f in 0..n {
                    let dfk = d[f * n + k];
                    if !dfk.is_finite() {
                        continue;
                    }
                    for t in 0..n {
                        let via = dfk + d[k * n + t];
                        if via < d[f * n + t] {
                            d[f * n + t] = via;
                        }
                    }
                }
            }
            d
        })
        .collect()
}

/// The share of arm `a`'s action time at station `s` that counts on the serial load.
fn share(shares: &Shares, a: ArmId, s: StationId) -> f64 {
    shares.dwell[a].get(s).copied().unwrap_or(1.0)
}

/// The serial bound of a two-arm instance for the case where both arms work (see the module
/// doc), or `None` when [`overlap`] claims nothing. `never` is [`super::bounds::never_next`];
/// `upper`, a known plan's makespan, steers the Held–Karp ascent.
pub(super) fn bound(inst: &Instance, never: &[Vec<bool>], upper: Option<f64>) -> Option<f64> {
    let o = overlap(inst)?;
    let n = inst.tasks.len();
    let mut best: f64 = 0.0;
    let mut ways: Vec<Shares> = [0.0, 0.5, 1.0].iter().map(|&l| o.uniform(l)).collect();
    if !o.pairs.is_empty() {
        let n = inst.arms[0].stations.len().max(2) as f64;
        for factor in [1.0, 1.0 / (n - 1.0), 0.0] {
            ways.push(o.cover(inst, factor));
        }
    }
    for shares in &ways {
        let dist = serial_travel(inst, shares);
        let travel = |a: ArmId, p: StationId, q: StationId| {
            let m = inst.arms[a].stations.len();
            if p < m && q < m {
                dist[a][p * m + q]
            } else {
                f64::INFINITY
            }
        };
        // Least processing per task: counted durations plus counted travel between actions.
        let mut sum_p = 0.0;
        for t in 0..n {
            let k_max = inst.tasks[t].actions.len();
            if k_max == 0 {
                continue;
            }
            let mut least = f64::INFINITY;
            for a in (0..2).filter(|&a| inst.can_do(t, a)) {
                let dur = |k: usize, s: StationId| share(shares, a, s) * inst.duration(t, k);
                let mut cur: Vec<(StationId, f64)> = inst
                    .stations(t, a, 0)
                    .iter()
                    .map(|&s| (s, dur(0, s)))
                    .collect();
                for k in 1..k_max {
                    cur = inst
                        .stations(t, a, k)
                        .iter()
                        .map(|&s| {
                            let c = cur
                                .iter()
                                .map(|&(p, c)| c + travel(a, p, s))
                                .fold(f64::INFINITY, f64::min);
                            (s, c + dur(k, s))
                        })
                        .collect();
                }
                least = cur.iter().map(|e| e.1).fold(least, f64::min);
            }
            if !least.is_finite() {
                return None;
            }
            sum_p += least;
        }
        let (w, h) = super::bounds::hk_graph(inst, never, &travel);
        let hops = super::heldkarp::travel_bound(&w, &h, 2, 1, 300, upper.map(|u| u - sum_p));
        best = best.max(sum_p + hops);
    }
    Some(best)
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use super::*;
    use crate::staams::{ActionSpec, ClashOracle, InstanceBuilder, SolveOptions, solve, validate};

    /// Everything away from home clashes, except the listed pairs.
    struct Serial(Vec<(Occupancy, Occupancy)>);

    impl ClashOracle for Serial {
        fn clash(&self, a: Occupancy, b: Occupancy) -> bool {
            a != Occupancy::Dwell(HOME) && b != Occupancy::Dwell(HOME) && !self.0.contains(&(a, b))
        }
    }

    /// Two glue points 1 s from home and from each other, 2 s of glue each.
    fn two_points(oracle: Serial) -> Instance {
        let mut b = InstanceBuilder::new();
        let arms = [b.arm("left"), b.arm("right")];
        let locs = [b.location("loc_1", None), b.location("loc_2", None)];
        for a in arms {
            for l in locs {
                b.station(a, l);
            }
        }
        for (i, l) in locs.into_iter().enumerate() {
            b.task(
                &format!("o{}", i + 1),
                vec![],
                vec![ActionSpec::new("glue", None, vec![l])],
            );
        }
        b.build(|_, _, _| 1.0, Arc::new(oracle)).unwrap()
    }

    #[test]
    fn strictly_serial_arms_are_proven_no_faster_than_one_arm() {
        // In parallel each arm would take 4 s; serially two arms take 8 s and one arm 7 s.
        let inst = two_points(Serial(vec![]));
        let o = overlap(&inst).unwrap();
        assert!(
            o.dwell
                .iter()
                .flatten()
                .chain(o.travel.iter().flatten())
                .all(|x| !x)
        );
        let out = solve(&inst, &SolveOptions::default(), &mut |_| {}).unwrap();
        validate(&inst, &out.schedule).unwrap();
        assert!((out.makespan - 7.0).abs() < 1e-9, "{}", out.makespan);
        assert!(out.optimal, "bound {}", out.lower_bound);
    }

    #[test]
    fn an_overlap_reaches_only_what_its_clash_free_pairs_allow() {
        // Arm 1 may dwell at station 1 while arm 0 travels home → 2, dwells at 2 and
        // travels back home: that excursion of arm 0 is the only overlap.
        let d1 = Occupancy::Dwell(1);
        let inst = two_points(Serial(vec![
            (Occupancy::Travel(HOME, 2), d1),
            (Occupancy::Dwell(2), d1),
            (Occupancy::Travel(2, HOME), d1),
        ]));
        let o = overlap(&inst).unwrap();
        assert_eq!(o.dwell[0], vec![false, false, true]);
        assert_eq!(o.dwell[1], vec![false, true, false]);
        let n = 3;
        let travels: Vec<(usize, usize)> = (0..n * n)
            .filter(|&k| o.travel[0][k])
            .map(|k| (k / n, k % n))
            .collect();
        assert_eq!(travels, vec![(HOME, 2), (2, HOME)]);
        assert!(o.travel[1].iter().all(|x| !x));
        // Arm 1 glues at 1 (1–3 s) while arm 0 goes to 2 and back (1–5 s); arm 1 may leave
        // only then: 6 s, against 7 s for one arm. The bound is exactly that: 4 + 4 s of work
        // and travel, less arm 1's 2 s that may overlap. (The decoder used to send arm 0 out
        // first, parking it where arm 1 could not start, and found 7 s.)
        let lb = crate::staams::Bounds::new(&inst).lower_bound;
        assert!((lb - 6.0).abs() < 1e-9, "{lb}");
        let out = solve(&inst, &SolveOptions::default(), &mut |_| {}).unwrap();
        validate(&inst, &out.schedule).unwrap();
        assert!((out.makespan - 6.0).abs() < 1e-9, "{}", out.makespan);
        assert!(out.optimal, "bound {}", out.lower_bound);
    }

    #[test]
    fn the_minimum_cover_meets_every_pair_at_least_weight() {
        // Left 0 (weight 3) meets right 2 and 3 (weights 1 and 1); left 1 (weight 1) meets
        // right 3: the cover {2, 3} weighs 2, less than {0, 1} (4) or {0, 3} (4).
        let cover = min_cover(2, &[3.0, 1.0, 1.0, 1.0], &[(0, 2), (0, 3), (1, 3)]);
        assert_eq!(cover, vec![false, false, true, true]);
        // A heavy right node: {0, 1} (weight 2) beats anything with node 3 (weight 9).
        let cover = min_cover(2, &[1.0, 1.0, 1.0, 9.0], &[(0, 2), (0, 3), (1, 3)]);
        assert_eq!(cover, vec![true, true, false, false]);
    }

    #[test]
    fn arms_that_never_clash_claim_nothing_beyond_the_parallel_bound() {
        // No clash at all: every pair is reachable, each arm's overlap set is everything.
        let mut all = Vec::new();
        for f in 0..3 {
            for t in 0..3 {
                let o0 = if f == t {
                    Occupancy::Dwell(f)
                } else {
                    Occupancy::Travel(f, t)
                };
                for g in 0..3 {
                    for u in 0..3 {
                        let o1 = if g == u {
                            Occupancy::Dwell(g)
                        } else {
                            Occupancy::Travel(g, u)
                        };
                        all.push((o0, o1));
                    }
                }
            }
        }
        let inst = two_points(Serial(all));
        let out = solve(&inst, &SolveOptions::default(), &mut |_| {}).unwrap();
        assert!((out.makespan - 4.0).abs() < 1e-9, "{}", out.makespan);
        assert!(out.optimal);
    }
}
