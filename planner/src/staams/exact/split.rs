//! The integral split of a node's remaining tasks over two arms: the load bound's
//! fractional split, made exact on each task's least entry plus processing per arm (and
//! again with the root's Held–Karp penalties, [`Search::penalised_split`]).
//! On the 10-task boards the two together cut the branch and bound's nodes by three
//! fifths (seed 0: 119 k to 6.3 k; all ten: 1.38 M to 0.54 M; the plain split alone
//! 0.68 M), as the fractional split's gap is the integrality of a few tasks of 2 to 4 s
//! over two arms. Where there are tour tables the node bound leaves it out: the child's
//! tours prune what it would (session 37).

use super::super::instance::HOME;
use super::Search;

/// Up to this many remaining tasks the node bound splits them over two arms exactly
/// ([`best_split`]).
pub(super) const SPLIT_UP_TO: usize = 20;

/// Buffers of [`best_split`], kept by the search between nodes.
#[derive(Debug, Default)]
pub(super) struct SplitScratch {
    left: Vec<(f64, f64)>,
    right: Vec<(f64, f64)>,
    merged: Vec<(f64, f64)>,
}

/// The subsets of `part` (their costs on arm 0 and what they take off arm 1) that no other
/// subset dominates (as cheap on arm 0 and taking as much off arm 1), into `out`, arm 0's
/// cost rising and what leaves arm 1 with it. One task at a time: the front so far merged
/// with itself shifted by the task's costs, in order, the dominated dropped (a subset one
/// dominates stays dominated with the same tasks added). No sort, and the fronts are often
/// far smaller than the `2^k` subsets. `tmp` is a buffer.
fn front(part: &[[f64; 2]], out: &mut Vec<(f64, f64)>, tmp: &mut Vec<(f64, f64)>) {
    out.clear();
    out.push((0.0, 0.0));
    for c in part {
        tmp.clear();
        let (mut i, mut j) = (0, 0);
        let n = out.len();
        while i < n || j < n {
            // the next point by arm 0's cost (of a tie, the one taking more off arm 1)
            let p = if j == n {
                out[i]
            } else {
                let q = (out[j].0 + c[0], out[j].1 + c[1]);
                if i < n && (out[i].0 < q.0 || (out[i].0 == q.0 && out[i].1 >= q.1)) {
                    out[i]
                } else {
                    j += 1;
                    if tmp.last().is_none_or(|l| q.1 > l.1) {
                        tmp.push(q);
                    }
                    continue;
                }
            };
            i += 1;
            if tmp.last().is_none_or(|l| p.1 > l.1) {
                tmp.push(p);
            }
        }
        std::mem::swap(out, tmp);
    }
}

/// The least makespan of splitting tasks with costs `cost[t][a]` (least entry plus
/// processing on arm `a`, infinite where it cannot) over two arms that are free at
/// `ready[a]` (their time plus the least way home): each arm's time is at least its
/// tasks' costs on top of `ready`, since every task is entered by one travel. The
/// fractional split of the load bound, made integral; `-inf` where some task fits
/// neither arm.
///
/// Meet in the middle: the tasks either arm can take are halved, and each half's subsets
/// (to arm 0) that no other dominates are listed in order ([`front`]); the two lists are
/// then walked against each other, each subset of the first half with the second half's
/// subsets where the two arms' times cross (as the first half's cost on both arms rises,
/// that crossing moves down the second list). At most `2^(n/2)` subsets per half.
pub(super) fn best_split(cost: &[[f64; 2]], ready: [f64; 2], sc: &mut SplitScratch) -> f64 {
    let mut r = ready;
    let mut free: smallvec::SmallVec<[[f64; 2]; 24]> = smallvec::SmallVec::new();
    for c in cost {
        match (c[0].is_finite(), c[1].is_finite()) {
            (true, true) => free.push(*c),
            (true, false) => r[0] += c[0],
            (false, true) => r[1] += c[1],
            (false, false) => return f64::NEG_INFINITY,
        }
    }
    // every free task on arm 1 to start with; a subset moves its tasks to arm 0
    let all1: f64 = free.iter().map(|c| c[1]).sum();
    let r1 = r[1] + all1;
    let (a, b) = free.split_at(free.len() / 2);
    let SplitScratch {
        left,
        right,
        merged,
    } = sc;
    front(a, left, merged);
    front(b, right, merged);
    // Along either front both costs rise, so `xb + yb` does along the right one: arm 0's
    // time reaches arm 1's (`r0 + xa + xb >= r1 - ya - yb`) from the first point whose
    // `xb + yb` reaches `r1 - r0 - xa - ya`, which falls along the left front.
    let mut best = f64::INFINITY;
    let mut k = right.len();
    for &(xa, ya) in left.iter() {
        let need = r1 - r[0] - xa - ya;
        while k > 0 && right[k - 1].0 + right[k - 1].1 >= need {
            k -= 1;
        }
        for j in [k.wrapping_sub(1), k] {
            if let Some(&(xb, yb)) = right.get(j) {
                best = best.min((r[0] + xa + xb).max(r1 - ya - yb));
            }
        }
    }
    // room for the rounding of the sums
    best - 1e-9
}

