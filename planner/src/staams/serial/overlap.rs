//! Which occupancies of the two arms can take part in an overlap (both arms in a region at
//! once), and the shares of their time a serial load counts.

use std::collections::VecDeque;

use super::cover::min_cover;
use crate::staams::clash::Occupancy;
use crate::staams::instance::Instance;

/// Pair states explored before giving up (then no serial bound is claimed).
const STATE_CAP: usize = 20_000;
/// Occupancy pair tables up to this size are always searched; larger ones only when at
/// most a quarter of the ways into the region can start an overlap.
const SMALL: usize = 1 << 16;
/// Largest occupancy pair table built (arm 0 occupancies × arm 1 occupancies).
const PAIR_CAP: usize = 1 << 21;

/// Occupancies of each arm that can be part of an overlap.
#[derive(Debug, Clone)]
pub(super) struct Overlap {
    /// `[arm][s]`: dwelling at station `s` can overlap.
    pub(super) dwell: [Vec<bool>; 2],
    /// `[arm][f * n + t]`: travelling `f → t` can overlap.
    pub(super) travel: [Vec<bool>; 2],
    /// Every reachable pair `(arm 0 occupancy, arm 1 occupancy)`, numbered as [`occ`].
    pub(super) pairs: Vec<(usize, usize)>,
    /// Stations per arm.
    n: [usize; 2],
    /// `[arm][s]`: station `s` is in the region.
    region: [Vec<bool>; 2],
}

/// How much of each occupancy's time counts on a serial load, per arm: `dwell[a][s]` of
/// actions at station `s`, `travel[a][f * n + t]` of travelling `f → t`.
#[derive(Debug, Clone)]
pub(super) struct Shares {
    pub(super) dwell: [Vec<f64>; 2],
    pub(super) travel: [Vec<f64>; 2],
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
/// its station, a travel's dwell at its end and travels on from there.
fn next(n: usize, i: usize, out: &mut Vec<usize>) {
    out.clear();
    out.push(i);
    let from = if i < n {
        i
    } else {
        let t = (i - n) % n;
        out.push(t);
        t
    };
    for t in 0..n {
        if t != from {
            out.push(n + from * n + t);
        }
    }
}

/// Whether occupancy `i` (of an arm with `n` stations) is in the region: a dwell at one of
/// its stations, or a travel from or to one.
fn inside(region: &[bool], n: usize, i: usize) -> bool {
    if i < n {
        region[i]
    } else {
        let (f, t) = ((i - n) / n, (i - n) % n);
        f != t && (region[f] || region[t])
    }
}

/// The overlap sets of a two-arm instance within a region (per arm, the stations it
/// covers; never home), or `None` when the arms overlap freely (in a large instance more
/// than a quarter of the ways into the region can start an overlap, or the search grows
/// too large): such cells gain nothing from this bound.
pub(super) fn overlap(inst: &Instance, region: &[Vec<bool>; 2]) -> Option<Overlap> {
    if inst.arms.len() != 2 {
        return None;
    }
    let n = [inst.arms[0].stations.len(), inst.arms[1].stations.len()];
    let m = [n[0] + n[0] * n[0], n[1] + n[1] * n[1]];
    if m[0].saturating_mul(m[1]) > PAIR_CAP || region[0].len() != n[0] || region[1].len() != n[1] {
        return None;
    }
    // state[i * m1 + j]: 0 not looked at, 1 clash (or not both inside), 2 reached.
    let mut state = vec![0u8; m[0] * m[1]];
    let mut queue = VecDeque::new();
    let mut push = |i: usize, j: usize, queue: &mut VecDeque<_>| -> bool {
        let k = i * m[1] + j;
        if state[k] == 0 {
            let free = inside(&region[0], n[0], i)
                && inside(&region[1], n[1], j)
                && !inst.clashes_surely(0, occ(n[0], i), occ(n[1], j));
            state[k] = if free { 2 } else { 1 };
            if free {
                queue.push_back((i, j));
            }
        }
        state[k] == 2
    };
    // An overlap starts when one arm enters the region (travels from a station outside to
    // one inside) while the other is inside. Where many ways in allow that, the arms
    // overlap freely: give up early.
    let (mut open, mut ways) = (0, 0);
    for x in 0..2 {
        for p in (0..n[x]).filter(|&p| !region[x][p]) {
            for q in (0..n[x]).filter(|&q| region[x][q]) {
                let e = n[x] + p * n[x] + q;
                let mut any = false;
                for o in 0..m[1 - x] {
                    any |= if x == 0 {
                        push(e, o, &mut queue)
                    } else {
                        push(o, e, &mut queue)
                    };
                }
                open += usize::from(any);
                ways += 1;
            }
        }
    }
    if 4 * open > ways && m[0] * m[1] > SMALL {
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
        region: region.clone(),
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
        let mut sh = self.outside_free();
        for (a, &wa) in w.iter().enumerate() {
            for (x, &o) in sh.dwell[a].iter_mut().zip(&self.dwell[a]) {
                if o {
                    *x *= wa;
                }
            }
            for (x, &o) in sh.travel[a].iter_mut().zip(&self.travel[a]) {
                if o {
                    *x *= wa;
                }
            }
        }
        sh
    }

    /// Everything in the region counts in full, nothing outside it.
    fn outside_free(&self) -> Shares {
        let f = |a: usize| -> (Vec<f64>, Vec<f64>) {
            let n = self.n[a];
            let r = &self.region[a];
            let d = r.iter().map(|&x| if x { 1.0 } else { 0.0 }).collect();
            let t = (0..n * n)
                .map(|k| if inside(r, n, n + k) { 1.0 } else { 0.0 })
                .collect();
            (d, t)
        };
        let ((d0, t0), (d1, t1)) = (f(0), f(1));
        Shares {
            dwell: [d0, d1],
            travel: [t0, t1],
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
        let mut sh = self.outside_free();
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
