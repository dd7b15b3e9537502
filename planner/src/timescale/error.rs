//! The one error enum of the time-scaling area.

/// Why a path could not be built or time-scaled.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TimescaleError {
    /// The path has no waypoints.
    #[error("path has no waypoints")]
    NoWaypoints,
    /// A waypoint has a different number of joints than the first.
    #[error("waypoint {index} has {found} joints, expected {expected}")]
    WaypointDimension {
        /// Index of the waypoint.
        index: usize,
        /// Joints of the first waypoint.
        expected: usize,
        /// Joints of this waypoint.
        found: usize,
    },
    /// A waypoint coordinate is NaN or infinite.
    #[error("waypoint {index}, joint {joint}: coordinate is not finite")]
    NonFiniteWaypoint {
        /// Index of the waypoint.
        index: usize,
        /// Index of the joint.
        joint: usize,
    },
    /// The blend tolerance is negative or not finite.
    #[error("blend tolerance {tolerance} must be finite and ≥ 0")]
    InvalidTolerance {
        /// The tolerance given (rad).
        tolerance: f64,
    },
    /// A limit is not a positive finite number, or the lengths disagree.
    #[error("invalid limits: {reason}")]
    InvalidLimits {
        /// What is wrong, naming the joint.
        reason: String,
    },
    /// Path and limits have different numbers of joints.
    #[error("path has {path} joints but limits have {limits}")]
    JointCount {
        /// Joints of the path.
        path: usize,
        /// Joints of the limits.
        limits: usize,
    },
    /// An option is out of range.
    #[error("invalid option {name}: {reason}")]
    InvalidOption {
        /// The option's name.
        name: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// The limits admit no motion along the path (e.g. a zero speed where it must move).
    #[error("no feasible time-scaling: {reason}")]
    Infeasible {
        /// What the solver or the check reported.
        reason: String,
    },
    /// clarabel failed or stopped without a solution.
    #[error("clarabel returned {status} on the {problem} problem")]
    Solver {
        /// Which problem: `time-optimal` or `slot-fitting`.
        problem: &'static str,
        /// The solver status.
        status: String,
    },
    /// The allotted time is shorter than the time-optimal duration.
    #[error(
        "allotted {allotted:.6} s is {short_by:.6} s shorter than the time-optimal {optimal:.6} s"
    )]
    AllotmentTooShort {
        /// The allotted time (s).
        allotted: f64,
        /// The time-optimal duration (s).
        optimal: f64,
        /// `optimal − allotted` (s).
        short_by: f64,
    },
}
