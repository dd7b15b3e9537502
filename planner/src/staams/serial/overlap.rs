//! Which occupancies of the two arms can take part in an overlap (both arms in a region at
//! once), and the shares of their time a serial load counts.

use super::bits::Bits;
use super::cover::Twins;
use super::phases::{Compat, Occs};
use super::reach::{Reach, Succ, free_pairs};
use crate::staams::instance::{HOME, Instance};

/// Pair states explored before giving up (then no serial bound is claimed), where no
/// travel is split; with split travels an overlap runs phase by phase, and a cell whose arms
/// take turns has many more of them: the caller says how many.
const STATE_CAP: usize = 20_000;
/// Occupancy pair tables up to this size are always searched; larger ones only when at
/// most a quarter of the ways into the region can start an overlap (unsplit travels).
const SMALL: usize = 1 << 16;
/// Largest occupancy pair table built (arm 0 occupancies × arm 1 occupancies, a byte each).
const PAIR_CAP: usize = 1 << 21;
/// The same with split travels (their phases: ~3 500 occupancies an arm on the showcase
/// cells).
const SPLIT_PAIR_CAP: usize = 1 << 25;

/// Occupancies of each arm that can be part of an overlap.
#[derive(Debug, Clone)]
pub(super) struct Overlap {
    /// `[arm][i]`: occupancy `i` ([`Occs`]) can overlap.
    phase: [Vec<bool>; 2],
    /// Every reachable pair: row an arm 0 occupancy, column an arm 1 one, numbered as
    /// [`Occs`].
    pairs: Bits,
    /// Each arm's occupancies.
    occs: [Occs; 2],
    /// `[arm][s]`: station `s` is in the region.
    region: [Vec<bool>; 2],
    /// [`Overlap::turns`], worked out once for every way's shares.
    turns: Option<[Vec<bool>; 2]>,
}

/// How much of each occupancy's time counts on a serial load, per arm: `dwell[a][s]` of
/// actions at station `s`, `travel[a][f * n + t]` of travelling `f → t`; and `slack`, time
/// the load adds on top (a cover's time that is surely no overlap: [`Overlap::covers`]).
#[derive(Debug, Clone)]
pub(super) struct Shares {
    pub(super) dwell: [Vec<f64>; 2],
    pub(super) travel: [Vec<f64>; 2],
    pub(super) slack: f64,
    /// Per arm, the stations where it may dwell inside an excursion of the other arm
    /// ([`Overlap::turns`]; `None` in a region that is not every station but home).
    pub(super) turns: Option<[Vec<bool>; 2]>,
}

