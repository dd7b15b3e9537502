//! Workcells: arms, tools, static obstacles and detected frames, loaded from TOML.
//!
//! # File format
//!
//! ```toml
//! name = "bench"                 # workcell name
//! world_frame = "world"          # name of the world frame everything below is in
//!
//! [[arms]]                       # one table per arm, in a fixed order (arm index = position)
//! name = "left"
//! urdf = "../robots/urdf/iiwa14.urdf"   # relative to this file
//! world_from_base = { p = [0.0, 0.45, 0.0], rpy_deg = [0, 0, 0] }
//! home = [0.0, 0.6, 0.0, -1.2, 0.0, 0.9, 0.0]   # radians, one per joint
//! [arms.tool]
//! name = "glue gun"
//! flange_from_tcp = { p = [0.0, 0.0, 0.15] }    # TCP z points out of the tool
//! capabilities = ["glue"]
//! shapes = [{ capsule = { radius = 0.025, length = 0.1 }, pose = { p = [0, 0, 0.08] } }]
//!
//! [[obstacles]]                  # static, in the world frame
//! name = "table"
//! box = [1.6, 1.4, 0.05]         # or cylinder/capsule = { radius, length }, sphere = { radius }
//! pose = { p = [0.3, 0.0, -0.025] }
//!
//! [frames]                       # the frames the detector reports: world_from_frame
//! workpiece = { p = [0.55, 0.0, 0.02], rpy_deg = [0, 0, 0] }
//! "small bolt storage" = { p = [0.35, 0.75, 0.02] }
//! ```
//!
//! A pose is `{ p = [x, y, z] }` plus at most one of `q = [x, y, z, w]`, `rpy = [r, p, y]`
//! (radians, URDF convention) or `rpy_deg`. Unknown keys are errors (they are usually typos).

mod load;
mod parse;

use std::collections::BTreeMap;
use std::path::Path;

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};

use crate::collision::{
    BodyShapes, CollisionShape, MOTION_MAX_JOINT_STEP, MOTION_MAX_POINT_STEP, PosedArm,
};
use crate::model::ShapeModel;
use crate::{Arm, RobotsError};

/// Returns the bytes of a file named in a workcell (URDF paths as written in the TOML; mesh
/// paths as written in the URDF, joined to the URDF's directory when relative).
pub type FileResolver<'a> = dyn Fn(&str) -> Result<Vec<u8>, String> + 'a;

/// A static obstacle.
#[derive(Debug, Clone)]
pub struct Obstacle {
    /// Name (`table`).
    pub name: String,
    /// Shape with its pose in the world (`world_from_shape`).
    pub shape: ShapeModel,
}

/// A loaded, validated workcell.
#[derive(Debug, Clone)]
pub struct Workcell {
    name: String,
    world_frame: String,
    arms: Vec<Arm>,
    obstacles: Vec<Obstacle>,
    frames: BTreeMap<String, Isometry3<f64>>,
    environment: PosedArm,
    source_hash: [u8; 32],
}

