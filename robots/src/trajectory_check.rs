//! Checks a [`Trajectory`] against per-joint limits before it is executed or sent.
//!
//! The planner's time-scaling and the workcell's safety monitor both call
//! [`check_trajectory`], so a trajectory is judged by one definition everywhere:
//!
//! - at least one point, `joint_names` equal to the limits' names, every vector of the
//!   right length, every number finite;
//! - `t` strictly increasing and consecutive samples at most [`MAX_SAMPLE_SPACING`] apart;
//! - per joint: `lower ≤ q ≤ upper`, `|qd| ≤ vmax`, `|qdd| ≤ amax`, each with relative
//!   tolerance [`REL_TOL`] (position: `REL_TOL · max(1, |bound|)`). An empty `qdd`
//!   (allowed by the contract) skips the acceleration check for that point.
//!
//! Errors name the joint, the time and the limit that was broken.

use duet_protocol::Trajectory;

/// Relative tolerance applied to every limit.
pub const REL_TOL: f64 = 1e-6;

/// Largest allowed gap between consecutive samples (s).
pub const MAX_SAMPLE_SPACING: f64 = 0.05;

/// Absolute slack on the spacing check, for rounding in `t`.
const SPACING_SLACK: f64 = 1e-9;

/// Per-joint limits of one arm, in the order of its joints (rad, rad/s, rad/s²).
#[derive(Debug, Clone, PartialEq)]
pub struct JointLimits {
    /// Joint names, in order.
    pub names: Vec<String>,
    /// Lower position limits (rad).
    pub lower: Vec<f64>,
    /// Upper position limits (rad).
    pub upper: Vec<f64>,
    /// Symmetric velocity limits (rad/s), positive.
    pub vmax: Vec<f64>,
    /// Symmetric acceleration limits (rad/s²), positive.
    pub amax: Vec<f64>,
}

/// Why a trajectory (or the limits it was checked against) was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TrajectoryError {
    /// The limits themselves are inconsistent.
    #[error("joint limits invalid: {reason}")]
    InvalidLimits {
        /// What is wrong.
        reason: String,
    },
    /// The trajectory has no points.
    #[error("trajectory has no points")]
    Empty,
    /// `joint_names` differs from the limits' names.
    #[error("trajectory joints {found:?} differ from the limits' joints {expected:?}")]
    JointNames {
        /// Names of the limits.
        expected: Vec<String>,
        /// Names in the trajectory.
        found: Vec<String>,
    },
    /// A vector of a point has the wrong length.
    #[error("point {index} (t = {time} s): {field} has {found} values, expected {expected}")]
    Dimension {
        /// Index of the point.
        index: usize,
        /// Its time (s).
        time: f64,
        /// `q`, `qd` or `qdd`.
        field: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        found: usize,
    },
    /// A number is NaN or infinite.
    #[error("point {index} (t = {time} s): {field} of joint {joint} is not finite")]
    NotFinite {
        /// Index of the point.
        index: usize,
        /// Its time (s), possibly not finite itself.
        time: f64,
        /// `t`, `q`, `qd` or `qdd`.
        field: &'static str,
        /// Joint name (empty for `t`).
        joint: String,
    },
    /// `t` does not strictly increase.
    #[error("point {index}: t = {time} s does not follow t = {previous} s")]
    TimeNotIncreasing {
        /// Index of the point.
        index: usize,
        /// Its time (s).
        time: f64,
        /// Time of the point before (s).
        previous: f64,
    },
    /// Two samples are too far apart.
    #[error("gap of {gap} s before t = {time} s exceeds the {max} s sample spacing")]
    SpacingTooLarge {
        /// Time of the later sample (s).
        time: f64,
        /// The gap (s).
        gap: f64,
        /// The allowed spacing (s).
        max: f64,
    },
    /// A position is outside `[lower, upper]`.
    #[error("joint {joint} at t = {time} s: position {value} rad outside [{lower}, {upper}]")]
    Position {
        /// Joint name.
        joint: String,
        /// Time (s).
        time: f64,
        /// The position (rad).
        value: f64,
        /// Lower limit (rad).
        lower: f64,
        /// Upper limit (rad).
        upper: f64,
    },
    /// A velocity exceeds `vmax`.
    #[error("joint {joint} at t = {time} s: velocity {value} rad/s exceeds limit {limit} rad/s")]
    Velocity {
        /// Joint name.
        joint: String,
        /// Time (s).
        time: f64,
        /// The velocity (rad/s).
        value: f64,
        /// The limit (rad/s).
        limit: f64,
    },
    /// An acceleration exceeds `amax`.
    #[error(
        "joint {joint} at t = {time} s: acceleration {value} rad/s² exceeds limit {limit} rad/s²"
    )]
    Acceleration {
        /// Joint name.
        joint: String,
        /// Time (s).
        time: f64,
        /// The acceleration (rad/s²).
        value: f64,
        /// The limit (rad/s²).
        limit: f64,
    },
}

