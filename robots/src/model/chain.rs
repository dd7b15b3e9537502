//! The chain data structure and forward kinematics over it.

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use super::geometry::ShapeModel;

/// Position, velocity and acceleration limits of one joint (radians, rad/s, rad/s²).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JointLimits {
    /// Lower position limit (rad).
    pub lower: f64,
    /// Upper position limit (rad).
    pub upper: f64,
    /// Maximum speed (rad/s).
    pub velocity: f64,
    /// Maximum acceleration (rad/s²).
    pub acceleration: f64,
}

/// One movable (revolute) joint.
#[derive(Debug, Clone)]
pub struct JointModel {
    /// URDF joint name.
    pub name: String,
    /// Pose of the joint frame in the previous body's frame, at zero angle
    /// (`parent_body_from_joint`), with all fixed joints in between folded in.
    pub parent_from_joint: Isometry3<f64>,
    /// Unit rotation axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// Limits.
    pub limits: JointLimits,
}

/// One rigid body of the chain (a link plus every link fixed to it).
#[derive(Debug, Clone)]
pub struct Body {
    /// Name of the URDF link that defines the body frame.
    pub name: String,
    /// Collision shapes, each with its pose in the body frame.
    pub shapes: Vec<ShapeModel>,
}

/// A serial chain: `joints.len()` revolute joints and `joints.len() + 1` bodies.
#[derive(Debug, Clone)]
pub struct Chain {
    /// The URDF robot name.
    pub name: String,
    /// Movable joints from base to tip.
    pub joints: Vec<JointModel>,
    /// Bodies: `bodies[0]` is the base, `bodies[i + 1]` is moved by `joints[i]`.
    pub bodies: Vec<Body>,
    /// Pose of the flange (the URDF tip link) in the last body's frame.
    pub last_body_from_flange: Isometry3<f64>,
}

impl Chain {
    /// Number of movable joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Forward kinematics of every body: writes `base_from_body` for all bodies into `out`
    /// (length `dof() + 1`) and returns `base_from_flange`.
    ///
    /// `q` must have `dof()` values (checked by the callers in [`crate::Arm`]).
    pub fn body_poses(&self, q: &[f64], out: &mut [Isometry3<f64>]) -> Isometry3<f64> {
        let mut base_from_body = Isometry3::identity();
        out[0] = base_from_body;
        for (i, joint) in self.joints.iter().enumerate() {
            base_from_body = base_from_body
                * joint.parent_from_joint
                * UnitQuaternion::from_axis_angle(&joint.axis, q[i]);
            out[i + 1] = base_from_body;
        }
        base_from_body * self.last_body_from_flange
    }

    /// Forward kinematics: `base_from_flange` at `q`.
    pub fn base_from_flange(&self, q: &[f64]) -> Isometry3<f64> {
        let mut base_from_body = Isometry3::identity();
        for (i, joint) in self.joints.iter().enumerate() {
            base_from_body = base_from_body
                * joint.parent_from_joint
                * UnitQuaternion::from_axis_angle(&joint.axis, q[i]);
        }
        base_from_body * self.last_body_from_flange
    }

    /// Joint frames in the base frame (`base_from_joint`, before the joint's own rotation),
    /// and the flange, at `q`. Used by the Jacobian.
    pub fn joint_frames(&self, q: &[f64], out: &mut Vec<Isometry3<f64>>) -> Isometry3<f64> {
        out.clear();
        let mut base_from_body = Isometry3::identity();
        for (i, joint) in self.joints.iter().enumerate() {
            let base_from_joint = base_from_body * joint.parent_from_joint;
            out.push(base_from_joint);
            base_from_body = base_from_joint * UnitQuaternion::from_axis_angle(&joint.axis, q[i]);
        }
        base_from_body * self.last_body_from_flange
    }

    /// Whether every value of `q` is within its joint's position limits (with `tolerance` rad).
    pub fn within_limits(&self, q: &[f64], tolerance: f64) -> bool {
        q.len() == self.joints.len()
            && self
                .joints
                .iter()
                .zip(q)
                .all(|(j, v)| *v >= j.limits.lower - tolerance && *v <= j.limits.upper + tolerance)
    }

    /// An upper bound on how far any point of body `b` (including its collision shapes) can
    /// be from the axis of joint `j` (`j < b`), in any configuration: the straight-line sum of
    /// the joint offsets from joint `j` to body `b`, plus the body's bounding radius around its
    /// frame origin. Motion checks and collision-table padding rely on it: a joint move of
    /// `Δq_j` displaces any point of body `b` by at most `Σ_{j<b} reach(j, b) · |Δq_j|`.
    pub fn reach_bound(&self, j: usize, b: usize, body_radius: f64) -> f64 {
        let mut d = 0.0;
        for k in (j + 1)..b {
            d += self.joints[k].parent_from_joint.translation.vector.norm();
        }
        d + body_radius
    }
}

/// `Isometry3` from a URDF `xyz` + `rpy` origin (roll about x, then pitch about y, then yaw
/// about z, all in the fixed parent frame, as URDF specifies).
pub(crate) fn isometry_from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}
