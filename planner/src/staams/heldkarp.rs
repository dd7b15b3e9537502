//! A Held–Karp style bound on the arms' total travel, by Lagrangian relaxation.
//!
//! Both arms' tours (home → tasks → home) together visit every task once. Each task is
//! two nodes, its entry (first station) and its exit (last station), joined by a free edge
//! (its internal travel is counted with its processing); a tour edge runs from an exit to
//! an entry, so in the undirected view every node has degree 2 and the tours minus the
//! home node form a forest with one path per working arm. So the travel is at least a minimum spanning forest of
//! the tasks with that many components plus the cheapest edges to home (two per working
//! arm, at most two per task). Degree penalties `π` (subgradient ascent toward degree 2)
//! tighten it the way Held and Karp tighten 1-trees; every iterate is a valid bound.

/// Subgradient iterations for `tasks` tasks: 1000 up to 60 tasks (a few milliseconds; 300
/// left showcase 1's single-arm bound 0.01 s short of its optimum), 300 beyond.
pub fn iterations(tasks: usize) -> usize {
    if tasks <= 60 { 1000 } else { 300 }
}

/// Least total travel when `arms` arms (1 or 2) work: `w` symmetric node-to-node weights
/// (infinite where no tour edge can run), `h[t]` least travel between home and node `t`,
/// each node taking at most `cap` home edges.
/// `target`: an upper estimate of the travel (from a known plan) for Polyak steps; without
/// it, steps shrink geometrically.
pub fn travel_bound(
    w: &[Vec<f64>],
    h: &[f64],
    arms: usize,
    cap: usize,
    iterations: usize,
    target: Option<f64>,
) -> f64 {
    penalties(w, h, arms, cap, iterations, target).0
}

/// [`travel_bound`] and the degree penalties of its best iterate (zeros when there was
/// nothing to bound): any penalties give a valid bound, so a search may reuse these on
/// parts of the same graph.
pub fn penalties(
    w: &[Vec<f64>],
    h: &[f64],
    arms: usize,
    cap: usize,
    iterations: usize,
    target: Option<f64>,
) -> (f64, Vec<f64>) {
    let n = h.len();
    let mut pi = vec![0.0f64; n];
    if n == 0 || arms == 0 || n < arms {
        return (0.0, pi);
    }
    let mut best_pi = pi.clone();
    let mut best = f64::NEG_INFINITY;
    let mut step = {
        // (nodes without a home edge have infinite `h`: they do not set the scale)
        let finite: Vec<f64> = h.iter().copied().filter(|x| x.is_finite()).collect();
        let avg = finite.iter().sum::<f64>() / finite.len().max(1) as f64;
        0.05 * avg.max(1e-3)
    };
    let mut stall = 0;
    let mut lambda = 1.0;
    for _ in 0..iterations.max(1) {
        let (value, deg) = relaxed(w, h, arms, cap, &pi);
        if value > best + 1e-9 {
            best = value;
            best_pi.copy_from_slice(&pi);
            stall = 0;
        } else {
            stall += 1;
            if stall >= 10 {
                step *= 0.5;
                lambda *= 0.5;
                stall = 0;
            }
        }
        if !value.is_finite() {
            return (0.0, vec![0.0; n]);
        }
        let norm: f64 = deg.iter().map(|&d| ((d as f64) - 2.0).powi(2)).sum();
        if norm == 0.0 {
            break;
        }
        let st = match target {
            Some(t) if t > best => lambda * (t - value).max(0.0) / norm,
            _ => step,
        };
        for i in 0..n {
            pi[i] += st * (deg[i] as f64 - 2.0);
        }
    }
    if best <= 0.0 {
        return (0.0, vec![0.0; n]);
    }
    (best, best_pi)
}

