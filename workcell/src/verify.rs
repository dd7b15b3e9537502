//! Independent verification of a received plan before anything moves. The planner is not
//! trusted: every check is redone here from the workcell file and the arms' measured state.
//!
//! A plan (all [`ArmTrajectory`] parts with one plan id) is accepted when:
//! - every part is for this workcell and names the same set of arms, each an arm of it;
//! - each trajectory uses the arm's joint names in order, has finite samples with strictly
//!   increasing times at most [`MAX_SAMPLE_GAP`] apart, starting at `t ≥ 0`;
//! - every position is inside the joint limits, every velocity (given, and between
//!   samples) inside the speed limit;
//! - each arm's first sample is where the arm is now (within the start tolerance).
//!
//! Collision checking of the motion is `duet_robots`' (pending; see the crate docs).

use std::collections::BTreeMap;
use std::fmt;

use duet_protocol::messages::ArmTrajectory;

use crate::cell::CellConfig;

/// Largest gap between samples (CONTRACTS §3), with rounding slack.
pub const MAX_SAMPLE_GAP: f64 = 0.05 + 1e-6;
/// Velocities between samples may exceed the limit by this factor (interpolation slack).
const FINITE_DIFFERENCE_MARGIN: f64 = 1.05;

/// Why a plan was refused (nothing moved).
#[derive(Debug, Clone, PartialEq)]
pub struct Rejection {
    /// Plan id.
    pub plan: String,
    /// The arm concerned, when one is.
    pub arm: Option<String>,
    /// What is wrong.
    pub reason: String,
}

impl fmt::Display for Rejection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.arm {
            Some(a) => write!(f, "plan `{}` arm `{a}`: {}", self.plan, self.reason),
            None => write!(f, "plan `{}`: {}", self.plan, self.reason),
        }
    }
}

/// Checks a complete plan (`parts` by arm) against the workcell and the arms' current
/// positions (`current` by arm). `start_tolerance` is in radians.
pub fn verify_plan(
    cell: &CellConfig,
    plan: &str,
    parts: &BTreeMap<String, ArmTrajectory>,
    current: &BTreeMap<String, Vec<f64>>,
    start_tolerance: f64,
) -> Result<(), Rejection> {
    let reject = |arm: Option<&str>, reason: String| Rejection {
        plan: plan.to_string(),
        arm: arm.map(str::to_string),
        reason,
    };
    let Some(first) = parts.values().next() else {
        return Err(reject(None, "no trajectory".into()));
    };
    let mut arms = first.arms.clone();
    arms.sort();
    arms.dedup();
    if arms.is_empty() {
        return Err(reject(None, "names no arm".into()));
    }
    for (arm, part) in parts {
        if part.workcell != cell.name {
            return Err(reject(
                Some(arm),
                format!(
                    "is for workcell `{}`, this is `{}`",
                    part.workcell, cell.name
                ),
            ));
        }
        let mut a = part.arms.clone();
        a.sort();
        a.dedup();
        if a != arms {
            return Err(reject(
                Some(arm),
                format!("names arms {a:?}, another part names {arms:?}"),
            ));
        }
    }
    for arm in &arms {
        let Some(cfg) = cell.arm(arm) else {
            return Err(reject(
                Some(arm),
                format!("is not an arm of workcell `{}`", cell.name),
            ));
        };
        let Some(part) = parts.get(arm) else {
            return Err(reject(Some(arm), "trajectory missing".into()));
        };
        let traj = &part.trajectory;
        let arm_reject = |reason: String| reject(Some(arm), reason);
        if traj.joint_names != cfg.joint_names {
            return Err(arm_reject(format!(
                "joint names {:?}, the arm has {:?}",
                traj.joint_names, cfg.joint_names
            )));
        }
        if traj.points.is_empty() {
            return Err(arm_reject("trajectory has no samples".into()));
        }
        let n = cfg.limits.len();
        let mut prev: Option<(f64, &[f64])> = None;
        for (i, p) in traj.points.iter().enumerate() {
            if p.q.len() != n || p.qd.len() != n {
                return Err(arm_reject(format!(
                    "sample {i}: {} positions and {} velocities for {n} joints",
                    p.q.len(),
                    p.qd.len()
                )));
            }
            if !p.t.is_finite() || p.q.iter().chain(&p.qd).any(|x| !x.is_finite()) {
                return Err(arm_reject(format!("sample {i}: not a finite number")));
            }
            if i == 0 && p.t < 0.0 {
                return Err(arm_reject(format!(
                    "sample 0 at t={} before the start",
                    p.t
                )));
            }
            for (j, l) in cfg.limits.iter().enumerate() {
                if p.q[j] < l.min || p.q[j] > l.max {
                    return Err(arm_reject(format!(
                        "sample {i} (t={:.3}): joint `{}` at {:.4} rad, outside [{:.4}, {:.4}]",
                        p.t, l.name, p.q[j], l.min, l.max
                    )));
                }
                if p.qd[j].abs() > l.v_max {
                    return Err(arm_reject(format!(
                        "sample {i} (t={:.3}): joint `{}` at {:.4} rad/s, limit {:.4}",
                        p.t, l.name, p.qd[j], l.v_max
                    )));
                }
            }
            if let Some((t0, q0)) = prev {
                let dt = p.t - t0;
                if dt <= 0.0 {
                    return Err(arm_reject(format!(
                        "sample {i}: time {} not after {t0}",
                        p.t
                    )));
                }
                if dt > MAX_SAMPLE_GAP {
                    return Err(arm_reject(format!(
                        "samples {} and {i} are {dt:.3} s apart (at most 0.05 s)",
                        i - 1
                    )));
                }
                for (j, l) in cfg.limits.iter().enumerate() {
                    let v = (p.q[j] - q0[j]) / dt;
                    if v.abs() > l.v_max * FINITE_DIFFERENCE_MARGIN {
                        return Err(arm_reject(format!(
                            "samples {} to {i} (t={:.3}): joint `{}` moves at {:.4} rad/s, limit {:.4}",
                            i - 1,
                            p.t,
                            l.name,
                            v,
                            l.v_max
                        )));
                    }
                }
            }
            prev = Some((p.t, &p.q));
        }
        let Some(now) = current.get(arm) else {
            return Err(arm_reject("current joint state unknown".into()));
        };
        let start = &traj.points[0].q;
        for (j, l) in cfg.limits.iter().enumerate() {
            let d = (start[j] - now.get(j).copied().unwrap_or(f64::NAN)).abs();
            // NaN (an unknown position) fails too
            let close = d <= start_tolerance;
            if !close {
                return Err(arm_reject(format!(
                    "starts with joint `{}` at {:.4} rad but the arm is at {:.4} (tolerance {start_tolerance})",
                    l.name,
                    start[j],
                    now.get(j).copied().unwrap_or(f64::NAN)
                )));
            }
        }
    }
    Ok(())
}