impl JointLimits {
    /// Number of joints.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// True when there are no joints.
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// Checks lengths agree, bounds are ordered and speed/acceleration limits positive.
    pub fn validate(&self) -> Result<(), TrajectoryError> {
        let n = self.names.len();
        let lens = [
            self.lower.len(),
            self.upper.len(),
            self.vmax.len(),
            self.amax.len(),
        ];
        if lens.iter().any(|&l| l != n) {
            return Err(TrajectoryError::InvalidLimits {
                reason: format!("{n} names but lower/upper/vmax/amax lengths {lens:?}"),
            });
        }
        for j in 0..n {
            let name = &self.names[j];
            if self.lower[j].is_nan() || self.upper[j].is_nan() || self.lower[j] > self.upper[j] {
                return Err(TrajectoryError::InvalidLimits {
                    reason: format!(
                        "joint {name}: lower {} not ≤ upper {}",
                        self.lower[j], self.upper[j]
                    ),
                });
            }
            for (what, v) in [("vmax", self.vmax[j]), ("amax", self.amax[j])] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(TrajectoryError::InvalidLimits {
                        reason: format!("joint {name}: {what} = {v} is not a positive number"),
                    });
                }
            }
        }
        Ok(())
    }
}

/// Checks `trajectory` against `limits` (see the module docs for the rules).
pub fn check_trajectory(
    trajectory: &Trajectory,
    limits: &JointLimits,
) -> Result<(), TrajectoryError> {
    limits.validate()?;
    if trajectory.joint_names != limits.names {
        return Err(TrajectoryError::JointNames {
            expected: limits.names.clone(),
            found: trajectory.joint_names.clone(),
        });
    }
    if trajectory.points.is_empty() {
        return Err(TrajectoryError::Empty);
    }
    let n = limits.len();
    let mut previous: Option<f64> = None;
    for (index, p) in trajectory.points.iter().enumerate() {
        let time = p.t;
        if !time.is_finite() {
            return Err(TrajectoryError::NotFinite {
                index,
                time,
                field: "t",
                joint: String::new(),
            });
        }
        if let Some(prev) = previous {
            if time <= prev {
                return Err(TrajectoryError::TimeNotIncreasing {
                    index,
                    time,
                    previous: prev,
                });
            }
            if time - prev > MAX_SAMPLE_SPACING + SPACING_SLACK {
                return Err(TrajectoryError::SpacingTooLarge {
                    time,
                    gap: time - prev,
                    max: MAX_SAMPLE_SPACING,
                });
            }
        }
        previous = Some(time);
        check_lengths(index, time, p, n)?;
        for j in 0..n {
            let joint = || limits.names[j].clone();
            let finite = |field: &'static str, v: f64| {
                if v.is_finite() {
                    Ok(())
                } else {
                    Err(TrajectoryError::NotFinite {
                        index,
                        time,
                        field,
                        joint: joint(),
                    })
                }
            };
            finite("q", p.q[j])?;
            finite("qd", p.qd[j])?;
            let (lo, hi) = (limits.lower[j], limits.upper[j]);
            let q = p.q[j];
            if q < lo - REL_TOL * lo.abs().max(1.0) || q > hi + REL_TOL * hi.abs().max(1.0) {
                return Err(TrajectoryError::Position {
                    joint: joint(),
                    time,
                    value: q,
                    lower: lo,
                    upper: hi,
                });
            }
            if p.qd[j].abs() > limits.vmax[j] * (1.0 + REL_TOL) {
                return Err(TrajectoryError::Velocity {
                    joint: joint(),
                    time,
                    value: p.qd[j],
                    limit: limits.vmax[j],
                });
            }
            if let Some(&qdd) = p.qdd.get(j) {
                finite("qdd", qdd)?;
                if qdd.abs() > limits.amax[j] * (1.0 + REL_TOL) {
                    return Err(TrajectoryError::Acceleration {
                        joint: joint(),
                        time,
                        value: qdd,
                        limit: limits.amax[j],
                    });
                }
            }
        }
    }
    Ok(())
}