/// The graph on which [`travel_bound`] with one arm bounds two arms' total travel when
/// both work, each leaving and returning to its own home.
///
/// Input: the entry/exit graph `w` of the tasks (entry `2t`, exit `2t + 1`, as for
/// [`travel_bound`]), and per arm `out[a][t]` (home `a` to `t`'s entry) and `ret[a][t]`
/// (`t`'s exit to home `a`), infinite where arm `a` cannot do `t`.
///
/// The two tours become one directed cycle through two pseudo-tasks: `Z0` is entered by
/// arm 0's return home and left by arm 1's departure, `Z1` the other way round, so the
/// cycle reads `Z1 → arm 0's tasks → Z0 → arm 1's tasks → Z1`. Written as entry/exit
/// nodes like the tasks, a tour that leaves home 0 can only come back to home 0 (a route
/// from one home to the other, which the two-path forest of `travel_bound(…, 2, …)`
/// allows, would close a cycle that misses the other arm's tasks). `Z0`'s entry is the
/// 1-tree's special node: the returned `h` holds its edges, `w` every other node (tasks
/// `0..2n`, then `Z0`'s exit, `Z1`'s entry, `Z1`'s exit). No pseudo-task links the other
/// directly, so both arms work.
pub fn two_homes(w: &[Vec<f64>], out: [&[f64]; 2], ret: [&[f64]; 2]) -> (Vec<Vec<f64>>, Vec<f64>) {
    let m = w.len();
    let n = m / 2;
    let inf = f64::INFINITY;
    let (z0_exit, z1_entry, z1_exit) = (m, m + 1, m + 2);
    let mut g = vec![vec![inf; m + 3]; m + 3];
    for (row, src) in g.iter_mut().zip(w) {
        row[..m].copy_from_slice(src);
    }
    let set = |g: &mut Vec<Vec<f64>>, i: usize, j: usize, c: f64| {
        g[i][j] = c;
        g[j][i] = c;
    };
    set(&mut g, z1_entry, z1_exit, 0.0);
    let mut h = vec![inf; m + 3];
    h[z0_exit] = 0.0;
    for t in 0..n {
        h[2 * t + 1] = ret[0][t];
        set(&mut g, z0_exit, 2 * t, out[1][t]);
        set(&mut g, z1_entry, 2 * t + 1, ret[1][t]);
        set(&mut g, z1_exit, 2 * t, out[0][t]);
    }
    (g, h)
}

/// Prim's next node: the one outside the tree (`inside` false) nearest to it (`dist`), the
/// first on a tie; `usize::MAX` when every node is inside.
pub(super) fn nearest_outside(dist: &[f64], inside: &[bool]) -> usize {
    let mut best = usize::MAX;
    for (x, (&d, &i)) in dist.iter().zip(inside).enumerate() {
        if !i && (best == usize::MAX || d < dist[best]) {
            best = x;
        }
    }
    best
}

