//! Minimum weight vertex covers of bipartite graphs (König), by a minimum cut.

use std::collections::VecDeque;

/// A minimum weight vertex cover of a bipartite graph: nodes `0..split` on the left,
/// `split..caps.len()` on the right, `edges` left → right. Max flow (augmenting paths,
/// shortest first) from a source through the left nodes (capacity = weight) and the edges
/// (unbounded) to the right nodes and a sink; the cover is the left nodes the source cannot
/// reach in the residual graph and the right nodes it can.
pub(super) fn min_cover(split: usize, caps: &[f64], edges: &[(usize, usize)]) -> Vec<bool> {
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