impl Workcell {
    /// Loads a workcell file; URDF paths are relative to the file's directory.
    pub fn load(path: impl AsRef<Path>) -> Result<Workcell, RobotsError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| RobotsError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let resolver = move |name: &str| -> Result<Vec<u8>, String> {
            let p = dir.join(name);
            std::fs::read(&p).map_err(|e| format!("cannot read {}: {e}", p.display()))
        };
        Workcell::from_toml_str(&text, &path.display().to_string(), &resolver)
    }

    /// Builds a workcell from TOML text; `label` names it in errors; `files` supplies the
    /// URDF (and mesh) bytes, e.g. received over the network.
    pub fn from_toml_str(
        text: &str,
        label: &str,
        files: &FileResolver<'_>,
    ) -> Result<Workcell, RobotsError> {
        load::build(text, label, files)
    }

    /// Workcell name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Name of the world frame.
    pub fn world_frame(&self) -> &str {
        &self.world_frame
    }
    /// The arms, in file order.
    pub fn arms(&self) -> &[Arm] {
        &self.arms
    }
    /// The arm called `name` and its index.
    pub fn arm(&self, name: &str) -> Option<(usize, &Arm)> {
        self.arms.iter().enumerate().find(|(_, a)| a.name() == name)
    }
    /// Static obstacles.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }
    /// Detected frames: name → `world_from_frame`.
    pub fn frames(&self) -> &BTreeMap<String, Isometry3<f64>> {
        &self.frames
    }
    /// BLAKE3 hash of the TOML text and every file it pulled in (cache key material).
    pub fn source_hash(&self) -> [u8; 32] {
        self.source_hash
    }
    /// All obstacles placed in the world (one body per obstacle).
    pub fn environment(&self) -> &PosedArm {
        &self.environment
    }

    /// Whether arm `arm` at `q` collides with itself.
    pub fn self_collides(&self, arm: usize, q: &[f64]) -> bool {
        let a = &self.arms[arm];
        a.posed(q).self_clash(a.self_collision_pairs())
    }

    /// Whether arm `arm` at `q` touches a static obstacle. The base body (0) is exempt: it
    /// stands on the table by construction.
    pub fn environment_collides(&self, arm: usize, q: &[f64]) -> bool {
        self.posed_hits_environment(&self.arms[arm].posed(q))
    }

    /// Whether posed arm bodies (except the base) touch the environment.
    pub fn posed_hits_environment(&self, posed: &PosedArm) -> bool {
        (1..posed.body_count()).any(|i| {
            (0..self.environment.body_count())
                .any(|j| posed.bodies_within(i, &self.environment, j, 0.0))
        })
    }

    /// Whether arm `arm` at `q` is free of self- and environment collision.
    pub fn config_free(&self, arm: usize, q: &[f64]) -> bool {
        let a = &self.arms[arm];
        let posed = a.posed(q);
        !posed.self_clash(a.self_collision_pairs()) && !self.posed_hits_environment(&posed)
    }

    /// Whether arm `a` at `qa` and arm `b` at `qb` touch.
    pub fn arms_collide(&self, a: usize, qa: &[f64], b: usize, qb: &[f64]) -> bool {
        self.arms[a]
            .posed(qa)
            .clashes_with(&[], &self.arms[b].posed(qb), &[])
    }

    /// Smallest distance from arm `arm` at `q` to the environment and to its own
    /// non-adjacent bodies (0 when in collision).
    pub fn clearance(&self, arm: usize, q: &[f64]) -> f64 {
        let a = &self.arms[arm];
        let posed = a.posed(q);
        let mut d = posed.self_distance(a.self_collision_pairs());
        for i in 1..posed.body_count() {
            for j in 0..self.environment.body_count() {
                d = d.min(posed.bodies_distance(i, &self.environment, j));
            }
        }
        d
    }

    /// Distance between arm `a` at `qa` and arm `b` at `qb`.
    pub fn arm_clearance(&self, a: usize, qa: &[f64], b: usize, qb: &[f64]) -> f64 {
        self.arms[a].posed(qa).distance_to(&self.arms[b].posed(qb))
    }

    /// Number of checks a motion check from `q0` to `q1` uses: consecutive configurations
    /// differ by at most [`MOTION_MAX_JOINT_STEP`] per joint and no point of the arm moves
    /// more than [`MOTION_MAX_POINT_STEP`] between them (by the reach bound).
    pub fn motion_steps(&self, arm: usize, q0: &[f64], q1: &[f64]) -> usize {
        let a = &self.arms[arm];
        let dq: Vec<f64> = q1.iter().zip(q0).map(|(x, y)| x - y).collect();
        let by_joint = dq.iter().map(|d| d.abs()).fold(0.0, f64::max) / MOTION_MAX_JOINT_STEP;
        let by_point = a.displacement_bound(&dq) / MOTION_MAX_POINT_STEP;
        by_joint.max(by_point).ceil().max(1.0) as usize
    }

    /// Whether the straight joint-space segment `q0 → q1` of arm `arm` is free of self- and
    /// environment collision, checked at the resolution of [`Workcell::motion_steps`]
    /// (both ends included).
    pub fn motion_free(&self, arm: usize, q0: &[f64], q1: &[f64]) -> bool {
        let a = &self.arms[arm];
        let n = self.motion_steps(arm, q0, q1);
        let mut q = q0.to_vec();
        let mut scratch = Vec::new();
        let mut posed = PosedArm::default();
        // Check the ends first, then bisect-ordered interior points (finds clashes sooner).
        let mut order: Vec<usize> = vec![0, n];
        let mut stride = n;
        while stride > 1 {
            let half = stride / 2;
            let mut k = half;
            while k < n {
                if k % stride != 0 {
                    order.push(k);
                }
                k += half.max(1);
            }
            stride = half;
        }
        let mut seen = vec![false; n + 1];
        for k in order.into_iter().chain(0..=n) {
            if seen[k] {
                continue;
            }
            seen[k] = true;
            let s = k as f64 / n as f64;
            for (i, v) in q.iter_mut().enumerate() {
                *v = q0[i] + s * (q1[i] - q0[i]);
            }
            a.pose_into(&q, &mut scratch, &mut posed);
            if posed.self_clash(a.self_collision_pairs()) || self.posed_hits_environment(&posed) {
                return false;
            }
        }
        true
    }

    /// Pose of a problem location in the world: the detected frame named by the location's
    /// frame (for a storage's frame: the frame named like the storage) × the location's pose.
    pub fn ground_location(
        &self,
        problem: &duet_protocol::Problem,
        location: &str,
    ) -> Result<Isometry3<f64>, RobotsError> {
        let err = |m: String| RobotsError::Location {
            location: location.to_string(),
            message: m,
        };
        let loc = problem
            .locations
            .get(location)
            .ok_or_else(|| err("not in the problem".into()))?;
        let frame_name = problem
            .storages
            .iter()
            .find(|(_, s)| s.frame == loc.frame)
            .map(|(name, _)| name.clone())
            .unwrap_or_else(|| loc.frame.clone());
        let world_from_frame = self.frames.get(&frame_name).ok_or_else(|| {
            err(format!(
                "frame \"{frame_name}\" is not among the workcell's frames {:?}",
                self.frames.keys().collect::<Vec<_>>()
            ))
        })?;
        loc.pose.validate().map_err(|m| err(format!("pose: {m}")))?;
        Ok(world_from_frame * isometry_from_pose(&loc.pose))
    }
}

/// Converts a wire [`duet_protocol::Pose`] (`parent_from_child`) to an `Isometry3`.
pub fn isometry_from_pose(pose: &duet_protocol::Pose) -> Isometry3<f64> {
    let [x, y, z, w] = pose.q;
    Isometry3::from_parts(
        Translation3::new(pose.p[0], pose.p[1], pose.p[2]),
        UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)),
    )
}

/// Converts an `Isometry3` to a wire [`duet_protocol::Pose`].
pub fn pose_from_isometry(iso: &Isometry3<f64>) -> duet_protocol::Pose {
    let t = iso.translation.vector;
    let q = iso.rotation.coords; // [i, j, k, w]
    duet_protocol::Pose {
        p: [t.x, t.y, t.z],
        q: [q[0], q[1], q[2], q[3]],
    }
}

pub(crate) fn environment_of(obstacles: &[Obstacle]) -> PosedArm {
    let bodies: Vec<BodyShapes> = obstacles
        .iter()
        .map(|o| BodyShapes::new(CollisionShape::from_model(&o.shape).into_iter().collect()))
        .collect();
    let poses = vec![Isometry3::identity(); bodies.len()];
    PosedArm::new(&bodies, &poses)
}
