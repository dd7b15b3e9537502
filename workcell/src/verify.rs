//! Independent verification of a received plan before anything moves. The planner is not
//! trusted: every check is redone here from the workcell model and the arms' measured state.
//!
//! A plan (all [`ArmTrajectory`] parts with one plan id) is accepted when:
//! - every part is for this workcell and names the same set of arms, each an arm of it;
//! - each trajectory passes [`duet_robots::trajectory_check::check_trajectory`] against the
//!   arm's limits (joint names in order, finite samples, times strictly increasing at most
//!   0.05 s apart, positions, velocities and accelerations within limits), starts at
//!   `t ≥ 0`, and its speeds between samples (finite differences, and the interpolated
//!   speed at every instant of the collision clock below) are within the limits with
//!   [`SPEED_MARGIN`] (the executor clamps the feed-forward to the limit);
//! - each arm's first sample is where the arm is now (within the start tolerance);
//! - the motion is collision-free: every arm (those of the plan on their trajectories,
//!   interpolated as the executor interpolates them, the others holding where they are) is
//!   sampled on the plan's common clock every [`VerifyOptions::collision_step`] (5 ms by
//!   default), and at every instant each arm is free of self- and environment collision and
//!   every pair of arms is farther apart than [`VerifyOptions::arm_margin`] (by
//!   `duet_robots`' collision queries, each arm posed once per instant). The first collision
//!   rejects the whole plan with the arms, the time and their distance.

use std::collections::BTreeMap;
use std::fmt;

use duet_protocol::messages::ArmTrajectory;
use duet_protocol::{Trajectory, TrajectoryPoint};
use duet_robots::Workcell;
use duet_robots::trajectory_check::{TrajectoryLimits, check_trajectory};

use crate::cell::CellConfig;
use crate::sample::{end_time, position_rate, sample};

/// Velocities between samples may exceed the limit by this factor (interpolation slack).
pub const SPEED_MARGIN: f64 = 1.05;

/// Thresholds of the verification (defaults in [`VerifyOptions::default`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VerifyOptions {
    /// A trajectory must start within this of the arm's position (rad): 0.01.
    pub start_tolerance: f64,
    /// Step of the common clock the collision check samples (s): 0.005.
    pub collision_step: f64,
    /// Two arms closer than this are in collision (m): 0 (touching).
    pub arm_margin: f64,
}

impl Default for VerifyOptions {
    fn default() -> Self {
        VerifyOptions {
            start_tolerance: 0.01,
            collision_step: 0.005,
            arm_margin: 0.0,
        }
    }
}