fn check_lengths(
    index: usize,
    time: f64,
    p: &duet_protocol::TrajectoryPoint,
    n: usize,
) -> Result<(), TrajectoryError> {
    let fields: [(&'static str, usize, bool); 3] = [
        ("q", p.q.len(), true),
        ("qd", p.qd.len(), true),
        ("qdd", p.qdd.len(), !p.qdd.is_empty()),
    ];
    for (field, found, checked) in fields {
        if checked && found != n {
            return Err(TrajectoryError::Dimension {
                index,
                time,
                field,
                expected: n,
                found,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use duet_protocol::TrajectoryPoint;

    fn limits() -> JointLimits {
        JointLimits {
            names: vec!["a1".into(), "a2".into()],
            lower: vec![-1.0, -2.0],
            upper: vec![1.0, 2.0],
            vmax: vec![1.0, 2.0],
            amax: vec![5.0, 5.0],
        }
    }

    fn point(t: f64, q: [f64; 2], qd: [f64; 2], qdd: [f64; 2]) -> TrajectoryPoint {
        TrajectoryPoint {
            t,
            q: q.to_vec(),
            qd: qd.to_vec(),
            qdd: qdd.to_vec(),
        }
    }

    fn traj(points: Vec<TrajectoryPoint>) -> Trajectory {
        Trajectory {
            joint_names: vec!["a1".into(), "a2".into()],
            points,
        }
    }

    #[test]
    fn accepts_a_valid_trajectory_and_limits_at_tolerance() {
        let t = traj(vec![
            point(0.0, [0.0, 0.0], [0.0, 0.0], [5.0, -5.0]),
            point(0.05, [1.0 + 5e-7, 0.0], [1.0 + 5e-7, -2.0], [0.0, 0.0]),
        ]);
        assert_eq!(check_trajectory(&t, &limits()), Ok(()));
    }

    #[test]
    fn velocity_violation_names_joint_time_and_limit() {
        let t = traj(vec![
            point(0.0, [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]),
            point(0.04, [0.0, 0.0], [0.0, 2.1], [0.0, 0.0]),
        ]);
        let err = check_trajectory(&t, &limits()).unwrap_err();
        assert_eq!(
            err,
            TrajectoryError::Velocity {
                joint: "a2".into(),
                time: 0.04,
                value: 2.1,
                limit: 2.0
            }
        );
        let msg = err.to_string();
        assert!(msg.contains("a2") && msg.contains("0.04") && msg.contains("limit 2"));
    }

    #[test]
    fn rejects_acceleration_position_spacing_order_and_nan() {
        let l = limits();
        let acc = traj(vec![point(0.0, [0.0, 0.0], [0.0, 0.0], [-5.01, 0.0])]);
        assert!(matches!(
            check_trajectory(&acc, &l),
            Err(TrajectoryError::Acceleration { ref joint, .. }) if joint == "a1"
        ));
        let pos = traj(vec![point(0.0, [0.0, 2.01], [0.0, 0.0], [0.0, 0.0])]);
        assert!(matches!(
            check_trajectory(&pos, &l),
            Err(TrajectoryError::Position { .. })
        ));
        let gap = traj(vec![
            point(0.0, [0.0; 2], [0.0; 2], [0.0; 2]),
            point(0.051, [0.0; 2], [0.0; 2], [0.0; 2]),
        ]);
        assert!(matches!(
            check_trajectory(&gap, &l),
            Err(TrajectoryError::SpacingTooLarge { .. })
        ));
        let order = traj(vec![
            point(0.01, [0.0; 2], [0.0; 2], [0.0; 2]),
            point(0.01, [0.0; 2], [0.0; 2], [0.0; 2]),
        ]);
        assert!(matches!(
            check_trajectory(&order, &l),
            Err(TrajectoryError::TimeNotIncreasing { index: 1, .. })
        ));
        let nan = traj(vec![point(0.0, [0.0, f64::NAN], [0.0; 2], [0.0; 2])]);
        assert!(matches!(
            check_trajectory(&nan, &l),
            Err(TrajectoryError::NotFinite { field: "q", .. })
        ));
    }

    #[test]
    fn rejects_shape_errors_and_bad_limits() {
        let l = limits();
        assert_eq!(
            check_trajectory(&traj(vec![]), &l),
            Err(TrajectoryError::Empty)
        );
        let mut short = traj(vec![point(0.0, [0.0; 2], [0.0; 2], [0.0; 2])]);
        short.points[0].qd.pop();
        assert!(matches!(
            check_trajectory(&short, &l),
            Err(TrajectoryError::Dimension { field: "qd", .. })
        ));
        let mut names = short.clone();
        names.joint_names = vec!["x".into(), "y".into()];
        assert!(matches!(
            check_trajectory(&names, &l),
            Err(TrajectoryError::JointNames { .. })
        ));
        let mut bad = l.clone();
        bad.amax[1] = 0.0;
        assert!(matches!(
            check_trajectory(&short, &bad),
            Err(TrajectoryError::InvalidLimits { .. })
        ));
        // An empty qdd is allowed and skips the acceleration check.
        let mut no_acc = traj(vec![point(0.0, [0.0; 2], [0.0; 2], [0.0; 2])]);
        no_acc.points[0].qdd.clear();
        assert_eq!(check_trajectory(&no_acc, &l), Ok(()));
    }
}
