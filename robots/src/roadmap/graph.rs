//! Graph search on a roadmap.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use super::Roadmap;

/// A path through a roadmap.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    /// Vertices from start to goal.
    pub vertices: Vec<usize>,
    /// Sum of edge travel times (s).
    pub time: f64,
}

#[derive(PartialEq)]
struct Entry(f64, usize);
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .0
            .total_cmp(&self.0)
            .then_with(|| other.1.cmp(&self.1))
    }
}

impl Roadmap {
    pub(crate) fn rebuild_adjacency(&mut self) {
        let mut adj = vec![Vec::new(); self.vertices.len()];
        for &(u, v, t) in &self.edges {
            adj[u as usize].push((v, t));
            adj[v as usize].push((u, t));
        }
        self.adjacency = adj;
    }

    /// Dijkstra from `start`: shortest travel time to every vertex (∞ when unreachable) and
    /// each vertex's predecessor.
    pub fn shortest_times_from(&self, start: usize) -> (Vec<f64>, Vec<Option<usize>>) {
        let n = self.vertices.len();
        let mut dist = vec![f64::INFINITY; n];
        let mut prev = vec![None; n];
        let mut heap = BinaryHeap::new();
        if start < n {
            dist[start] = 0.0;
            heap.push(Entry(0.0, start));
        }
        while let Some(Entry(d, u)) = heap.pop() {
            if d > dist[u] {
                continue;
            }
            for &(v, w) in &self.adjacency[u] {
                let v = v as usize;
                let nd = d + w;
                if nd < dist[v] {
                    dist[v] = nd;
                    prev[v] = Some(u);
                    heap.push(Entry(nd, v));
                }
            }
        }
        (dist, prev)
    }

    /// Fastest path from `start` to `goal`, `None` when they are not connected.
    pub fn shortest_path(&self, start: usize, goal: usize) -> Option<Path> {
        if goal >= self.vertices.len() {
            return None;
        }
        let (dist, prev) = self.shortest_times_from(start);
        if !dist[goal].is_finite() {
            return None;
        }
        let mut vertices = vec![goal];
        let mut at = goal;
        while let Some(p) = prev[at] {
            vertices.push(p);
            at = p;
        }
        vertices.reverse();
        Some(Path {
            vertices,
            time: dist[goal],
        })
    }

    /// Connected component label of every vertex (labels are the smallest vertex index).
    pub fn components(&self) -> Vec<usize> {
        let n = self.vertices.len();
        let mut label = vec![usize::MAX; n];
        for s in 0..n {
            if label[s] != usize::MAX {
                continue;
            }
            let mut stack = vec![s];
            label[s] = s;
            while let Some(u) = stack.pop() {
                for &(v, _) in &self.adjacency[u] {
                    if label[v as usize] == usize::MAX {
                        label[v as usize] = s;
                        stack.push(v as usize);
                    }
                }
            }
        }
        label
    }
}
