//! Forward kinematics, Jacobians and inverse kinematics.
//!
//! Inverse kinematics has two solvers:
//! - [`srs`]: closed form for 7-DoF *spherical–revolute–spherical* arms such as the LBR iiwa
//!   (axes z y z y z y z with the shoulder axes meeting at one point and the wrist axes at
//!   another). The redundancy is the *arm angle* ψ: the rotation of the elbow about the
//!   shoulder–wrist line. For a target pose and each ψ there are up to 8 solutions (elbow ±,
//!   shoulder flip, wrist flip); sampling ψ gives solutions that cover the self-motion.
//! - [`numeric`]: damped least squares (Levenberg–Marquardt) with seeded random restarts, for
//!   any chain (the UR-type arm) and as the SRS solver's fallback.
//!
//! The geometry is detected from the URDF at load time ([`srs::SrsGeometry::detect`]), so
//! nothing assumes the iiwa by name.

mod jacobian;
pub mod numeric;
pub mod srs;

pub use jacobian::pose_error;

/// Options for [`crate::Arm::ik_with`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkOptions {
    /// Arm angles sampled over a full turn by the closed-form solver (plus the seed's own).
    pub arm_angle_samples: usize,
    /// Finer sampling used when the coarse one finds nothing within the limits.
    pub fine_arm_angle_samples: usize,
    /// Random restarts of the numeric solver (after the seed) when closed form finds nothing
    /// or does not apply.
    pub numeric_restarts: usize,
    /// Two solutions closer than this (max-norm, rad) count as one.
    pub distinct_tolerance: f64,
    /// Keep at most this many solutions (the nearest to the seed).
    pub max_solutions: usize,
    /// Accept a numeric solution when position error ≤ this (m) and rotation error ≤ this (rad).
    pub tolerance: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            arm_angle_samples: 12,
            fine_arm_angle_samples: 240,
            numeric_restarts: 24,
            distinct_tolerance: 1e-3,
            max_solutions: 64,
            tolerance: 1e-9,
        }
    }
}
