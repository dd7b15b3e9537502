//! Component connection: join a target's roadmap component to home's (RRT-Connect).
//!
//! After the k-nearest edges are in, a target whose every IK vertex lies outside home's
//! connected component is useless to the scheduler. For such a target, two trees grow
//! towards each other (Kuffner & LaValle's RRT-Connect): tree A is the target vertex's
//! component, tree B is home's component. Each round draws a sample (uniform in the joint
//! limits, or every fourth round a vertex of the other tree), *extends* one tree one step
//! towards it and *connects* the other tree to the new vertex (repeated steps until reached
//! or blocked); then the trees swap roles. Every step is a roadmap edge like any other: no
//! point of the arm moves more than [`RoadmapOptions::max_edge_displacement`] along it and
//! it passes [`Workcell::motion_free`], so the collision table's padding argument (see
//! [`super`]) covers the new edges unchanged. Each target has its own seeded RNG and a
//! budget of [`RoadmapOptions::connect_samples`] samples; targets are processed in order,
//! so the result is deterministic.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::RoadmapOptions;
use crate::{Arm, Workcell};

/// Vertices and edges of the growing roadmap, as the connection phase sees them.
pub(super) struct Growing<'a> {
    /// Configurations (new ones are appended).
    pub vertices: &'a mut Vec<Vec<f64>>,
    /// Edges `(u, v)` with `u < v` (new ones are appended).
    pub edges: &'a mut Vec<(usize, usize)>,
    /// Component label of every vertex (kept up to date).
    pub label: &'a mut Vec<usize>,
}

/// Outcome of one connection attempt.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Connect {
    /// The two components are one now.
    Joined,
    /// The budget ran out.
    Failed,
}

fn diff(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x - y).collect()
}

/// Tries to join the component of vertex `from` with the component of vertex `to`.
pub(super) fn connect_components(
    cell: &Workcell,
    arm_index: usize,
    g: &mut Growing<'_>,
    from: usize,
    to: usize,
    options: &RoadmapOptions,
    seed: u64,
) -> Connect {
    let arm = &cell.arms()[arm_index];
    let (la, lb) = (g.label[from], g.label[to]);
    if la == lb {
        return Connect::Joined;
    }
    let mut trees: [Vec<usize>; 2] = [
        (0..g.vertices.len())
            .filter(|&v| g.label[v] == la)
            .collect(),
        (0..g.vertices.len())
            .filter(|&v| g.label[v] == lb)
            .collect(),
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let limits = arm.limits();
    let step = options.max_edge_displacement;
    let mut grow = 0usize;
    for round in 0..options.connect_samples {
        let sample: Vec<f64> = if round % 4 == 3 {
            let other = &trees[1 - grow];
            g.vertices[other[rng.random_range(0..other.len())]].clone()
        } else {
            limits
                .iter()
                .map(|l| rng.random_range(l.lower..=l.upper))
                .collect()
        };
        // Extend tree `grow` one step towards the sample.
        if let Some(new) = extend(cell, arm_index, arm, g, &mut trees[grow], &sample, step) {
            let target = g.vertices[new].clone();
            // Connect the other tree to the new vertex.
            let other = 1 - grow;
            while let Some(v) = extend(cell, arm_index, arm, g, &mut trees[other], &target, step) {
                if g.vertices[v] == target {
                    // Reached: `v` duplicates `new`; re-point `v`'s edge to `new`.
                    merge_duplicate(g, v, new);
                    relabel(g.label, la, lb);
                    return Connect::Joined;
                }
            }
        }
        grow = 1 - grow;
    }
    Connect::Failed
}

/// One step from the nearest vertex of `tree` towards `q` (at most `step` displacement);
/// adds the vertex and its edge when the motion is free and returns it.
fn extend(
    cell: &Workcell,
    arm_index: usize,
    arm: &Arm,
    g: &mut Growing<'_>,
    tree: &mut Vec<usize>,
    q: &[f64],
    step: f64,
) -> Option<usize> {
    let near = *tree.iter().min_by(|&&a, &&b| {
        arm.displacement_bound(&diff(q, &g.vertices[a]))
            .total_cmp(&arm.displacement_bound(&diff(q, &g.vertices[b])))
    })?;
    let qn = &g.vertices[near];
    let dq = diff(q, qn);
    let d = arm.displacement_bound(&dq);
    if d < 1e-9 {
        return None;
    }
    let new: Vec<f64> = if d <= step {
        q.to_vec()
    } else {
        let s = step / d;
        qn.iter().zip(&dq).map(|(a, b)| a + s * b).collect()
    };
    if !cell.config_free(arm_index, &new) || !cell.motion_free(arm_index, qn, &new) {
        return None;
    }
    let id = g.vertices.len();
    g.vertices.push(new);
    g.label.push(g.label[near]);
    g.edges.push((near.min(id), near.max(id)));
    tree.push(id);
    Some(id)
}

/// `dup` is the last vertex added and has the same configuration as `keep`: re-point its
/// single edge to `keep` and drop it.
fn merge_duplicate(g: &mut Growing<'_>, dup: usize, keep: usize) {
    debug_assert_eq!(dup + 1, g.vertices.len());
    if let Some(e) = g.edges.pop() {
        let other = if e.0 == dup { e.1 } else { e.0 };
        g.edges.push((other.min(keep), other.max(keep)));
    }
    g.vertices.pop();
    g.label.pop();
}

fn relabel(label: &mut [usize], a: usize, b: usize) {
    let to = a.min(b);
    for l in label.iter_mut() {
        if *l == a || *l == b {
            *l = to;
        }
    }
}
