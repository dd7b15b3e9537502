//! Roadmaps per arm and the collision table between two arms.
//!
//! # Roadmap
//! Vertices: the home configuration; for every [`Target`], up to
//! [`RoadmapOptions::solutions_per_target`] collision-free IK solutions (spread over the arm
//! angle) and, for each, the nearest solution of its *approach pose*
//! ([`RoadmapOptions::approach_distance`] back along the tool z axis), joined by an edge; a
//! chain of vertices along the straight joint-space line from home to each target's first
//! approach (pieces of at most [`RoadmapOptions::chain_spacing`]) when that line is free; then
//! seeded random samples grown from existing vertices (each joint offset by at most
//! [`RoadmapOptions::sample_step`]) that are free of self- and environment collision, up to
//! [`RoadmapOptions::vertices_per_arm`]. (Uniform samples are useless here: 500 points in a
//! 7-D joint box lie ~2 rad apart, too far for short edges.) Edges: each vertex to its
//! [`RoadmapOptions::neighbors`] nearest (by travel time), when the straight joint-space segment
//! passes [`crate::Workcell::motion_free`] and no point of the arm moves more than
//! [`RoadmapOptions::max_edge_displacement`] along it. Edge weight = [`crate::Arm::travel_time`]
//! (rest to rest at the joint velocity and acceleration limits); shortest paths by Dijkstra.
//!
//! # Connection
//! The vertex budget ([`RoadmapOptions::vertices_per_arm`]) caps chains and random samples,
//! never target vertices, so with many targets some chains are left out and a target's
//! vertices can end up in a component without home. A last phase joins each such target to
//! home's component by RRT-Connect (two trees grown towards each other, every step an
//! ordinary roadmap edge: displacement at most [`RoadmapOptions::max_edge_displacement`],
//! [`crate::Workcell::motion_free`]), at most [`RoadmapOptions::connect_samples`] samples per
//! target vertex tried. A target still apart afterwards is listed in
//! [`Roadmap::unconnected`]; [`Roadmap::reach`] tells it apart from a target out of reach.
//! These vertices may take a roadmap beyond its budget.
//!
//! # Collision table (sound for motions, not only for dwells)
//! Each vertex `u` gets a padding per body `b`: `pad_b(u) = max over edges (u, w) of
//! bound_b((q_w − q_u) / 2)`, where `bound_b(Δq) = Σ_{j<b} reach(j, b)·|Δq_j|` bounds how far
//! any point of body `b` moves under a linear joint move `Δq`
//! ([`crate::Arm::body_displacement_bound`]). `clash(u, v)` is set when some body `b` of arm A
//! at `u` and body `c` of arm B at `v` are within `pad_b(u) + pad_c(v)` of each other.
//!
//! *Claim.* If arm A dwells at or moves along roadmap edges through vertices `U` and, at the
//! same time, arm B dwells at or moves along edges through vertices `V`, and no pair in `U × V`
//! clashes, the arms never touch. *Argument.* Every configuration on an edge `(u, w)` is at
//! most half the edge from one of its ends, say `u`; there every point of body `b` is within
//! `bound_b(Δq/2) ≤ pad_b(u)` of where it is at `u`, so body `b` stays inside its shape at `u`
//! grown by `pad_b(u)`. The same holds for B, and grown shapes more than `pad_b(u) + pad_c(v)`
//! apart do not meet. Dwelling is the special case of no motion. So the scheduler may treat
//! "path vs path" and "path vs dwell" as "any vertex pair of the two clashes"
//! ([`CollisionTable::paths_clash`]). The converse does not hold (the table is conservative).
//!
//! *At rest.* An arm that dwells at `u` does not move, so its padding there can be 0:
//! [`rest_clashes`] checks it unpadded against the other arm's padded vertices, and two
//! resting arms need only [`crate::Workcell::arms_collide`]. Schedulers use these for
//! dwell-versus-travel and dwell-versus-dwell, the table for travel-versus-travel.
//!
//! # Cache
//! [`Roadmaps::build_cached`] stores the result (bincode) under
//! `roadmaps-<key>.bin`, `key` = BLAKE3 of the workcell's sources, the targets and the options.

mod build;
mod cache;
mod connect;
mod graph;
mod table;

use nalgebra::Isometry3;
use serde::{Deserialize, Serialize};

pub use build::rest_clashes;
pub use graph::Path;
pub use table::CollisionTable;

/// A pose the arms must be able to reach (a grounded problem location).
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    /// Location name.
    pub name: String,
    /// TCP pose in the world.
    pub world_from_tcp: Isometry3<f64>,
}

/// What a roadmap vertex is.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub enum VertexKind {
    /// The arm's home configuration.
    Home,
    /// An IK solution of `targets[target]` (`approach: false`) or of its approach pose.
    Target {
        /// Index into the targets given to the builder.
        target: usize,
        /// Whether this is the approach pose.
        approach: bool,
    },
    /// A random sample.
    Sample,
}

