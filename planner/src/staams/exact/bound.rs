//! The branch and bound's per-node bound: the arms' return home, the critical path of the
//! remaining tasks, and their load (least processing plus a spanning forest of their hops)
//! split over the arms that can take it.

use super::super::instance::HOME;
use super::{Child, EPS, Scratch, Search};

impl Search<'_> {
    #[allow(clippy::needless_range_loop)]
    /// Bound of the current state; all remaining tasks start at or after `floor`.
    /// The node's bound without the spanning forest, and for [`Search::forest_bound`] the
    /// arms' times and returns home (`base`) and the number of arms that can take a
    /// remaining task.
    pub(super) fn bound(&self, floor: f64) -> (f64, f64, usize) {
        let inst = self.inst;
        let na = inst.arms.len();
        let mut lb: f64 = 0.0;
        for a in 0..na {
            lb = lb.max(self.time[a] + self.relax.arms[a].travel(self.station[a], HOME));
        }
        let n = inst.tasks.len();
        // Scratch buffers live in the search (this runs twice per child).
        let mut sc = self.scratch.borrow_mut();
        let Scratch {
            head,
            forced,
            capable,
            ..
        } = &mut *sc;
        head.clear();
        head.resize(n, 0.0);
        forced.clear();
        forced.resize(na, 0.0);
        capable.clear();
        capable.resize(na, false);
        let mut load = 0.0;
        let mut any = false;
        for &t in &self.b.topo {
            if self.done[t] {
                continue;
            }
            any = true;
            let mut reach = f64::INFINITY;
            let mut cap = 0;
            let mut only = 0;
            // Least entry (from an arm's position or another remaining task) + processing.
            let mut c = f64::INFINITY;
            let mut c_only = f64::INFINITY;
            for a in 0..na {
                if !self.cando[t][a] {
                    continue;
                }
                cap += 1;
                only = a;
                capable[a] = true;
                let (go, mut ca) = self.go[a][self.station[a] * n + t];
                reach = reach.min(self.time[a] + go);
                // The least entry from another remaining task: the first one not done.
                for &(e, u) in &self.into[a][t] {
                    if e >= ca {
                        break;
                    }
                    if !self.done[u] && u != t {
                        ca = e;
                        break;
                    }
                }
                c = c.min(ca);
                c_only = ca;
            }
            let mut h = reach.max(floor);
            for &p in inst.preds(t) {
                h = h.max(if self.done[p] {
                    self.end[p]
                } else {
                    head[p] + self.pmin[p]
                });
            }
            head[t] = h;
            lb = lb.max(h + self.b.tail[t]);
            load += c;
            if cap == 1 {
                forced[only] += c_only;
            }
        }
        if any {
            let mut sum = load;
            let mut k = 0;
            for a in 0..na {
                if capable[a] {
                    k += 1;
                    // An arm away from home returns, after whatever else it does.
                    let back = if self.station[a] == HOME {
                        0.0
                    } else {
                        self.relax.arms[a]
                            .travel(self.station[a], HOME)
                            .min(self.b.ret_min[a])
                    };
                    sum += self.time[a] + back;
                    if forced[a] > 0.0 {
                        lb = lb.max(self.time[a] + forced[a] + self.b.ret_min[a]);
                    }
                }
            }
            if k > 0 {
                lb = lb.max(sum / k as f64);
                return (lb, sum - load, k);
            }
        }
        (lb, 0.0, 0)
    }

    /// A child's full bound: [`Search::bound`] with the spanning-forest form of the load
    /// (the remaining tasks' entry hops form a forest rooted at the arms' positions, at
    /// least a minimum spanning forest), computed only while the cheaper part stays under
    /// the incumbent. The child must be applied.
    pub(super) fn forest_bound(&self, k: &Child) -> f64 {
        if k.arms == 0 || k.lb >= self.ub - EPS {
            return k.lb;
        }
        k.lb.max((k.base + self.forest()) / k.arms as f64)
    }

    /// Least processing of the remaining tasks plus a minimum spanning forest of their
    /// hops, rooted at the arms' current stations (Prim).
    fn forest(&self) -> f64 {
        // Nodes 2i (entry of rem[i]) and 2i+1 (exit); the entry and exit of one task are
        // joined for free, an exit reaches another task's entry, the arms' positions reach
        // entries. The remaining entry hops form such a forest rooted at the positions.
        let inst = self.inst;
        let mut sc = self.scratch.borrow_mut();
        let Scratch {
            rem, dist, inside, ..
        } = &mut *sc;
        rem.clear();
        rem.extend((0..inst.tasks.len()).filter(|&t| !self.done[t]));
        let m = 2 * rem.len();
        dist.clear();
        dist.resize(m, f64::INFINITY);
        let n = inst.tasks.len();
        for (i, &t) in rem.iter().enumerate() {
            dist[2 * i] = (0..inst.arms.len())
                .filter(|&a| self.cando[t][a])
                .map(|a| self.go[a][self.station[a] * n + t].0)
                .fold(f64::INFINITY, f64::min);
        }
        inside.clear();
        inside.resize(m, false);
        let mut total: f64 = rem.iter().map(|&t| self.pmin[t]).sum();
        for _ in 0..m {
            let mut best = usize::MAX;
            for x in 0..m {
                if !inside[x] && (best == usize::MAX || dist[x] < dist[best]) {
                    best = x;
                }
            }
            inside[best] = true;
            if dist[best].is_finite() {
                total += dist[best];
            }
            let (i, exit) = (best / 2, best % 2 == 1);
            let u = rem[i];
            let twin = best ^ 1;
            if !inside[twin] {
                dist[twin] = 0.0;
            }
            for (k, &t) in rem.iter().enumerate() {
                if k == i {
                    continue;
                }
                // exit(u) -> entry(t), or exit(t) -> entry(u).
                let (x, w) = if exit {
                    (2 * k, self.b.io[u][t])
                } else {
                    (2 * k + 1, self.b.io[t][u])
                };
                if !inside[x] && w < dist[x] {
                    dist[x] = w;
                }
            }
        }
        total
    }
}
