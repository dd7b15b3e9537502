//! Minimum weight vertex covers of bipartite graphs (König), by a minimum cut.

use std::collections::{HashMap, VecDeque};

use super::bits::Bits;

/// A minimum weight vertex cover of a bipartite graph: nodes `0..split` on the left,
/// `split..caps.len()` on the right, `edges` left → right. Max flow from a source through
/// the left nodes (capacity = weight) and the edges (unbounded) to the right nodes and a
/// sink, by blocking flows on level graphs (Dinic: a pair graph of millions of edges takes
/// a few level graphs, where one shortest augmenting path at a time took a minute); the
/// cover is the left nodes the source cannot reach in the residual graph and the right
/// nodes it can.
pub(super) fn min_cover(split: usize, caps: &[f64], edges: &[(usize, usize)]) -> Vec<bool> {
    let m = caps.len();
    let (src, sink) = (m, m + 1);
    let nodes = m + 2;
    // Arcs in pairs (arc k's reverse is k ^ 1), then grouped by tail (`first`, `order`).
    let mut tail: Vec<usize> = Vec::with_capacity(2 * (m + edges.len()));
    let mut to: Vec<usize> = Vec::with_capacity(2 * (m + edges.len()));
    let mut cap: Vec<f64> = Vec::with_capacity(2 * (m + edges.len()));
    let mut arc = |u: usize, v: usize, c: f64| {
        tail.extend([u, v]);
        to.extend([v, u]);
        cap.extend([c, 0.0]);
    };
    for (i, &c) in caps.iter().enumerate() {
        if i < split {
            arc(src, i, c);
        } else {
            arc(i, sink, c);
        }
    }
    for &(u, v) in edges {
        arc(u, v, f64::INFINITY);
    }
    let mut first = vec![0usize; nodes + 1];
    for &u in &tail {
        first[u + 1] += 1;
    }
    for u in 0..nodes {
        first[u + 1] += first[u];
    }
    let mut order = vec![0usize; tail.len()];
    let mut fill = first.clone();
    for (k, &u) in tail.iter().enumerate() {
        order[fill[u]] = k;
        fill[u] += 1;
    }
    let open = |c: f64| c > 1e-12;
    let mut level = vec![u32::MAX; nodes];
    let levels = |cap: &[f64], level: &mut Vec<u32>| -> bool {
        level.iter_mut().for_each(|l| *l = u32::MAX);
        level[src] = 0;
        let mut queue = VecDeque::from([src]);
        while let Some(u) = queue.pop_front() {
            for &k in &order[first[u]..first[u + 1]] {
                let v = to[k];
                if level[v] == u32::MAX && open(cap[k]) {
                    level[v] = level[u] + 1;
                    queue.push_back(v);
                }
            }
        }
        level[sink] != u32::MAX
    };
    let mut next = vec![0usize; nodes];
    let mut path: Vec<usize> = Vec::new();
    while levels(&cap, &mut level) {
        next.copy_from_slice(&first[..nodes]);
        // Depth first along the level graph, each node's arcs tried once per level graph.
        let mut u = src;
        loop {
            if u == sink {
                let push = path.iter().map(|&k| cap[k]).fold(f64::INFINITY, f64::min);
                for &k in &path {
                    cap[k] -= push;
                    cap[k ^ 1] += push;
                }
                // back to the first saturated arc's tail
                let cut = path.iter().position(|&k| !open(cap[k])).unwrap_or(0);
                path.truncate(cut);
                u = path.last().map_or(src, |&k| to[k]);
                continue;
            }
            let mut advanced = false;
            while next[u] < first[u + 1] {
                let k = order[next[u]];
                let v = to[k];
                if open(cap[k]) && level[v] == level[u] + 1 {
                    path.push(k);
                    u = v;
                    advanced = true;
                    break;
                }
                next[u] += 1;
            }
            if advanced {
                continue;
            }
            // a dead end: no arc of `u` leads on within this level graph
            level[u] = u32::MAX;
            match path.pop() {
                Some(k) => {
                    u = tail[k];
                    next[u] += 1;
                }
                None => break,
            }
        }
    }
    levels(&cap, &mut level);
    (0..m)
        .map(|v| {
            let reached = level[v] != u32::MAX;
            if v < split { !reached } else { reached }
        })
        .collect()
}

/// The groups of the rows of `b` with the same bits, numbered from 0 in the order of their
/// first row.
fn twins(b: &Bits) -> Vec<usize> {
    let mut ids: HashMap<&[u64], usize> = HashMap::new();
    (0..b.rows())
        .map(|r| {
            let next = ids.len();
            *ids.entry(b.row(r)).or_insert(next)
        })
        .collect()
}