/// Why a plan was refused (nothing moved).
#[derive(Debug, Clone, PartialEq)]
pub struct Rejection {
    /// Plan id.
    pub plan: String,
    /// The arm concerned, when one is (a collision between two arms names both in
    /// `reason`).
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
/// positions (`current` by arm, every arm of the workcell).
pub fn verify_plan(
    cell: &CellConfig,
    plan: &str,
    parts: &BTreeMap<String, ArmTrajectory>,
    current: &BTreeMap<String, Vec<f64>>,
    opts: &VerifyOptions,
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
    let model = cell.model();
    for arm in &arms {
        let Some((_, robot)) = model.arm(arm) else {
            return Err(reject(
                Some(arm),
                format!("is not an arm of workcell `{}`", cell.name),
            ));
        };
        let Some(part) = parts.get(arm) else {
            return Err(reject(Some(arm), "trajectory missing".into()));
        };
        let arm_reject = |reason: String| reject(Some(arm), reason);
        let traj = &part.trajectory;
        let limits = TrajectoryLimits::of_arm(robot);
        check_trajectory(traj, &limits).map_err(|e| arm_reject(e.to_string()))?;
        if let Some(p) = traj.points.first().filter(|p| p.t < 0.0) {
            return Err(arm_reject(format!(
                "sample 0 at t={} before the start",
                p.t
            )));
        }
        check_speeds_between_samples(&traj.points, &limits).map_err(arm_reject)?;
        let Some(now) = current.get(arm) else {
            return Err(arm_reject("current joint state unknown".into()));
        };
        let start = &traj.points[0].q;
        for (j, name) in limits.names.iter().enumerate() {
            let at = now.get(j).copied().unwrap_or(f64::NAN);
            // NaN (an unknown position) fails too
            let close = (start[j] - at).abs() <= opts.start_tolerance;
            if !close {
                return Err(arm_reject(format!(
                    "starts with joint `{name}` at {:.4} rad but the arm is at {at:.4} (tolerance {})",
                    start[j], opts.start_tolerance
                )));
            }
        }
    }
    let moving: BTreeMap<&str, &Trajectory> = parts
        .iter()
        .map(|(a, p)| (a.as_str(), &p.trajectory))
        .collect();
    check_collisions(model, &moving, current, opts).map_err(|reason| reject(None, reason))
}

fn check_speeds_between_samples(
    points: &[TrajectoryPoint],
    limits: &TrajectoryLimits,
) -> Result<(), String> {
    for (i, w) in points.windows(2).enumerate() {
        let dt = w[1].t - w[0].t;
        for (j, name) in limits.names.iter().enumerate() {
            let v = (w[1].q[j] - w[0].q[j]) / dt;
            if v.abs() > limits.vmax[j] * SPEED_MARGIN {
                return Err(format!(
                    "samples {i} to {} (t={:.3}): joint `{name}` moves at {v:.4} rad/s, limit {:.4}",
                    i + 1,
                    w[1].t,
                    limits.vmax[j]
                ));
            }
        }
    }
    Ok(())
}

/// Samples every arm of the workcell on the common clock (see the module docs). `moving`
/// are the plan's trajectories by arm (already checked: non-empty, right length); every
/// other arm holds at `current`.
pub fn check_collisions(
    model: &Workcell,
    moving: &BTreeMap<&str, &Trajectory>,
    current: &BTreeMap<String, Vec<f64>>,
    opts: &VerifyOptions,
) -> Result<(), String> {
    let end = moving.values().map(|t| end_time(t)).fold(0.0, f64::max);
    let step = if opts.collision_step > 0.0 {
        opts.collision_step
    } else {
        VerifyOptions::default().collision_step
    };
    let n = (end / step).ceil() as usize;
    let names: Vec<&str> = model.arms().iter().map(|a| a.name()).collect();
    let mut held: Vec<Option<Vec<f64>>> = Vec::with_capacity(names.len());
    for name in &names {
        if moving.contains_key(name) {
            held.push(None);
        } else {
            let q = current
                .get(*name)
                .ok_or_else(|| format!("arm `{name}`: current joint state unknown"))?;
            if q.len() != model.arms()[held.len()].dof() {
                return Err(format!(
                    "arm `{name}`: {} joint values measured for {} joints",
                    q.len(),
                    model.arms()[held.len()].dof()
                ));
            }
            held.push(Some(q.clone()));
        }
    }
    let v_max: Vec<Vec<f64>> = model
        .arms()
        .iter()
        .map(|a| a.limits().iter().map(|l| l.velocity).collect())
        .collect();
    // two arms closer than the margin clash: half of it on every body of each
    let half_margins: Vec<Vec<f64>> = model
        .arms()
        .iter()
        .map(|a| vec![opts.arm_margin.max(0.0) / 2.0; a.bodies().len()])
        .collect();
    let mut qs: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    for k in 0..=n {
        let t = (k as f64 * step).min(end);
        for (i, name) in names.iter().enumerate() {
            qs[i] = match (&held[i], moving.get(name)) {
                (Some(q), _) => q.clone(),
                (None, Some(traj)) => {
                    let (q, _) = sample(traj, t);
                    let qd = position_rate(traj, t);
                    for (j, (v, m)) in qd.iter().zip(&v_max[i]).enumerate() {
                        if v.abs() > m * SPEED_MARGIN {
                            return Err(format!(
                                "arm `{name}`: joint {j} interpolated at {v:.4} rad/s at t={t:.3} s, limit {m:.4}"
                            ));
                        }
                    }
                    q
                }
                (None, None) => continue,
            };
        }
        // each arm posed once per instant; the broad phase of `clashes_with` keeps the
        // pair check cheap, the distance is computed only for the message
        let posed: Vec<_> = model
            .arms()
            .iter()
            .zip(&qs)
            .map(|(arm, q)| arm.posed(q))
            .collect();
        for (i, name) in names.iter().enumerate() {
            if posed[i].self_clash(model.arms()[i].self_collision_pairs()) {
                return Err(format!("arm `{name}` collides with itself at t={t:.3} s"));
            }
            if model.posed_hits_environment(&posed[i]) {
                return Err(format!(
                    "arm `{name}` collides with the workcell at t={t:.3} s"
                ));
            }
        }
        for a in 0..names.len() {
            for b in a + 1..names.len() {
                if posed[a].clashes_with(&half_margins[a], &posed[b], &half_margins[b]) {
                    let d = posed[a].distance_to(&posed[b]);
                    return Err(format!(
                        "arms `{}` and `{}` collide at t={t:.3} s (distance {d:.4} m, margin {} m)",
                        names[a], names[b], opts.arm_margin
                    ));
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use duet_protocol::TrajectoryPoint;

    use super::*;
    use crate::cell::parse_cell;

    const URDF: &str = r#"<robot name="one" version="1.2">
  <link name="base"/><link name="l1"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1.0" acceleration="50"/></joint>
</robot>"#;

    const CELL: &str = r#"
name = "cell-v"
world_frame = "world"
[[arms]]
name = "a"
urdf = "one.urdf"
world_from_base = { p = [0, 0, 0] }
home = [0.0]
tool = { name = "gun", flange_from_tcp = { p = [0, 0, 0.1] }, capabilities = ["glue"] }
"#;

    fn part(points: Vec<TrajectoryPoint>) -> BTreeMap<String, ArmTrajectory> {
        let p = ArmTrajectory {
            plan: "p".into(),
            workcell: "cell-v".into(),
            arm: "a".into(),
            arms: vec!["a".into()],
            trajectory: Trajectory {
                joint_names: vec!["j1".into()],
                points,
            },
        };
        BTreeMap::from([("a".to_string(), p)])
    }

    fn pt(t: f64, q: f64, qd: f64) -> TrajectoryPoint {
        TrajectoryPoint {
            t,
            q: vec![q],
            qd: vec![qd],
            qdd: vec![],
        }
    }

    #[test]
    fn a_cubic_overshooting_the_speed_limit_between_in_limit_samples_is_rejected() {
        let cell = parse_cell(CELL, "cell-v.toml", &|_| Ok(URDF.as_bytes().to_vec())).unwrap();
        let current = BTreeMap::from([("a".to_string(), vec![0.0])]);
        let opts = VerifyOptions::default();
        // samples at 0.9 rad/s, mean speed 1.04 rad/s (limit 1.0, margin 5%): the cubic
        // between them peaks at 1.5·1.04 − 0.5·0.9 = 1.11 rad/s
        let h = 0.05;
        let fast = part(vec![pt(0.0, 0.0, 0.9), pt(h, 1.04 * h, 0.9)]);
        let e = verify_plan(&cell, "p", &fast, &current, &opts).unwrap_err();
        assert!(e.reason.contains("interpolated"), "{e}");
        // the same displacement with end speeds that keep the cubic within the margin
        let ok = part(vec![pt(0.0, 0.0, 0.98), pt(h, 1.0 * h, 1.0)]);
        verify_plan(&cell, "p", &ok, &current, &opts).unwrap();
    }
}