/// The relaxation for penalties `pi`: its value and every task's degree.
fn relaxed(w: &[Vec<f64>], h: &[f64], arms: usize, cap: usize, pi: &[f64]) -> (f64, Vec<usize>) {
    let n = h.len();
    let mut deg = vec![0usize; n];
    // Prim over tasks with penalised weights; the next node is found in the pass that
    // updates the distances (the first nearest on a tie, as `nearest_outside` picks).
    let mut inside = vec![false; n];
    let mut dist = vec![f64::INFINITY; n];
    let mut from = vec![usize::MAX; n];
    dist[0] = 0.0;
    let mut edges: Vec<(f64, usize, usize)> = Vec::with_capacity(n);
    let mut u = 0;
    // pieces of the graph (no finite edge between two of them): Prim starts one at each
    let mut pieces = 0;
    for _ in 0..n {
        inside[u] = true;
        if from[u] != usize::MAX {
            edges.push((dist[u], from[u], u));
        } else {
            pieces += 1;
        }
        let (row, pu) = (&w[u], pi[u]);
        let mut next = usize::MAX;
        let mut nearest = f64::INFINITY;
        for (v, ((d, f), (&wv, &pv))) in dist
            .iter_mut()
            .zip(from.iter_mut())
            .zip(row.iter().zip(pi))
            .enumerate()
        {
            if inside[v] {
                continue;
            }
            let c = wv + pu + pv;
            if c < *d {
                *d = c;
                *f = u;
            }
            if next == usize::MAX || *d < nearest {
                nearest = *d;
                next = v;
            }
        }
        if next == usize::MAX {
            break;
        }
        u = next;
    }
    // One path per working arm: drop the heaviest tree edges until the forest has as many
    // components, beyond the graph's own pieces. (Each arm's tasks are in one piece, any
    // two of them joined by the arm's hop, so the arms' paths have `n - arms` edges; a
    // forest of fewer would drop edges whose penalised weight may be negative, and the
    // bound would rise above them: `a_hop_graph_in_pieces_...`.)
    edges.sort_by(|a, b| a.0.total_cmp(&b.0));
    edges.truncate(edges.len().saturating_sub(arms.saturating_sub(pieces)));
    let mut value: f64 = 0.0;
    for &(c, a, b) in &edges {
        value += c;
        deg[a] += 1;
        deg[b] += 1;
    }
    // Home edges: two per working arm, at most two per task.
    let mut hs: Vec<(f64, usize)> = (0..n).map(|t| (h[t] + pi[t], t)).collect();
    hs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut need = 2 * arms;
    for &(c, t) in &hs {
        if need == 0 {
            break;
        }
        let k = need.min(cap);
        value += c * k as f64;
        deg[t] += k;
        need -= k;
    }
    value -= 2.0 * pi.iter().sum::<f64>();
    (value, deg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    type Point = [f64; 2];

    fn hop(a: Point, b: Point) -> f64 {
        0.2 + ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
    }

    /// Least total travel of two closed tours, each from its own home, both non-empty,
    /// over tasks entered at `e[t]` and left at `x[t]`: by enumeration.
    fn brute(homes: [Point; 2], e: &[Point], x: &[Point]) -> f64 {
        fn best_tour(home: Point, set: &[usize], e: &[Point], x: &[Point]) -> f64 {
            fn go(at: Point, home: Point, left: &mut Vec<usize>, e: &[Point], x: &[Point]) -> f64 {
                if left.is_empty() {
                    return hop(at, home);
                }
                let mut best = f64::INFINITY;
                for i in 0..left.len() {
                    let t = left.swap_remove(i);
                    best = best.min(hop(at, e[t]) + go(x[t], home, left, e, x));
                    left.push(t);
                    let last = left.len() - 1;
                    left.swap(i, last);
                }
                best
            }
            go(home, home, &mut set.to_vec(), e, x)
        }
        let n = e.len();
        let mut best = f64::INFINITY;
        for mask in 1..(1u32 << n) - 1 {
            let (s0, s1): (Vec<usize>, Vec<usize>) = (0..n).partition(|&t| mask >> t & 1 == 1);
            best = best.min(best_tour(homes[0], &s0, e, x) + best_tour(homes[1], &s1, e, x));
        }
        best
    }

    /// The entry/exit graph and per-arm home travels of `e`, `x` for `two_homes`, and the
    /// home travels of the cheaper arm for the two-path forest.
    #[allow(clippy::type_complexity)]
    fn graphs(
        homes: [Point; 2],
        e: &[Point],
        x: &[Point],
    ) -> (Vec<Vec<f64>>, [Vec<f64>; 2], [Vec<f64>; 2], Vec<f64>) {
        let n = e.len();
        let mut w = vec![vec![f64::INFINITY; 2 * n]; 2 * n];
        for t in 0..n {
            w[2 * t][2 * t + 1] = 0.0;
            w[2 * t + 1][2 * t] = 0.0;
            for u in 0..n {
                if u != t {
                    w[2 * u + 1][2 * t] = hop(x[u], e[t]);
                    w[2 * t][2 * u + 1] = hop(x[u], e[t]);
                }
            }
        }
        let out = [0, 1].map(|a| e.iter().map(|&p| hop(homes[a], p)).collect::<Vec<_>>());
        let ret = [0, 1].map(|a| x.iter().map(|&p| hop(p, homes[a])).collect::<Vec<_>>());
        let mut h = vec![0.0; 2 * n];
        for t in 0..n {
            h[2 * t] = out[0][t].min(out[1][t]);
            h[2 * t + 1] = ret[0][t].min(ret[1][t]);
        }
        (w, out, ret, h)
    }

    #[test]
    fn two_homes_bound_holds_and_beats_the_two_path_forest() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let (mut tighter, mut share) = (0, 0.0);
        for case in 0..60 {
            let n = 2 + case % 5;
            let homes = [[0.0, 0.0], [rng.random_range(0.5..2.0), 0.0]];
            let mut pt = || [rng.random_range(-0.5..2.5), rng.random_range(0.0..1.0)];
            let e: Vec<Point> = (0..n).map(|_| pt()).collect();
            // Half the tasks are glue points (entered and left at one place), half are
            // pick-and-place.
            let x: Vec<Point> = (0..n)
                .map(|t| if t % 2 == 0 { e[t] } else { pt() })
                .collect();
            let exact = brute(homes, &e, &x);
            let (w, out, ret, h) = graphs(homes, &e, &x);
            let (g, h1) = two_homes(&w, [&out[0], &out[1]], [&ret[0], &ret[1]]);
            let new = travel_bound(&g, &h1, 1, 1, iterations(n), Some(exact * 1.05));
            let old = travel_bound(&w, &h, 2, 1, iterations(n), Some(exact * 1.05));
            assert!(
                new <= exact + 1e-9,
                "case {case}: bound {new} above the optimum {exact}"
            );
            if new > old + 1e-6 {
                tighter += 1;
            }
            share += new / exact / 60.0;
        }
        // Tours that must come back to their own home: the forest lets a route run from
        // one home to the other. (Measured: 43 of 60 tighter, 99.4 % of the optimum on
        // average against the forest's 91.8 %.)
        assert!(tighter >= 30, "tighter on only {tighter} of 60 cases");
        assert!(share >= 0.97, "on average {share} of the optimum");
    }

    #[test]
    fn a_hop_graph_in_pieces_keeps_the_two_path_bound_below_the_optimum() {
        // Task 0 only arm 0 can do, tasks 1 and 2 only arm 1, so no hop joins task 0 to
        // the others: arm 0 goes home → 0 → home (2 s), arm 1 home → 1 → 2 → home (3 s).
        // The graph is in two pieces, one per arm's path, so no tree edge may be dropped
        // beyond them (with negative penalties dropping one raised the bound, unboundedly).
        let inf = f64::INFINITY;
        let mut w = vec![vec![inf; 6]; 6];
        for t in 0..3 {
            w[2 * t][2 * t + 1] = 0.0;
            w[2 * t + 1][2 * t] = 0.0;
        }
        for (i, j) in [(3, 4), (5, 2)] {
            w[i][j] = 1.0;
            w[j][i] = 1.0;
        }
        let h = vec![1.0; 6];
        let exact = 5.0;
        for target in [None, Some(exact * 1.05)] {
            let b = travel_bound(&w, &h, 2, 1, iterations(3), target);
            assert!(
                b <= exact + 1e-9,
                "target {target:?}: bound {b} above the optimum {exact}"
            );
        }
    }

    #[test]
    fn exact_on_a_line() {
        // Tasks at x = 1, 2, 3; home at 0: one arm must travel 0→1→2→3→0 = 6.
        let x = [1.0f64, 2.0, 3.0];
        let w: Vec<Vec<f64>> = x
            .iter()
            .map(|a| x.iter().map(|b| (a - b).abs()).collect())
            .collect();
        let h: Vec<f64> = x.to_vec();
        let b = travel_bound(&w, &h, 1, 2, 100, None);
        assert!((4.0 - 1e-9..=6.0 + 1e-9).contains(&b), "{b}");
        // Two arms: 0→1→0 and 0→2→3→0: 2 + 6 = 8 ≥ bound.
        let b2 = travel_bound(&w, &h, 2, 2, 100, Some(9.0));
        assert!(b2 <= 8.0 + 1e-9, "{b2}");
    }
}