/// The overlap sets of a two-arm instance within a region (per arm, the stations it
/// covers; never home), or `None` when the arms overlap freely (in a large instance of
/// unsplit travels more than a quarter of the ways into the region can start an overlap,
/// or the search grows too large): such cells gain nothing from this bound.
/// With split travels, at most `split_states` pairs are searched.
pub(super) fn overlap(
    inst: &Instance,
    region: &[Vec<bool>; 2],
    split_states: usize,
) -> Option<Overlap> {
    if inst.arms.len() != 2 {
        return None;
    }
    let occs = [Occs::new(inst, 0), Occs::new(inst, 1)];
    let n = [occs[0].n, occs[1].n];
    let m = [occs[0].count(), occs[1].count()];
    let split = occs[0].split || occs[1].split;
    let pair_cap = if split { SPLIT_PAIR_CAP } else { PAIR_CAP };
    if m[0].saturating_mul(m[1]) > pair_cap || region[0].len() != n[0] || region[1].len() != n[1] {
        return None;
    }
    let mut reach = Reach::new(m);
    let mut stack: Vec<(u32, u32)> = Vec::new();
    let inside: [Vec<bool>; 2] =
        [0, 1].map(|a| (0..m[a]).map(|i| occs[a].inside(&region[a], i)).collect());
    let mut compat = Compat::new(inst, &occs);
    let mut free = free_pairs(&inside, &mut compat);
    // An overlap starts when one arm enters the region (travels from a station outside to
    // one inside) while the other is inside. Where many ways in allow that, the arms
    // overlap freely: give up early (not with split travels, where the first phase out of
    // home is mostly clear of the other arm, which need not say much about the rest).
    let cap = if split { split_states } else { STATE_CAP };
    // The ways in: arm `x` travels in, its first occupancy `e` on the way.
    let mut ways_in: Vec<(usize, usize)> = Vec::new();
    for x in 0..2 {
        for p in (0..n[x]).filter(|&p| !region[x][p]) {
            for q in (0..n[x]).filter(|&q| region[x][q]) {
                if let Some(e) = occs[x].first(p, q) {
                    ways_in.push((x, e));
                }
            }
        }
    }
    let pair = |x: usize, e: usize, o: usize| if x == 0 { (e, o) } else { (o, e) };
    // Whether the search gives up is known from the ways in alone, each up to its first
    // free pair: where the arms overlap freely, a few hundred questions. The loop below
    // looks at every pair of every way in, which it did before giving up: on 14-task
    // generated boards 1.1 million pairs, 0.1 s of a 1 s solve before its local search
    // (`arms_that_overlap_freely_are_given_up_on_after_a_few_questions`).
    let may_give_up = !split && m[0].saturating_mul(m[1]) > SMALL;
    if may_give_up {
        let mut open = 0;
        for &(x, e) in &ways_in {
            if (0..m[1 - x]).any(|o| {
                let (i, j) = pair(x, e, o);
                free(i, j)
            }) {
                open += 1;
                if 4 * open > ways_in.len() {
                    return None;
                }
            }
        }
    }
    for &(x, e) in &ways_in {
        // with split travels the ways in alone can reach the cap (bench 3's workpiece:
        // 580 000 pairs)
        if split && stack.len() > cap {
            return None;
        }
        for o in 0..m[1 - x] {
            let (i, j) = pair(x, e, o);
            reach.look(i, j, &mut stack, &mut free);
        }
    }
    // One arm moves on, or both at once: that is needed only where neither can alone
    // (from a pair one arm's move reaches, the other's follows). The pairs reached are the
    // same in any order: a stack.
    let succ = [Succ::new(&occs[0]), Succ::new(&occs[1])];
    let mut stuck = [Vec::new(), Vec::new()];
    let mut states = 0;
    while let Some((i, j)) = stack.pop() {
        states += 1;
        if states > cap {
            return None;
        }
        reach.step(
            (i as usize, j as usize),
            &succ,
            &mut stack,
            &mut free,
            &mut stuck,
        );
    }
    drop(free);
    let pairs = reach.pairs();
    let mut phase = [vec![false; m[0]], vec![false; m[1]]];
    for i in 0..m[0] {
        for j in pairs.ones(i) {
            phase[0][i] = true;
            phase[1][j] = true;
        }
    }
    let mut o = Overlap {
        phase,
        pairs,
        occs,
        region: region.clone(),
        turns: None,
    };
    o.turns = o.turns();
    Some(o)
}

impl Overlap {
    /// Time that a cover `covered` counts surely beyond the overlap. Both arms start
    /// outside the region (at home). Let arm `x` come in first, at `t*`: while it is in
    /// the first phase of that way in (a travel from a station outside to one inside),
    /// the other arm is outside (no overlap there, but `x`'s cover time) or came in after
    /// `t*` and is in the first phase of its own way in (counted twice, once overlap),
    /// until that phase ends. Where every first phase of a way in of both arms is in the
    /// cover, that is at least the shorter of the two arms' least such phases (a share of
    /// the least travel; a travel can take longer, never less). Backwards in time the same
    /// holds for the last phases of the ways out at the end: while the arm that leaves the
    /// region last is in the last phase of its way out, the other is outside for good or
    /// in its own last phase. The two stretches are apart: in the first, arm `x` is on its
    /// first way in, in the second outside for good or on its last way out (whichever arm
    /// leaves last), so they add. All of that needs an arm to come in at all: some action
    /// of some task must be done in the region (all of its stations on every arm that can
    /// do it are inside), else there is no slack.
    fn slack(&self, inst: &Instance, covered: &dyn Fn(usize, usize) -> bool) -> f64 {
        let needed = (0..inst.tasks.len()).any(|t| {
            let arms: Vec<usize> = (0..2).filter(|&a| inst.can_do(t, a)).collect();
            !arms.is_empty()
                && (0..inst.tasks[t].actions.len()).any(|k| {
                    arms.iter()
                        .all(|&a| inst.stations(t, a, k).iter().all(|&s| self.region[a][s]))
                })
        });
        if !needed {
            return 0.0;
        }
        // the least covered first phase of a way in (`into`) or last phase of a way out,
        // or 0 where one of them is not covered
        let least = |a: usize, into: bool| -> f64 {
            let occs = &self.occs[a];
            let r = &self.region[a];
            let mut m = f64::INFINITY;
            for p in (0..occs.n).filter(|&p| !r[p]) {
                for q in (0..occs.n).filter(|&q| r[q]) {
                    let (f, t) = if into { (p, q) } else { (q, p) };
                    let d = inst.arms[a].travel(f, t);
                    let mut phases = occs.phases(f, t);
                    let phase = if into {
                        phases.next()
                    } else {
                        phases.next_back()
                    };
                    let Some(i) = phase else {
                        continue;
                    };
                    if !d.is_finite() {
                        continue;
                    }
                    m = m.min(if covered(a, i) {
                        occs.share(i) * d
                    } else {
                        0.0
                    });
                }
            }
            if m.is_finite() { m } else { 0.0 }
        };
        let start = least(0, true).min(least(1, true));
        let end = least(0, false).min(least(1, false));
        start + end
    }