/// IK solutions of one target for one arm.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct IkCount {
    /// Solutions within the joint limits.
    pub solutions: usize,
    /// Of those, free of self- and environment collision.
    pub free: usize,
}

/// How an arm's roadmap reaches a target.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TargetReach {
    /// No IK solution within the joint limits.
    OutOfReach,
    /// IK solutions exist but every one collides (self or environment).
    Colliding,
    /// Collision-free IK solutions exist but none is connected to home.
    NoPathFromHome,
    /// At least one target vertex is in home's component.
    Connected,
}

/// Build parameters (the defaults are what the benchmarks measure).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RoadmapOptions {
    /// Vertices per arm that chains and random samples fill up to (home and target vertices
    /// count; target and connection vertices are kept beyond it).
    pub vertices_per_arm: usize,
    /// Nearest neighbours each vertex tries to connect to.
    pub neighbors: usize,
    /// Longest allowed edge: bound on any arm point's displacement along it (m).
    pub max_edge_displacement: f64,
    /// IK solutions kept per target.
    pub solutions_per_target: usize,
    /// Approach pose distance back along the tool z axis (m); 0 disables approach vertices.
    pub approach_distance: f64,
    /// RNG seed for the samples.
    pub seed: u64,
    /// Largest per-joint offset (rad) of a random sample from the vertex it grows from.
    pub sample_step: f64,
    /// Home-to-target chains are cut into pieces of at most this displacement bound (m).
    pub chain_spacing: f64,
    /// Samples the connection phase may draw per target vertex it tries to join to home's
    /// component (see the module docs, *Connection*).
    pub connect_samples: usize,
}

impl Default for RoadmapOptions {
    fn default() -> Self {
        RoadmapOptions {
            vertices_per_arm: 500,
            neighbors: 12,
            max_edge_displacement: 0.2,
            solutions_per_target: 4,
            approach_distance: 0.05,
            seed: 7,
            sample_step: 0.06,
            chain_spacing: 0.12,
            connect_samples: 2000,
        }
    }
}

/// The roadmap of one arm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Roadmap {
    /// Arm name.
    pub arm: String,
    /// Vertex configurations.
    pub vertices: Vec<Vec<f64>>,
    /// What each vertex is.
    pub kinds: Vec<VertexKind>,
    /// Edges `(u, v, travel time s)` with `u < v`.
    pub edges: Vec<(u32, u32, f64)>,
    /// `padding[u][b]`: collision-table padding of body `b` at vertex `u` (m).
    pub padding: Vec<Vec<f64>>,
    /// Per target: IK solutions found and how many of them are collision-free.
    pub target_ik: Vec<IkCount>,
    /// Targets with collision-free IK vertices none of which the connection phase could
    /// join to home's component within its budget.
    pub unconnected: Vec<usize>,
    adjacency: Vec<Vec<(u32, f64)>>,
}

/// Roadmaps for every arm of a workcell and the collision table between arms 0 and 1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Roadmaps {
    /// Hex cache key (BLAKE3 of workcell sources, targets, options).
    pub key: String,
    /// Target names, in the order given.
    pub targets: Vec<String>,
    /// One roadmap per arm, in workcell order.
    pub roadmaps: Vec<Roadmap>,
    /// Clashes between arm 0's and arm 1's vertices (`None` for a one-arm workcell).
    pub table: Option<CollisionTable>,
}

impl Roadmap {
    /// Vertices that reach `target` (not its approach), in roadmap order.
    pub fn target_vertices(&self, target: usize) -> Vec<usize> {
        self.kinds
            .iter()
            .enumerate()
            .filter(|(_, k)| {
                **k == VertexKind::Target {
                    target,
                    approach: false,
                }
            })
            .map(|(i, _)| i)
            .collect()
    }

    /// How this roadmap reaches `target` (see [`TargetReach`]).
    pub fn reach(&self, target: usize) -> TargetReach {
        let ik = self.target_ik.get(target).copied().unwrap_or_default();
        let comps = self.components();
        let home = self.kinds.iter().position(|k| *k == VertexKind::Home);
        if ik.solutions == 0 {
            TargetReach::OutOfReach
        } else if ik.free == 0 {
            TargetReach::Colliding
        } else if self
            .target_vertices(target)
            .iter()
            .any(|&v| home.is_some_and(|h| comps[v] == comps[h]))
        {
            TargetReach::Connected
        } else {
            TargetReach::NoPathFromHome
        }
    }

    /// Neighbours of `u` with edge travel times.
    pub fn neighbors(&self, u: usize) -> &[(u32, f64)] {
        &self.adjacency[u]
    }
}
