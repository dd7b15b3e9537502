//! [`Limited`]: the safety wrapper around any [`ArmDriver`] (after openrr's joint position
//! and velocity limiters). Every command is checked before it reaches the driver:
//!
//! - wrong length or a non-finite number: refused;
//! - a position outside `[min, max]`: refused ([`DriverError::PositionLimit`]);
//! - a feed-forward velocity beyond `v_max`: refused ([`DriverError::VelocityLimit`]);
//! - a jump from the previous set-point faster than `v_max` allows: the set-point is moved
//!   only `v_max · dt` towards the target (the arm lags; the agent's tracking check sees it).
//!
//! Measured states are checked too: a joint moving faster than `v_max` (with
//! [`MEASURED_VELOCITY_MARGIN`]) or beyond its limits (with [`MEASURED_POSITION_MARGIN`]) is
//! reported as an error, and the agent stops every arm.

use std::time::Instant;

use crate::driver::{ArmDriver, ArmState, DriverError, JointCommand};

/// Measured velocities may exceed `v_max` by this factor before it is an error.
pub const MEASURED_VELOCITY_MARGIN: f64 = 1.1;
/// Measured positions may exceed the limits by this much (rad) before it is an error.
pub const MEASURED_POSITION_MARGIN: f64 = 0.01;
/// Commanded positions and velocities may exceed the limits by this much (rounding).
const COMMAND_EPS: f64 = 1e-6;

/// Limits of one joint.
#[derive(Debug, Clone, PartialEq)]
pub struct JointLimit {
    /// Joint name.
    pub name: String,
    /// Lower position limit (rad).
    pub min: f64,
    /// Upper position limit (rad).
    pub max: f64,
    /// Speed limit (rad/s).
    pub v_max: f64,
}

/// A driver behind position and velocity limits (see the module docs).
pub struct Limited<D> {
    inner: D,
    arm: String,
    limits: Vec<JointLimit>,
    last: Option<(Instant, Vec<f64>)>,
}

impl<D: ArmDriver> Limited<D> {
    /// Wraps `inner` (arm `arm`) with one limit per joint, in the driver's joint order.
    pub fn new(arm: &str, inner: D, limits: Vec<JointLimit>) -> Result<Self, DriverError> {
        if limits.len() != inner.joint_names().len() {
            return Err(DriverError::Dimension {
                arm: arm.to_string(),
                got: limits.len(),
                expected: inner.joint_names().len(),
            });
        }
        Ok(Limited {
            inner,
            arm: arm.to_string(),
            limits,
            last: None,
        })
    }

    /// The limits.
    pub fn limits(&self) -> &[JointLimit] {
        &self.limits
    }

    /// The wrapped driver.
    pub fn inner_mut(&mut self) -> &mut D {
        &mut self.inner
    }

    /// The set-point and every preview point must be in limits.
    fn check_command(&self, cmd: &JointCommand) -> Result<(), DriverError> {
        self.check_set_point(&cmd.q, &cmd.qd)?;
        let mut dt = 0.0;
        for p in &cmd.preview {
            if !p.dt.is_finite() || p.dt <= dt {
                return Err(DriverError::Preview {
                    arm: self.arm.clone(),
                    dt: p.dt,
                });
            }
            dt = p.dt;
            self.check_set_point(&p.q, &p.qd)?;
        }
        Ok(())
    }

    fn check_set_point(&self, q: &[f64], qd: &[f64]) -> Result<(), DriverError> {
        let n = self.limits.len();
        if q.len() != n || qd.len() != n {
            return Err(DriverError::Dimension {
                arm: self.arm.clone(),
                got: q.len().min(qd.len()),
                expected: n,
            });
        }
        for (j, l) in self.limits.iter().enumerate() {
            if !q[j].is_finite() || !qd[j].is_finite() {
                return Err(DriverError::NotFinite {
                    arm: self.arm.clone(),
                    joint: l.name.clone(),
                });
            }
            if q[j] < l.min - COMMAND_EPS || q[j] > l.max + COMMAND_EPS {
                return Err(DriverError::PositionLimit {
                    arm: self.arm.clone(),
                    joint: l.name.clone(),
                    q: q[j],
                    min: l.min,
                    max: l.max,
                });
            }
            if qd[j].abs() > l.v_max + COMMAND_EPS {
                return Err(DriverError::VelocityLimit {
                    arm: self.arm.clone(),
                    joint: l.name.clone(),
                    qd: qd[j],
                    max: l.v_max,
                });
            }
        }
        Ok(())
    }
}

impl<D: ArmDriver> ArmDriver for Limited<D> {
    fn joint_names(&self) -> &[String] {
        self.inner.joint_names()
    }