impl Search<'_> {
    /// [`best_split`] with the root's Held–Karp exit penalties `π` ([`Bounds::node_pi`])
    /// moved along each arm's chain: a task costs its least entry plus processing plus the
    /// `π` of the task entered from, less its own `π`; an arm that takes tasks returns from
    /// one of them, adding its `π`. Along a chain the penalties telescope, so any `π` gives
    /// a valid bound. The root's penalties raise the exits that many hops would leave
    /// from, which the plain split lets every task be entered from at once. `costs` and
    /// `sc` are buffers.
    ///
    /// 10-task boards 0–9 (nodes, thousands, against the plain split alone): 7.4 → 6.5,
    /// 32 → 27, 109 → 81, 51 → 27, 16 → 11, 6.3 → 4.9, 21 → 17, 185 → 159, 113 → 91,
    /// 131 → 114.
    ///
    /// [`Bounds::node_pi`]: super::super::Bounds::node_pi
    pub(super) fn penalised_split(&self, costs: &mut Vec<[f64; 2]>, sc: &mut SplitScratch) -> f64 {
        let n = self.inst.tasks.len();
        let px = |u: usize| self.b.node_pi[2 * u + 1];
        let mut ready = [0.0; 2];
        for (a, r) in ready.iter_mut().enumerate() {
            let home = if self.station[a] == HOME {
                0.0
            } else {
                self.relax.arms[a].travel(self.station[a], HOME)
            };
            let last = (0..n)
                .filter(|&u| !self.done[u] && self.cando[u][a])
                .map(|u| self.b.exit[u][a] + px(u))
                .fold(f64::INFINITY, f64::min);
            *r = self.time[a] + home.min(last);
        }
        costs.clear();
        for t in (0..n).filter(|&t| !self.done[t]) {
            let mut per = [f64::INFINITY; 2];
            for (a, c) in per.iter_mut().enumerate() {
                if !self.cando[t][a] {
                    continue;
                }
                let mut m = self.go[a][self.station[a] * n + t].1;
                for u in 0..n {
                    if u != t && !self.done[u] {
                        m = m.min(self.b.edge[a][u][t] + px(u));
                    }
                }
                *c = m - px(t);
            }
            costs.push(per);
        }
        best_split(costs, ready, sc)
    }
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::{SplitScratch, best_split};

    /// Every split of the tasks over the two arms, tried one by one.
    fn brute(cost: &[[f64; 2]], ready: [f64; 2]) -> f64 {
        let n = cost.len();
        let mut best = f64::INFINITY;
        for mask in 0u32..(1 << n) {
            let mut t = ready;
            for (i, c) in cost.iter().enumerate() {
                let a = usize::from(mask & (1 << i) == 0);
                t[a] += c[a];
            }
            best = best.min(t[0].max(t[1]));
        }
        best
    }

    /// The meet in the middle gives the least split of every random case (tasks only one
    /// arm can take among them; some with equal costs on both arms, or whole ones), from 0
    /// to 13 tasks, and nothing where a task fits neither arm.
    #[test]
    fn the_split_is_the_least_over_every_split() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for case in 0..600 {
            let n = case % 14;
            let cost: Vec<[f64; 2]> = (0..n)
                .map(|_| {
                    let mut c: [f64; 2] = [rng.random_range(0.5..4.0), rng.random_range(0.5..4.0)];
                    // (the same cost on both arms, or whole seconds: ties everywhere)
                    match case % 5 {
                        3 => c[1] = c[0],
                        4 => c = [c[0].round(), c[1].round()],
                        _ => {}
                    }
                    if rng.random_bool(0.15) {
                        c[rng.random_range(0..2)] = f64::INFINITY;
                    }
                    c
                })
                .collect();
            let ready = [rng.random_range(0.0..6.0), rng.random_range(0.0..6.0)];
            let mut sc = SplitScratch::default();
            let (fast, slow) = (best_split(&cost, ready, &mut sc), brute(&cost, ready));
            assert!(
                (fast - slow).abs() < 1e-6,
                "case {case}: {fast} against {slow} for {cost:?} from {ready:?}"
            );
        }
        let stuck = [[1.0, 2.0], [f64::INFINITY, f64::INFINITY]];
        assert_eq!(
            best_split(&stuck, [0.0, 0.0], &mut SplitScratch::default()),
            f64::NEG_INFINITY
        );
    }
}
