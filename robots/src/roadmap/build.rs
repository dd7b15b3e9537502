//! Building roadmaps and the collision table (parallel with rayon).

use nalgebra::{Isometry3, Translation3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use std::collections::BTreeSet;

use super::connect::{Connect, Growing, connect_components};
use super::table::CollisionTable;
use super::{IkCount, Roadmap, RoadmapOptions, Roadmaps, Target, VertexKind};
use crate::collision::PosedArm;
use crate::{Arm, Workcell};

impl Roadmaps {
    /// Builds one roadmap per arm and the collision table between arms 0 and 1 (no cache).
    pub fn build(cell: &Workcell, targets: &[Target], options: &RoadmapOptions) -> Roadmaps {
        // one thread per arm: each arm's roadmap is seeded on its own, so the result is the
        // same as building them one after the other
        let roadmaps: Vec<Roadmap> = std::thread::scope(|scope| {
            let handles: Vec<_> = (0..cell.arms().len())
                .map(|i| scope.spawn(move || build_roadmap(cell, i, targets, options)))
                .collect();
            // a panic is re-raised: building the same seeded roadmap again would repeat it
            handles
                .into_iter()
                .map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
                .collect()
        });
        let table = if roadmaps.len() >= 2 {
            Some(collision_table(cell, 0, &roadmaps[0], 1, &roadmaps[1]))
        } else {
            None
        };
        Roadmaps {
            key: super::cache::key_hex(cell, targets, options),
            targets: targets.iter().map(|t| t.name.clone()).collect(),
            roadmaps,
            table,
        }
    }
}

/// The approach pose of a target: `approach_distance` back along the tool z axis.
pub fn approach_pose(world_from_tcp: &Isometry3<f64>, distance: f64) -> Isometry3<f64> {
    world_from_tcp * Translation3::new(0.0, 0.0, -distance)
}

/// A target solution and, when found, its approach solution.
type Seed = (Vec<f64>, Option<Vec<f64>>);

fn dist2(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// Roadmap of arm `arm_index`.
pub fn build_roadmap(
    cell: &Workcell,
    arm_index: usize,
    targets: &[Target],
    options: &RoadmapOptions,
) -> Roadmap {
    let arm = &cell.arms()[arm_index];
    let mut vertices: Vec<Vec<f64>> = vec![arm.home().to_vec()];
    let mut kinds = vec![VertexKind::Home];
    let mut forced_edges: Vec<(usize, usize)> = Vec::new();

    // Target seeds, in parallel over targets.
    let seeds: Vec<(IkCount, Vec<Seed>)> = targets
        .par_iter()
        .map(|t| target_seeds(cell, arm_index, arm, t, options))
        .collect();
    let ik_counts: Vec<IkCount> = seeds.iter().map(|(c, _)| *c).collect();
    for (ti, (_, list)) in seeds.into_iter().enumerate() {
        for (q, approach) in list {
            let at = vertices.len();
            vertices.push(q);
            kinds.push(VertexKind::Target {
                target: ti,
                approach: false,
            });
            if let Some(a) = approach {
                vertices.push(a);
                kinds.push(VertexKind::Target {
                    target: ti,
                    approach: true,
                });
                forced_edges.push((at, at + 1));
            }
        }
    }

    // Chains: the straight joint-space line from home to the approach of each target's first
    // solution, cut into pieces of at most `chain_spacing` displacement, when it is free.
    let first_entries: Vec<usize> = (0..targets.len())
        .filter_map(|ti| {
            let first = kinds.iter().position(|k| {
                *k == VertexKind::Target {
                    target: ti,
                    approach: false,
                }
            })?;
            Some(
                if kinds.get(first + 1)
                    == Some(&VertexKind::Target {
                        target: ti,
                        approach: true,
                    })
                {
                    first + 1
                } else {
                    first
                },
            )
        })
        .collect();
    let chains: Vec<Option<Vec<Vec<f64>>>> = first_entries
        .par_iter()
        .map(|&e| {
            let (q0, q1) = (&vertices[0], &vertices[e]);
            let dq: Vec<f64> = q1.iter().zip(q0).map(|(a, b)| a - b).collect();
            let pieces = (arm.displacement_bound(&dq) / options.chain_spacing)
                .ceil()
                .max(1.0) as usize;
            if !cell.motion_free(arm_index, q0, q1) {
                return None;
            }
            Some(
                (1..pieces)
                    .map(|k| {
                        q0.iter()
                            .zip(&dq)
                            .map(|(a, d)| a + d * k as f64 / pieces as f64)
                            .collect()
                    })
                    .collect(),
            )
        })
        .collect();
    for (e, chain) in first_entries.iter().zip(chains) {
        let Some(chain) = chain else { continue };
        if vertices.len() + chain.len() > options.vertices_per_arm {
            break;
        }
        let mut prev = 0;
        for q in chain {
            vertices.push(q);
            kinds.push(VertexKind::Sample);
            forced_edges.push((prev.min(vertices.len() - 1), prev.max(vertices.len() - 1)));
            prev = vertices.len() - 1;
        }
        forced_edges.push((prev.min(*e), prev.max(*e)));
    }

    // Random samples: perturbations of randomly chosen existing vertices (expansive sampling:
    // the roadmap grows where the task is, and neighbours are close enough to connect), drawn
    // sequentially for determinism and checked in parallel batches.
    let mut rng = ChaCha8Rng::seed_from_u64(
        options.seed ^ (arm_index as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15),
    );
    let limits = arm.limits();
    let mut attempts = 0usize;
    while vertices.len() < options.vertices_per_arm && attempts < options.vertices_per_arm * 200 {
        let batch: Vec<Vec<f64>> = (0..128)
            .map(|_| {
                let base = &vertices[rng.random_range(0..vertices.len())];
                limits
                    .iter()
                    .zip(base)
                    .map(|(l, b)| {
                        (b + rng.random_range(-options.sample_step..=options.sample_step))
                            .clamp(l.lower, l.upper)
                    })
                    .collect()
            })
            .collect();
        attempts += batch.len();
        let free: Vec<bool> = batch
            .par_iter()
            .map(|q| cell.config_free(arm_index, q))
            .collect();
        for (q, ok) in batch.into_iter().zip(free) {
            if ok && vertices.len() < options.vertices_per_arm {
                vertices.push(q);
                kinds.push(VertexKind::Sample);
            }
        }
    }

    // Candidate edges: k nearest by travel time, short enough, deduplicated.
    let n = vertices.len();
    let mut candidates: Vec<(usize, usize)> = (0..n)
        .into_par_iter()
        .flat_map_iter(|u| {
            let mut near: Vec<(f64, usize)> = (0..n)
                .filter(|&v| v != u)
                .map(|v| {
                    let dq: Vec<f64> = vertices[v]
                        .iter()
                        .zip(&vertices[u])
                        .map(|(a, b)| a - b)
                        .collect();
                    (arm.travel_time(&dq), v)
                })
                .collect();
            let k = options.neighbors.min(near.len());
            if k > 0 {
                near.select_nth_unstable_by(k - 1, |a, b| a.0.total_cmp(&b.0));
            }
            near.truncate(k);
            near.into_iter().map(move |(_, v)| (u.min(v), u.max(v)))
        })
        .collect();
    candidates.extend(forced_edges.iter().copied());
    candidates.sort_unstable();
    candidates.dedup();
    let edges: Vec<(u32, u32, f64)> = candidates
        .par_iter()
        .filter_map(|&(u, v)| {
            let dq: Vec<f64> = vertices[v]
                .iter()
                .zip(&vertices[u])
                .map(|(a, b)| a - b)
                .collect();
            let forced = forced_edges.contains(&(u, v));
            if !forced && arm.displacement_bound(&dq) > options.max_edge_displacement {
                return None;
            }
            cell.motion_free(arm_index, &vertices[u], &vertices[v])
                .then(|| (u as u32, v as u32, arm.travel_time(&dq)))
        })
        .collect();

    let mut edges = edges;
    let unconnected = connect_targets(cell, arm_index, &mut vertices, &mut edges, &kinds, options);
    kinds.resize(vertices.len(), VertexKind::Sample);
    let n = vertices.len();

    // Paddings from half of every incident edge.
    let bodies = arm.dof() + 1;
    let mut padding = vec![vec![0.0; bodies]; n];
    for &(u, v, _) in &edges {
        let (u, v) = (u as usize, v as usize);
        let half: Vec<f64> = vertices[v]
            .iter()
            .zip(&vertices[u])
            .map(|(a, b)| (a - b) / 2.0)
            .collect();
        let ds: Vec<f64> = (0..bodies)
            .map(|b| arm.body_displacement_bound(b, &half))
            .collect();
        for w in [u, v] {
            for (p, d) in padding[w].iter_mut().zip(&ds) {
                *p = f64::max(*p, *d);
            }
        }
    }
    let mut roadmap = Roadmap {
        arm: arm.name().to_string(),
        vertices,
        kinds,
        edges,
        padding,
        target_ik: ik_counts,
        unconnected,
        adjacency: Vec::new(),
    };
    roadmap.rebuild_adjacency();
    roadmap
}

/// Up to `solutions_per_target` collision-free IK solutions of a target, spread over the
/// solution list, each with the nearest free solution of its approach pose.
fn target_seeds(
    cell: &Workcell,
    arm_index: usize,
    arm: &Arm,
    target: &Target,
    options: &RoadmapOptions,
) -> (IkCount, Vec<Seed>) {
    let all = arm.ik(&target.world_from_tcp, arm.home());
    let found = all.len();
    let sols: Vec<Vec<f64>> = all
        .into_iter()
        .filter(|q| cell.config_free(arm_index, q))
        .collect();
    let count = IkCount {
        solutions: found,
        free: sols.len(),
    };
    // Greedy farthest-point selection starting from the solution nearest to home.
    let mut chosen: Vec<Vec<f64>> = Vec::new();
    let mut rest = sols;
    while chosen.len() < options.solutions_per_target && !rest.is_empty() {
        let pick = if chosen.is_empty() {
            0
        } else {
            let score = |q: &Vec<f64>| {
                chosen
                    .iter()
                    .map(|c| dist2(c, q))
                    .fold(f64::INFINITY, f64::min)
            };
            (0..rest.len())
                .max_by(|&a, &b| score(&rest[a]).total_cmp(&score(&rest[b])))
                .unwrap_or(0)
        };
        chosen.push(rest.swap_remove(pick));
    }
    let seeds = chosen
        .into_iter()
        .map(|q| {
            let approach = if options.approach_distance > 0.0 {
                let pose = approach_pose(&target.world_from_tcp, options.approach_distance);
                arm.ik(&pose, &q)
                    .into_iter()
                    .find(|a| cell.config_free(arm_index, a) && cell.motion_free(arm_index, &q, a))
            } else {
                None
            };
            (q, approach)
        })
        .collect();
    (count, seeds)
}

/// The connection phase (see [`super::connect`]): every target that has vertices but none
/// in home's component gets its vertices joined to home's component, one after the other
/// until one succeeds. New vertices and edges are appended (edges with their travel times).
/// Returns the targets that stay unconnected.
fn connect_targets(
    cell: &Workcell,
    arm_index: usize,
    vertices: &mut Vec<Vec<f64>>,
    edges: &mut Vec<(u32, u32, f64)>,
    kinds: &[VertexKind],
    options: &RoadmapOptions,
) -> Vec<usize> {
    let arm = &cell.arms()[arm_index];
    let mut label = component_labels(
        vertices.len(),
        edges.iter().map(|e| (e.0 as usize, e.1 as usize)),
    );
    let targets: BTreeSet<usize> = kinds
        .iter()
        .filter_map(|k| match k {
            VertexKind::Target { target, .. } => Some(*target),
            _ => None,
        })
        .collect();
    let mut new_edges: Vec<(usize, usize)> = Vec::new();
    let mut unconnected = Vec::new();
    for ti in targets {
        let mine: Vec<usize> = (0..kinds.len())
            .filter(|&v| {
                kinds[v]
                    == VertexKind::Target {
                        target: ti,
                        approach: false,
                    }
            })
            .collect();
        if mine.iter().any(|&v| label[v] == label[0]) {
            continue;
        }
        let mut joined = false;
        for (k, &v) in mine.iter().enumerate() {
            let seed = options.seed
                ^ (arm_index as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)
                ^ ((ti as u64) << 20 | k as u64).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            let mut g = Growing {
                vertices,
                edges: &mut new_edges,
                label: &mut label,
            };
            if connect_components(cell, arm_index, &mut g, v, 0, options, seed) == Connect::Joined {
                joined = true;
                break;
            }
        }
        if !joined {
            unconnected.push(ti);
        }
    }
    for (u, v) in new_edges {
        let dq: Vec<f64> = vertices[v]
            .iter()
            .zip(&vertices[u])
            .map(|(a, b)| a - b)
            .collect();
        edges.push((u as u32, v as u32, arm.travel_time(&dq)));
    }
    unconnected
}

/// Component label of every vertex (the smallest vertex index of its component).
fn component_labels(n: usize, edges: impl Iterator<Item = (usize, usize)>) -> Vec<usize> {
    let mut adj = vec![Vec::new(); n];
    for (u, v) in edges {
        adj[u].push(v);
        adj[v].push(u);
    }
    let mut label = vec![usize::MAX; n];
    for s in 0..n {
        if label[s] != usize::MAX {
            continue;
        }
        label[s] = s;
        let mut stack = vec![s];
        while let Some(u) = stack.pop() {
            for &w in &adj[u] {
                if label[w] == usize::MAX {
                    label[w] = s;
                    stack.push(w);
                }
            }
        }
    }
    label
}

/// The collision table between arm `a`'s and arm `b`'s roadmaps (rows parallel).
pub fn collision_table(
    cell: &Workcell,
    a: usize,
    ra: &Roadmap,
    b: usize,
    rb: &Roadmap,
) -> CollisionTable {
    let arm_a = &cell.arms()[a];
    let arm_b = &cell.arms()[b];
    let posed_a: Vec<PosedArm> = ra.vertices.par_iter().map(|q| arm_a.posed(q)).collect();
    let posed_b: Vec<PosedArm> = rb.vertices.par_iter().map(|q| arm_b.posed(q)).collect();
    // Whole-arm bounding spheres (padding included) for the broad phase.
    let whole = |p: &PosedArm, pad: &[f64]| -> (nalgebra::Point3<f64>, f64) {
        let live: Vec<_> = p
            .spheres
            .iter()
            .zip(pad)
            .filter(|((_, r), _)| *r > 0.0)
            .collect();
        let n = live.len().max(1) as f64;
        let c = nalgebra::Point3::from(
            live.iter()
                .map(|((c, _), _)| c.coords)
                .sum::<nalgebra::Vector3<f64>>()
                / n,
        );
        let r = live
            .iter()
            .map(|((s, r), m)| (s - c).norm() + r + *m)
            .fold(0.0, f64::max);
        (c, r)
    };
    let sph_a: Vec<_> = posed_a
        .iter()
        .zip(&ra.padding)
        .map(|(p, m)| whole(p, m))
        .collect();
    let sph_b: Vec<_> = posed_b
        .iter()
        .zip(&rb.padding)
        .map(|(p, m)| whole(p, m))
        .collect();
    let cols = rb.vertices.len();
    let words = CollisionTable::words_per_row(cols);
    let rows: Vec<Vec<u64>> = (0..ra.vertices.len())
        .into_par_iter()
        .map(|u| {
            let mut row = vec![0u64; words];
            let (ca, rad_a) = sph_a[u];
            for v in 0..cols {
                let (cb, rad_b) = sph_b[v];
                let reach = rad_a + rad_b;
                if (ca - cb).norm_squared() > reach * reach {
                    continue;
                }
                if posed_a[u].clashes_with(&ra.padding[u], &posed_b[v], &rb.padding[v]) {
                    row[v / 64] |= 1 << (v % 64);
                }
            }
            row
        })
        .collect();
    CollisionTable::from_rows(cols, rows)
}

/// Clashes of arm `a` *at rest* at configuration `qa` (no padding: it does not move) with
/// every vertex of arm `b`'s roadmap, each grown by its padding (arm `b` dwelling there or
/// moving along any edge through it). Sound by the padding argument of [`super`] with a
/// zero padding on the resting side; much less conservative than the vertex table when one
/// arm works while the other travels.
pub fn rest_clashes(cell: &Workcell, a: usize, qa: &[f64], b: usize, rb: &Roadmap) -> Vec<bool> {
    let posed_a = cell.arms()[a].posed(qa);
    let zero = vec![0.0; posed_a.spheres.len()];
    let arm_b = &cell.arms()[b];
    rb.vertices
        .par_iter()
        .zip(&rb.padding)
        .map(|(qb, pad)| posed_a.clashes_with(&zero, &arm_b.posed(qb), pad))
        .collect()
}
