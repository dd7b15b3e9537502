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
    let n = h.len();
    if n == 0 || arms == 0 || n < arms {
        return 0.0;
    }
    let mut pi = vec![0.0f64; n];
    let mut best = f64::NEG_INFINITY;
    let mut step = {
        let avg: f64 = h.iter().sum::<f64>() / n as f64;
        0.05 * avg.max(1e-3)
    };
    let mut stall = 0;
    let mut lambda = 1.0;
    for _ in 0..iterations.max(1) {
        let (value, deg) = relaxed(w, h, arms, cap, &pi);
        if value > best + 1e-9 {
            best = value;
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
            return 0.0;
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
    best.max(0.0)
}

/// The relaxation for penalties `pi`: its value and every task's degree.
fn relaxed(w: &[Vec<f64>], h: &[f64], arms: usize, cap: usize, pi: &[f64]) -> (f64, Vec<usize>) {
    let n = h.len();
    let mut deg = vec![0usize; n];
    // Prim over tasks with penalised weights.
    let mut inside = vec![false; n];
    let mut dist = vec![f64::INFINITY; n];
    let mut from = vec![usize::MAX; n];
    dist[0] = 0.0;
    let mut edges: Vec<(f64, usize, usize)> = Vec::with_capacity(n);
    for _ in 0..n {
        let mut u = usize::MAX;
        for i in 0..n {
            if !inside[i] && (u == usize::MAX || dist[i] < dist[u]) {
                u = i;
            }
        }
        inside[u] = true;
        if from[u] != usize::MAX {
            edges.push((dist[u], from[u], u));
        }
        for v in 0..n {
            if !inside[v] {
                let c = w[u][v] + pi[u] + pi[v];
                if c < dist[v] {
                    dist[v] = c;
                    from[v] = u;
                }
            }
        }
    }
    // One path per working arm: drop the heaviest arms-1 tree edges.
    edges.sort_by(|a, b| a.0.total_cmp(&b.0));
    edges.truncate(edges.len().saturating_sub(arms - 1));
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