/// A bipartite graph with its twins merged, for [`min_cover`]s under several weightings:
/// nodes of one side with the same neighbours are all in a minimum cover or none are (where
/// one is left out, its neighbours are all in, and then none of its twins is needed), so
/// each set of twins is one node of their summed weight. The right side is merged first,
/// then the left over the merged right; the pairs of a cell's occupancies shrink to a
/// fraction.
pub(super) struct Twins {
    /// Left nodes.
    split: usize,
    /// Per node (left, then right): its group (right groups numbered from `lefts`).
    group: Vec<usize>,
    /// Groups on the left.
    lefts: usize,
    /// Groups in all.
    groups: usize,
    /// The edges between groups, left → right, in order.
    edges: Vec<(usize, usize)>,
}

impl Twins {
    /// The graph of `adj`: its rows the left nodes, its columns the right ones (nodes
    /// `adj.rows()..` in [`Twins::cover`]), a bit per edge.
    pub(super) fn new(adj: &Bits) -> Twins {
        let split = adj.rows();
        let right = twins(&adj.transpose());
        let rights = right.iter().max().map_or(0, |&g| g + 1);
        // each left node's neighbours as right groups
        let mut merged = Bits::new(split, rights);
        for i in 0..split {
            for j in adj.ones(i) {
                merged.set(i, right[j]);
            }
        }
        let left = twins(&merged);
        let lefts = left.iter().max().map_or(0, |&g| g + 1);
        let mut first = vec![usize::MAX; lefts];
        for (i, &g) in left.iter().enumerate() {
            if first[g] == usize::MAX {
                first[g] = i;
            }
        }
        let edges = first
            .iter()
            .enumerate()
            .flat_map(|(g, &i)| merged.ones(i).map(move |r| (g, lefts + r)))
            .collect();
        let group: Vec<usize> = left
            .into_iter()
            .chain(right.into_iter().map(|g| lefts + g))
            .collect();
        Twins {
            split,
            group,
            lefts,
            groups: lefts + rights,
            edges,
        }
    }

    /// A minimum weight cover of the graph (node weights `caps`, left nodes first), as
    /// [`min_cover`].
    pub(super) fn cover(&self, caps: &[f64]) -> Vec<bool> {
        let mut gcaps = vec![0.0; self.groups];
        for (v, &c) in caps.iter().enumerate() {
            gcaps[self.group[v]] += c;
        }
        let cut = min_cover(self.lefts, &gcaps, &self.edges);
        debug_assert!(self.group[..self.split].iter().all(|&g| g < self.lefts));
        self.group.iter().map(|&g| cut[g]).collect()
    }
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

    /// Random bipartite graphs with many twins: the flow's cover and the twins' cover are
    /// covers, of the least weight any subset of the nodes covers them with.
    #[test]
    fn flows_and_merged_twins_give_least_weight_covers() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for _ in 0..200 {
            let (l, r) = (rng.random_range(1..6), rng.random_range(1..6));
            let m = l + r;
            let caps: Vec<f64> = (0..m).map(|_| rng.random_range(0..4) as f64).collect();
            // few distinct neighbourhoods: each right node copies one of two patterns
            let patterns: Vec<Vec<bool>> = (0..2)
                .map(|_| (0..l).map(|_| rng.random_bool(0.5)).collect())
                .collect();
            let edges: Vec<(usize, usize)> = (0..r)
                .flat_map(|j| {
                    let p = &patterns[rng.random_range(0..2)];
                    (0..l)
                        .filter(|&i| p[i])
                        .map(move |i| (i, l + j))
                        .collect::<Vec<_>>()
                })
                .collect();
            let weight = |c: &[bool]| (0..m).filter(|&v| c[v]).map(|v| caps[v]).sum::<f64>();
            let covers = |c: &[bool]| edges.iter().all(|&(u, v)| c[u] || c[v]);
            let least = (0u32..1 << m)
                .map(|bits| (0..m).map(|v| bits >> v & 1 == 1).collect::<Vec<_>>())
                .filter(|c| covers(c))
                .map(|c| weight(&c))
                .fold(f64::INFINITY, f64::min);
            let flow = min_cover(l, &caps, &edges);
            let mut adj = Bits::new(l, r);
            for &(u, v) in &edges {
                adj.set(u, v - l);
            }
            let twins = Twins::new(&adj).cover(&caps);
            for c in [&flow, &twins] {
                assert!(covers(c), "{edges:?} {c:?}");
                assert!((weight(c) - least).abs() < 1e-9, "{} vs {least}", weight(c));
            }
        }
    }
}