    /// True where no pair of occupancies can be under way at once.
    pub(super) fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }

    /// `[s]`: arm `a` dwelling at station `s` can overlap.
    #[cfg(test)]
    pub(super) fn dwell(&self, a: usize) -> Vec<bool> {
        self.phase[a][..self.occs[a].n].to_vec()
    }

    /// `[f * n + t]`: some phase of arm `a` travelling `f → t` can overlap.
    #[cfg(test)]
    pub(super) fn travel(&self, a: usize) -> Vec<bool> {
        let occs = &self.occs[a];
        let n = occs.n;
        (0..n * n)
            .map(|k| occs.phases(k / n, k % n).any(|i| self.phase[a][i]))
            .collect()
    }

    /// Where the region is every station but home: per arm, the stations where it may
    /// dwell while the other arm is away from home and not on a travel from or to home
    /// ([`Overlap::homeward`]). An arm's excursion from home is away from home from its
    /// travel out to its travel back, so while the other arm dwells at a station not
    /// listed, that arm is between excursions or on the first or last travel of one: its
    /// actions before and after that dwell are on two excursions ([`super::Turns`]).
    fn turns(&self) -> Option<[Vec<bool>; 2]> {
        let everywhere = (0..2).all(|a| {
            self.region[a]
                .iter()
                .enumerate()
                .all(|(s, &inside)| inside == (s != HOME))
        });
        if !everywhere {
            return None;
        }
        let mut nested = [vec![false; self.occs[0].n], vec![false; self.occs[1].n]];
        for i in 0..self.pairs.rows() {
            for j in self.pairs.ones(i) {
                if i < self.occs[0].n && !self.homeward(1, j) {
                    nested[0][i] = true;
                }
                if j < self.occs[1].n && !self.homeward(0, i) {
                    nested[1][j] = true;
                }
            }
        }
        Some(nested)
    }

    /// True where occupancy `i` of arm `a` is a phase of a travel from home or to it.
    fn homeward(&self, a: usize, i: usize) -> bool {
        let o = &self.occs[a];
        i >= o.n && {
            let (f, t) = o.travel_of(i);
            f == HOME || t == HOME
        }
    }

    /// True where some travel of either arm is split into phases.
    pub(super) fn split(&self) -> bool {
        self.occs[0].split || self.occs[1].split
    }

    /// `|W_0 ∩ W_1| <= λ w_0(O_0) + (1 - λ) w_1(O_1)`: arm 0's overlap parts count
    /// `1 - λ`, arm 1's `λ`, the rest in full.
    pub(super) fn uniform(&self, lambda: f64) -> Shares {
        let w = [1.0 - lambda, lambda];
        self.shares(|a, i| if self.phase[a][i] { w[a] } else { 1.0 })
    }

    /// The shares of the occupancies in the region, `count(arm, occupancy)` each (a
    /// travel's the sum over its phases), nothing outside it.
    fn shares(&self, count: impl Fn(usize, usize) -> f64) -> Shares {
        let f = |a: usize| -> (Vec<f64>, Vec<f64>) {
            let occs = &self.occs[a];
            let n = occs.n;
            let r = &self.region[a];
            let d = (0..n)
                .map(|s| if r[s] { count(a, s) } else { 0.0 })
                .collect();
            let t = (0..n * n)
                .map(|k| {
                    occs.phases(k / n, k % n)
                        .filter(|&i| occs.inside(r, i))
                        .map(|i| occs.share(i) * count(a, i))
                        .sum()
                })
                .collect();
            (d, t)
        };
        let ((d0, t0), (d1, t1)) = (f(0), f(1));
        Shares {
            dwell: [d0, d1],
            travel: [t0, t1],
            slack: 0.0,
            turns: self.turns.clone(),
        }
    }

    /// Any set `C` of occupancies that meets every reachable pair bounds the overlap:
    /// at an instant in `W_0 ∩ W_1` one of the two arms is in `C`, so
    /// `|W_0 ∩ W_1| <= w(C)`. Occupancies in `C` count nothing, the rest in full. `C` is
    /// a minimum weight cover (a minimum cut, König), weighing a dwell by the longest action
    /// at its station and a travel's phase by a factor (one set of shares per factor) times
    /// its share of the travel's time.
    pub(super) fn covers(&self, inst: &Instance, travel_factors: &[f64]) -> Vec<Shares> {
        let weight = |a: usize, k: usize, factor: f64| -> f64 {
            let occs = &self.occs[a];
            if k < occs.n {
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
                let (f, t) = occs.travel_of(k);
                factor * occs.share(k) * inst.arms[a].travel(f, t)
            }
        };
        // The nodes: each arm's occupancies in some pair, arm 0's first.
        let nodes: Vec<(usize, usize)> = (0..2)
            .flat_map(|a| {
                (0..self.occs[a].count())
                    .filter(move |&i| self.phase[a][i])
                    .map(move |i| (a, i))
            })
            .collect();
        let split = nodes.iter().filter(|n| n.0 == 0).count();
        let mut index = [
            vec![usize::MAX; self.occs[0].count()],
            vec![usize::MAX; self.occs[1].count()],
        ];
        for (v, &(a, i)) in nodes.iter().enumerate() {
            index[a][i] = v;
        }
        let mut adj = Bits::new(split, nodes.len() - split);
        for i in 0..self.pairs.rows() {
            for j in self.pairs.ones(i) {
                adj.set(index[0][i], index[1][j] - split);
            }
        }
        let twins = Twins::new(&adj);
        // A cover's shares: its occupancies free, and its slack where it has any.
        let ways = |caps: &[f64], forced: &dyn Fn(usize, usize) -> bool| -> Shares {
            let cut = twins.cover(caps);
            let covered =
                |a: usize, i: usize| forced(a, i) || index[a][i] != usize::MAX && cut[index[a][i]];
            let mut shares = self.shares(|a, i| if covered(a, i) { 0.0 } else { 1.0 });
            shares.slack = self.slack(inst, &covered);
            shares
        };
        let none = |_: usize, _: usize| false;
        let mut out: Vec<Shares> = travel_factors
            .iter()
            .map(|&factor| {
                let caps: Vec<f64> = nodes.iter().map(|&(a, i)| weight(a, i, factor)).collect();
                ways(&caps, &none)
            })
            .collect();
        // The same at the first factor with the first phase of every way into the region
        // and the last of every way out in the cover (free to take: the least cover of the
        // rest), for its slack: on the showcase cells at the bench 0.6 s.
        if let Some(&factor) = travel_factors.first() {
            let edge = |a: usize, i: usize| self.edge_phase(a, i);
            let caps: Vec<f64> = nodes
                .iter()
                .map(|&(a, i)| {
                    if edge(a, i) {
                        0.0
                    } else {
                        weight(a, i, factor)
                    }
                })
                .collect();
            out.push(ways(&caps, &edge));
        }
        out
    }

    /// True where occupancy `i` of arm `a` is the first phase of a way into the region
    /// (a travel from a station outside it to one inside) or the last of a way out.
    fn edge_phase(&self, a: usize, i: usize) -> bool {
        let o = &self.occs[a];
        if i < o.n {
            return false;
        }
        let (f, t) = o.travel_of(i);
        let (r, phases) = (&self.region[a], o.phases(f, t));
        (!r[f] && r[t] && phases.start == i) || (r[f] && !r[t] && phases.end == i + 1)
    }
}
