//! The Held–Karp graph of the tasks' hops and the two-arm travel bound on it.

use super::super::instance::{ArmId, HOME, Instance, StationId, TaskId};

/// The Held–Karp graph over task entry (`2t`) and exit (`2t + 1`) nodes: `w[i][j]` the least
/// `travel(arm, from, to)` over arms between an exit and an entry (symmetric, infinite where
/// no hop can run, 0 between a task's own entry and exit), `h[i]` the least travel between
/// home and the node.
pub(in crate::staams) fn hk_graph(
    inst: &Instance,
    never: &[Vec<bool>],
    travel: &dyn Fn(ArmId, StationId, StationId) -> f64,
) -> (Vec<Vec<f64>>, Vec<f64>) {
    let g = hk_legs(inst, never, travel);
    let h = g.home();
    (g.w, h)
}

/// The entry/exit graph of [`hk_graph`] with each arm's own legs from and to home.
struct HkLegs {
    /// Node-to-node weights.
    w: Vec<Vec<f64>>,
    /// `out[a][t]`: least travel of arm `a` from home to `t`'s first station.
    out: Vec<Vec<f64>>,
    /// `ret[a][t]`: least travel of arm `a` from `t`'s last station home.
    ret: Vec<Vec<f64>>,
}

impl HkLegs {
    /// Per node, the least travel between it and any arm's home.
    fn home(&self) -> Vec<f64> {
        let n = self.w.len() / 2;
        let mut h = vec![f64::INFINITY; 2 * n];
        for (out, ret) in self.out.iter().zip(&self.ret) {
            for t in 0..n {
                h[2 * t] = h[2 * t].min(out[t]);
                h[2 * t + 1] = h[2 * t + 1].min(ret[t]);
            }
        }
        h
    }
}

#[allow(clippy::needless_range_loop)]
fn hk_legs(
    inst: &Instance,
    never: &[Vec<bool>],
    travel: &dyn Fn(ArmId, StationId, StationId) -> f64,
) -> HkLegs {
    let n = inst.tasks.len();
    let inf = f64::INFINITY;
    let m = 2 * n;
    let mut w2 = vec![vec![inf; m]; m];
    let mut out = vec![vec![inf; n]; inst.arms.len()];
    let mut ret = vec![vec![inf; n]; inst.arms.len()];
    for t in 0..n {
        w2[2 * t][2 * t + 1] = 0.0;
        w2[2 * t + 1][2 * t] = 0.0;
    }
    for a in 0..inst.arms.len() {
        for t in 0..n {
            if !inst.can_do(t, a) || inst.tasks[t].actions.is_empty() {
                continue;
            }
            let firsts = inst.stations(t, a, 0);
            let lasts = inst.stations(t, a, inst.tasks[t].actions.len() - 1);
            for &s in firsts {
                out[a][t] = out[a][t].min(travel(a, HOME, s));
            }
            for &s in lasts {
                ret[a][t] = ret[a][t].min(travel(a, s, HOME));
            }
            for u in 0..n {
                if u == t || !inst.can_do(u, a) || inst.tasks[u].actions.is_empty() || never[u][t] {
                    continue;
                }
                let ul = inst.stations(u, a, inst.tasks[u].actions.len() - 1);
                let d = ul
                    .iter()
                    .flat_map(|&x| firsts.iter().map(move |&y| travel(a, x, y)))
                    .fold(inf, f64::min);
                let (i, j) = (2 * u + 1, 2 * t);
                if d < w2[i][j] {
                    w2[i][j] = d;
                    w2[j][i] = d;
                }
            }
        }
    }
    HkLegs { w: w2, out, ret }
}

/// The least total travel (hops between tasks and home) of two arms that both work: the
/// better of two Held–Karp bounds, on the two-path forest of [`hk_graph`] and on
/// [`super::super::heldkarp::two_homes`]. The second knows that each arm comes back to its own
/// home and is usually the higher; their Lagrangian ascents differ, so neither is always.
/// `target`: an upper estimate of that travel. Also the degree penalties of the forest
/// form's best iterate, per entry (`2t`) and exit (`2t + 1`) node, for the branch and
/// bound's per-node travel bound ([`super::Bounds::node_pi`]).
pub(in crate::staams) fn two_arm_travel(
    inst: &Instance,
    never: &[Vec<bool>],
    travel: &dyn Fn(ArmId, StationId, StationId) -> f64,
    target: Option<f64>,
) -> (f64, Vec<f64>) {
    let iterations = super::super::heldkarp::iterations(inst.tasks.len());
    let legs = hk_legs(inst, never, travel);
    let forest =
        || super::super::heldkarp::penalties(&legs.w, &legs.home(), 2, 1, iterations, target);
    let (Some(o), Some(r)) = (legs.out.get(..2), legs.ret.get(..2)) else {
        return forest();
    };
    let homes = || {
        let (w, h) = super::super::heldkarp::two_homes(&legs.w, [&o[0], &o[1]], [&r[0], &r[1]]);
        super::super::heldkarp::travel_bound(&w, &h, 1, 1, iterations, target)
    };
    // The two ascents are independent; on large boards they run at once, before the
    // search has the cores (200 tasks: about 0.2 s of the set-up).
    let ((forest, pi), homes) = if inst.tasks.len() > PARALLEL_ASCENTS {
        std::thread::scope(|scope| {
            let other = scope.spawn(homes);
            let f = forest();
            match other.join() {
                Ok(h) => (f, h),
                Err(panic) => std::panic::resume_unwind(panic),
            }
        })
    } else {
        (forest(), homes())
    };
    (forest.max(homes), pi)
}

/// Beyond this many tasks [`two_arm_travel`] runs its two ascents on two threads.
const PARALLEL_ASCENTS: usize = 60;

/// `never[u][t]`: `t` can never directly follow `u` on an arm, because `t` must end before
/// `u` starts (a chain of precedences) and one of them takes time: `u` then `t` would need
/// `start(u) >= end(t) >= start(t) + p(t) >= end(u) + p(t) >= start(u) + p(u) + p(t)`.
/// (A glue at `p` and its bolt's place at `p`: the place never comes right before the glue,
/// so its free hop at the same spot does not exist.)
pub(in crate::staams) fn never_next(inst: &Instance, topo: &[TaskId]) -> Vec<Vec<bool>> {
    let n = inst.tasks.len();
    let dur: Vec<f64> = (0..n)
        .map(|t| {
            (0..inst.tasks[t].actions.len())
                .map(|k| inst.duration(t, k))
                .sum()
        })
        .collect();
    // anc[t][p]: p must end before t starts.
    let mut anc = vec![vec![false; n]; n];
    for &t in topo {
        for &p in inst.preds(t) {
            if p >= n || p == t {
                continue;
            }
            anc[t][p] = true;
            let (lo, hi) = if p < t {
                let (a, b) = anc.split_at_mut(t);
                (&a[p], &mut b[0])
            } else {
                let (a, b) = anc.split_at_mut(p);
                (&b[0], &mut a[t])
            };
            for (h, &l) in hi.iter_mut().zip(lo.iter()) {
                *h |= l;
            }
        }
    }
    for u in 0..n {
        for t in 0..n {
            anc[u][t] = anc[u][t] && dur[u] + dur[t] > 0.0;
        }
    }
    anc
}