    fn state(&mut self) -> Result<ArmState, DriverError> {
        let s = self.inner.state()?;
        for (j, l) in self.limits.iter().enumerate() {
            let (q, qd) = (s.q.get(j).copied(), s.qd.get(j).copied());
            let (Some(q), Some(qd)) = (q, qd) else {
                return Err(DriverError::Dimension {
                    arm: self.arm.clone(),
                    got: s.q.len().min(s.qd.len()),
                    expected: self.limits.len(),
                });
            };
            if qd.abs() > l.v_max * MEASURED_VELOCITY_MARGIN {
                return Err(DriverError::VelocityLimit {
                    arm: self.arm.clone(),
                    joint: l.name.clone(),
                    qd,
                    max: l.v_max,
                });
            }
            if q < l.min - MEASURED_POSITION_MARGIN || q > l.max + MEASURED_POSITION_MARGIN {
                return Err(DriverError::PositionLimit {
                    arm: self.arm.clone(),
                    joint: l.name.clone(),
                    q,
                    min: l.min,
                    max: l.max,
                });
            }
        }
        Ok(s)
    }

    fn command(&mut self, cmd: &JointCommand) -> Result<(), DriverError> {
        self.check_command(cmd)?;
        let now = Instant::now();
        let mut limited = cmd.clone();
        if let Some((t, prev)) = &self.last {
            // the arm's time: a time-lapse simulation moves further per wall second
            let dt = now.duration_since(*t).as_secs_f64() * self.inner.clock_rate();
            for (j, l) in self.limits.iter().enumerate() {
                let max_step = l.v_max * dt;
                let step = limited.q[j] - prev[j];
                if step.abs() > max_step {
                    tracing::debug!(arm = %self.arm, joint = %l.name, step, max_step,
                        "set-point jump limited to the joint's speed");
                    limited.q[j] = prev[j] + step.signum() * max_step;
                    // the arm lags: a preview from where it should have been would jump
                    limited.preview.clear();
                }
            }
        }
        self.inner.command(&limited)?;
        self.last = Some((now, limited.q));
        Ok(())
    }

    fn stop(&mut self) -> Result<(), DriverError> {
        self.last = None;
        self.inner.stop()
    }

    fn clock_rate(&self) -> f64 {
        self.inner.clock_rate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::driver::{SimArm, SimControl};

    fn limited() -> (Limited<SimArm>, SimControl) {
        let (arm, ctl) = SimArm::new("left", vec!["j1".into()], vec![0.0], vec![2.0]);
        let limits = vec![JointLimit {
            name: "j1".into(),
            min: -1.0,
            max: 1.0,
            v_max: 1.0,
        }];
        (Limited::new("left", arm, limits).unwrap(), ctl)
    }

    #[test]
    fn out_of_limit_commands_never_reach_the_driver() {
        let (mut l, ctl) = limited();
        let e = l
            .command(&JointCommand {
                q: vec![1.5],
                qd: vec![0.0],
                preview: Vec::new(),
            })
            .unwrap_err();
        assert!(
            matches!(e, DriverError::PositionLimit { ref joint, .. } if joint == "j1"),
            "{e}"
        );
        let e = l
            .command(&JointCommand {
                q: vec![0.0],
                qd: vec![1.5],
                preview: Vec::new(),
            })
            .unwrap_err();
        assert!(matches!(e, DriverError::VelocityLimit { .. }), "{e}");
        let e = l
            .command(&JointCommand {
                q: vec![f64::NAN],
                qd: vec![0.0],
                preview: Vec::new(),
            })
            .unwrap_err();
        assert!(matches!(e, DriverError::NotFinite { .. }), "{e}");
        // a preview point out of limits, or not after the one before, is refused too
        let point = |dt: f64, q: f64| crate::driver::PreviewPoint {
            dt,
            q: vec![q],
            qd: vec![0.0],
        };
        let e = l
            .command(&JointCommand {
                q: vec![0.0],
                qd: vec![0.0],
                preview: vec![point(0.1, 0.5), point(0.2, 1.2)],
            })
            .unwrap_err();
        assert!(matches!(e, DriverError::PositionLimit { .. }), "{e}");
        let e = l
            .command(&JointCommand {
                q: vec![0.0],
                qd: vec![0.0],
                preview: vec![point(0.1, 0.5), point(0.1, 0.6)],
            })
            .unwrap_err();
        assert!(e.to_string().contains("dt=0.1"), "{e}");
        assert_eq!(ctl.commands(), 0);
    }

    #[test]
    fn a_jump_is_limited_to_the_speed_limit() {
        let (mut l, ctl) = limited();
        l.command(&JointCommand {
            q: vec![0.0],
            qd: vec![0.0],
            preview: Vec::new(),
        })
        .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(10));
        l.command(&JointCommand {
            q: vec![0.9],
            qd: vec![0.0],
            preview: Vec::new(),
        })
        .unwrap();
        assert_eq!(ctl.commands(), 2);
        let (_, last) = l.last.clone().unwrap();
        assert!(last[0] < 0.1, "set-point moved {} rad in ~10 ms", last[0]);
    }

    #[test]
    fn wrong_limit_count_is_refused() {
        let (arm, _) = SimArm::new("left", vec!["j1".into()], vec![0.0], vec![2.0]);
        assert!(Limited::new("left", arm, vec![]).is_err());
    }
}
