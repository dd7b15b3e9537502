//! The branch and bound's per-node bound: the arms' return home, the critical path of the
//! remaining tasks, and their load (least processing plus a bound on their hops: Held–Karp
//! with the root's penalties, or a spanning forest) split over the arms that can take it.

use super::super::bounds::Aim;
use super::super::heldkarp::nearest_outside;
use super::super::instance::HOME;
use super::split::{SPLIT_UP_TO, best_split};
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
            split,
            halves,
            ..
        } = &mut *sc;
        split.clear();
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
            let mut per = [f64::INFINITY; 2];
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
                if a < 2 {
                    per[a] = ca;
                }
            }
            split.push(per);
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
            let mut ready = [0.0; 2];
            for a in 0..na {
                // An arm away from home returns, after whatever else it does.
                let back = if self.station[a] == HOME {
                    0.0
                } else {
                    self.relax.arms[a]
                        .travel(self.station[a], HOME)
                        .min(self.b.ret_min[a])
                };
                if a < 2 {
                    ready[a] = self.time[a] + back;
                }
                if capable[a] {
                    k += 1;
                    sum += self.time[a] + back;
                    if forced[a] > 0.0 {
                        lb = lb.max(self.time[a] + forced[a] + self.b.ret_min[a]);
                    }
                }
            }
            // The integral split, where there are no tour tables: the child's full bound
            // has the arms' tours, which prune what it would (and more). With tables it
            // was a fifth of the run for the same nodes: under 20 000 nodes, median of
            // five runs each, alternating (`STAAMS_NODES=20000 staams_probe -- N K 100
            // 0.06 0.4 2 10 2000`), 16/3 3.67 -> 2.04 s (proven in 10 081 and 10 070
            // nodes), 16/5 1.36 -> 0.89, 16/6 2.31 -> 1.47, 14/1 2.42 -> 1.98, 14/7 2.12
            // -> 1.94, 18/0 0.64 -> 0.45; on 20-24 tasks under 2 000 nodes the same bounds.
            let tables = self.b.tours.is_some();
            if na == 2 && split.len() <= SPLIT_UP_TO && lb < self.ub - EPS && !tables {
                lb = lb.max(best_split(split, ready, halves));
                if lb < self.ub - EPS && self.b.node_pi.len() == 2 * n {
                    lb = lb.max(self.penalised_split(split, halves));
                }
            }
            if k > 0 {
                lb = lb.max(sum / k as f64);
                return (lb, sum - load, k);
            }
        }
        (lb, 0.0, 0)
    }

    /// A child's full bound: [`Search::bound`] with the arms' tours where there are tables
    /// ([`Search::tours_bound`]), and the load's travel bounded by Held–Karp
    /// ([`Search::penalised_load`]), or, where an arm can take none of the remaining tasks
    /// (or no penalties exist), by a spanning forest rooted at the arms' positions (the
    /// remaining tasks' entry hops form one); each computed only while the parts before
    /// stay under the incumbent. The child must be applied.
    pub(super) fn forest_bound(&self, k: &Child) -> f64 {
        self.scratch.borrow_mut().rest_work = None;
        if k.arms == 0 || k.lb >= self.ub - EPS {
            return k.lb;
        }
        // The tours first where there are tables: they prune nearly every child the full
        // bound prunes (16-task board 3 under 20 000 nodes: 270 144 of 277 275, the load
        // 7 131 before them; 18/0 57 076 of 57 177), and the load's Held–Karp travel
        // (a tenth of the run) is then left to the children they do not prune. Under
        // 20 000 nodes (`STAAMS_NODES=20000 staams_probe -- N K 100 0.06 0.4 2 10 2000`),
        // median of five runs each, alternating: 16/3 3.81 -> 2.77 s, 16/5 1.46 -> 1.19,
        // 16/6 2.41 -> 2.11, 14/0 0.77 -> 0.64, 14/1 1.78 -> 1.70, 14/7 1.53 -> 1.58; the
        // same nodes and bounds (a split that ends at the cheaper bound's stop is no
        // lower than the load where it stays under it).
        let tours_first = self.b.tours.is_some();
        let mut t = f64::NEG_INFINITY;
        if tours_first {
            t = self.tours_bound(k.start, k.lb);
            if t >= self.ub - EPS {
                return t.max(k.lb);
            }
        }
        // Where an arm can take none of the remaining tasks, the forest's load is split
        // over fewer arms than the penalised one (which counts every arm's time).
        let lb = if self.b.node_pi.is_empty() || k.arms < self.inst.arms.len() {
            k.lb.max((k.base + self.forest()) / k.arms as f64)
        } else {
            k.lb.max(self.penalised_load())
        };
        if lb >= self.ub - EPS || tours_first {
            return lb.max(t);
        }
        lb.max(self.tours_bound(k.start, lb))
    }

    /// The arms' exact tours through the remaining tasks (none starting before `floor`),
    /// split over the two at best ([`super::super::bounds::Tours::split`]); at most `stop`
    /// where it cannot beat it.
    pub(super) fn tours_bound(&self, floor: f64, stop: f64) -> f64 {
        match self.time[..] {
            [t0, t1] => self.tours_at([t0, t1], floor, stop),
            _ => f64::NEG_INFINITY,
        }
    }

    /// [`Search::tours_bound`] with the arms free at `time` (no earlier than their
    /// relaxed times).
    pub(super) fn tours_at(&self, time: [f64; 2], floor: f64, stop: f64) -> f64 {
        let Some(tours) = &self.b.tours else {
            return f64::NEG_INFINITY;
        };
        let rest = self
            .done
            .iter()
            .enumerate()
            .filter(|d| !*d.1)
            .fold(0usize, |m, (t, _)| m | 1 << t);
        // a state the tours proved no better than the incumbent before, or one no sooner
        let key = (rest, self.station[0], self.station[1]);
        let times = [time[0], time[1], floor];
        if self.proofs.borrow().covers(key, times) {
            return self.ub;
        }
        let v = tours.split(
            rest,
            [self.station[0], self.station[1]],
            time,
            floor,
            Aim { stop, cap: self.ub },
        );
        if v >= self.ub - EPS {
            self.proofs.borrow_mut().add(key, times);
        }
        v
    }

    /// The arms' total time, split over all arms: what they have done, the least
    /// processing of the remaining tasks, and a Held–Karp bound on the travel still to
    /// come ([`Search::penalised_travel`]).
    fn penalised_load(&self) -> f64 {
        let na = self.inst.arms.len();
        let done: f64 = self.time.iter().sum();
        let work: f64 = (0..self.inst.tasks.len())
            .filter(|&t| !self.done[t])
            .map(|t| self.pmin[t])
            .sum();
        let rest = work + self.penalised_travel();
        self.scratch.borrow_mut().rest_work = Some(rest);
        (done + rest) / na as f64
    }

    /// What the arms still spend together at least: the remaining tasks' least
    /// processing and the Held–Karp bound on their travel (as the child's full bound
    /// computed it, if it did).
    pub(super) fn rest_work(&self) -> f64 {
        if let Some(w) = self.scratch.borrow().rest_work {
            return w;
        }
        let work: f64 = (0..self.inst.tasks.len())
            .filter(|&t| !self.done[t])
            .map(|t| self.pmin[t])
            .sum();
        work + self.penalised_travel()
    }

    /// The least travel still to come: from the arms' stations through the remaining
    /// tasks and home. The tasks' entry and exit nodes, joined for free, with every hop an
    /// edge from an exit to an entry; the arms' positions and homes merged into one node
    /// `Z`, so the travel of `k` working arms is `k` paths between `Z` and `Z` on which every
    /// task node has degree 2. With the root's Held–Karp penalties `π` on those degrees
    /// (any `π` gives a valid bound): at least a minimum spanning forest of `k` trees plus
    /// the `2k` cheapest edges to `Z` (one per node), minus `2 Σ π`, at the least over `k`
    /// (one working arm: plus the other's way home).
    pub(super) fn penalised_travel(&self) -> f64 {
        let inst = self.inst;
        let (n, na) = (inst.tasks.len(), inst.arms.len());
        let pi = &self.b.node_pi;
        let mut sc = self.scratch.borrow_mut();
        let Scratch {
            rem, dist, inside, ..
        } = &mut *sc;
        rem.clear();
        rem.extend((0..n).filter(|&t| !self.done[t]));
        let home = |a: usize| {
            if self.station[a] == HOME {
                0.0
            } else {
                self.relax.arms[a].travel(self.station[a], HOME)
            }
        };
        if rem.is_empty() || pi.len() != 2 * n {
            return (0..na).map(home).sum();
        }
        let m = 2 * rem.len();
        let p = |x: usize| pi[2 * rem[x / 2] + x % 2];
        let pio = &self.pio;
        dist.clear();
        dist.resize(m, f64::INFINITY);
        dist[0] = 0.0;
        inside.clear();
        inside.resize(m, false);
        // Prim on the penalised weights: the tree's finite edges, its heaviest finite
        // edge, and how many edges are infinite (where no hop can join two parts).
        let (mut tree, mut heaviest, mut cut) = (0.0, f64::NEG_INFINITY, 0usize);
        for step in 0..m {
            let best = nearest_outside(dist, inside);
            inside[best] = true;
            if step > 0 {
                let d = dist[best];
                if d.is_finite() {
                    tree += d;
                    heaviest = heaviest.max(d);
                } else {
                    cut += 1;
                }
            }
            let (i, exit) = (best / 2, best % 2 == 1);
            let u = rem[i];
            let twin = best ^ 1;
            if !inside[twin] {
                dist[twin] = dist[twin].min(pi[2 * u] + pi[2 * u + 1]);
            }
            // exit(u) -> entry(t), or exit(t) -> entry(u), penalised.
            if exit {
                let row = &pio[u * n..(u + 1) * n];
                for (k, &t) in rem.iter().enumerate() {
                    let x = 2 * k;
                    if k != i && !inside[x] && row[t] < dist[x] {
                        dist[x] = row[t];
                    }
                }
            } else {
                for (k, &t) in rem.iter().enumerate() {
                    let x = 2 * k + 1;
                    let c = pio[t * n + u];
                    if k != i && !inside[x] && c < dist[x] {
                        dist[x] = c;
                    }
                }
            }
        }
        // The four cheapest edges to Z: an entry from an arm's station, an exit home.
        let mut z = [f64::INFINITY; 4];
        for x in 0..m {
            let t = rem[x / 2];
            let c = (0..na)
                .filter(|&a| self.cando[t][a])
                .map(|a| {
                    if x % 2 == 0 {
                        self.go[a][self.station[a] * n + t].0
                    } else {
                        self.b.exit[t][a]
                    }
                })
                .fold(f64::INFINITY, f64::min)
                + p(x);
            if c < z[3] {
                z[3] = c;
                z.sort_by(f64::total_cmp);
            }
        }
        let penalty: f64 = 2.0 * (0..m).map(p).sum::<f64>();
        // One working arm: the other (if any) goes home from where it is.
        let idle = if na < 2 {
            0.0
        } else {
            (0..na).map(home).fold(f64::INFINITY, f64::min)
        };
        let one = if cut == 0 {
            tree + z[0] + z[1] - penalty + idle
        } else {
            f64::INFINITY
        };
        if na < 2 || rem.len() < 2 || cut > 1 {
            return one;
        }
        let two_tree = if cut == 1 { tree } else { tree - heaviest };
        one.min(two_tree + z.iter().sum::<f64>() - penalty)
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
            let best = nearest_outside(dist, inside);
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

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use std::time::{Duration, Instant};

    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::super::super::instance::{HOME, Instance, StationId, TaskId};
    use super::super::{Budget, Child, Search};
    use crate::staams::{Bounds, GeneratorConfig, generate};

    /// Least hop travel (closed travel times, from the arms' stations, through `left` and
    /// home; a task's own internal travel left out) over every allocation, order and
    /// station choice in which no arm does a task after one that must follow it.
    fn brute(
        closed: &Instance,
        anc: &[Vec<bool>],
        at: [StationId; 2],
        on: &mut [Vec<TaskId>; 2],
        left: &mut Vec<TaskId>,
    ) -> f64 {
        if left.is_empty() {
            return (0..2).map(|a| closed.arms[a].travel(at[a], HOME)).sum();
        }
        let mut best = f64::INFINITY;
        for i in 0..left.len() {
            let t = left[i];
            for a in 0..2 {
                // t after a task on this arm that t must precede: impossible
                if !closed.can_do(t, a) || on[a].iter().any(|&u| anc[t][u]) {
                    continue;
                }
                let last = closed.tasks[t].actions.len() - 1;
                for &s0 in closed.stations(t, a, 0) {
                    for &s1 in closed.stations(t, a, last) {
                        let hop = closed.arms[a].travel(at[a], s0);
                        let mut next = at;
                        next[a] = s1;
                        left.swap_remove(i);
                        on[a].push(t);
                        let rest = brute(closed, anc, next, on, left);
                        on[a].pop();
                        left.push(t);
                        let k = left.len() - 1;
                        left.swap(i, k);
                        best = best.min(hop + rest);
                    }
                }
            }
        }
        best
    }

    /// At random search states of small boards (bolts, orderings), the per-node
    /// Held–Karp travel bound never exceeds the least travel of any completion, and it is
    /// close to it on average.
    #[test]
    fn the_node_travel_bound_holds_against_brute_force() {
        let (mut states, mut share, mut flat_share, mut tight) = (0usize, 0.0, 0.0, 0usize);
        for seed in 0..24u64 {
            let g = generate(&GeneratorConfig {
                tasks: 6,
                seed,
                ..GeneratorConfig::default()
            })
            .unwrap();
            let inst = &g.instance;
            let n = inst.tasks.len();
            let bounds = Bounds::new(inst);
            if bounds.node_pi.is_empty() {
                continue;
            }
            let closed = inst.metric_closure();
            // The same relaxation without penalties, for comparison.
            let mut flat = bounds.clone();
            flat.node_pi.iter_mut().for_each(|p| *p = 0.0);
            // anc[u][t]: u must end before t starts (transitively)
            let mut anc = vec![vec![false; n]; n];
            for _ in 0..n {
                for t in 0..n {
                    for &p in inst.preds(t) {
                        anc[p][t] = true;
                        for row in anc.iter_mut() {
                            if row[p] {
                                row[t] = true;
                            }
                        }
                    }
                }
            }
            let mut progress = |_: f64, _: f64| {};
            let budget = Budget {
                deadline: Instant::now() + Duration::from_secs(60),
                nodes: None,
                workers: 1,
            };
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            for _walk in 0..4 {
                let mut s = Search::new(inst, &closed, &bounds, None, budget, &mut progress);
                let mut progress = |_: f64, _: f64| {};
                let mut f = Search::new(inst, &closed, &flat, None, budget, &mut progress);
                let mut on: [Vec<TaskId>; 2] = [Vec::new(), Vec::new()];
                // Two to four tasks done, each ready, on a capable arm, any station chain.
                for _ in 0..rng.random_range(2..=4) {
                    let ready: Vec<TaskId> = (0..n)
                        .filter(|&t| !s.done[t] && inst.preds(t).iter().all(|&p| s.done[p]))
                        .collect();
                    let t = ready[rng.random_range(0..ready.len())];
                    let arms: Vec<usize> = (0..2).filter(|&a| inst.can_do(t, a)).collect();
                    let a = arms[rng.random_range(0..arms.len())];
                    let chains: Vec<_> = s.chains(t, a).cloned().collect();
                    let chain = chains[rng.random_range(0..chains.len())].clone();
                    let (start, end) = s.timing(t, a, &chain);
                    let k = Child {
                        task: t,
                        arm: a,
                        stations: chain,
                        start,
                        end,
                        lb: 0.0,
                        base: 0.0,
                        arms: 0,
                    };
                    s.apply(&k);
                    f.apply(&k);
                    on[a].push(t);
                }
                let mut left: Vec<TaskId> = (0..n).filter(|&t| !s.done[t]).collect();
                let at = [s.station[0], s.station[1]];
                let exact = brute(&closed, &anc, at, &mut on, &mut left);
                let bound = s.penalised_travel();
                let unpenalised = f.penalised_travel();
                assert!(
                    bound.max(unpenalised) <= exact + 1e-9,
                    "seed {seed}: bound {bound} (unpenalised {unpenalised}) above the least \
                     travel {exact}"
                );
                if exact > 0.0 {
                    states += 1;
                    share += bound.max(0.0) / exact;
                    flat_share += unpenalised.max(0.0) / exact;
                    if bound >= exact - 1e-6 {
                        tight += 1;
                    }
                }
            }
        }
        let share = share / states as f64;
        let flat_share = flat_share / states as f64;
        eprintln!(
            "{states} states: the bound at {share:.3} of the least travel ({flat_share:.3} \
             without penalties), {tight} tight"
        );
        assert!(states >= 60, "{states} states");
        assert!(
            share >= 0.75,
            "the bound at {share:.3} of the least travel on average"
        );
        assert!(
            share > flat_share + 0.01,
            "penalties: {share:.3} against {flat_share:.3}"
        );
    }
}
