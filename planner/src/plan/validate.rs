//! The independent plan validator: re-derives everything a plan promises from the plan,
//! the problem and the workcell alone (no roadmap, no solver state).
//!
//! Checks, in order: every OVC's actions scheduled once, in order, on one allowed arm, at
//! one of their locations, no shorter than their minimum duration, without overlap on an
//! arm; storage slots used at most once; every `starts_after_end` with its `max_gap`;
//! per arm a trajectory from 0 to the makespan starting and ending at home, within the
//! URDF position/speed/acceleration limits (`check_trajectory`); the tool at each action's
//! grounded pose (FK within [`ValidateOptions::position_tol`] and `angle_tol`) at its start
//! (and end, except for a `line`, which ends at its second location); and no collision
//! between the arms at every [`ValidateOptions::collision_step`] (linear interpolation
//! between samples).

use std::collections::{BTreeMap, BTreeSet};

use duet_protocol::{Plan, Problem, Trajectory};
use duet_robots::trajectory_check::{TrajectoryLimits, check_trajectory};
use duet_robots::{Workcell, isometry_from_pose};

use super::PlanError;
use crate::staams::default_duration;

/// Validator tolerances.
#[derive(Debug, Clone, Copy)]
pub struct ValidateOptions {
    /// Position tolerance of the tool at an action (m).
    pub position_tol: f64,
    /// Orientation tolerance (rad).
    pub angle_tol: f64,
    /// Time step of the collision check (s).
    pub collision_step: f64,
    /// Time tolerance of the schedule checks (s).
    pub time_tol: f64,
}

impl Default for ValidateOptions {
    /// 1 mm, 0.01 rad, 10 ms, 1 µs.
    fn default() -> Self {
        ValidateOptions {
            position_tol: 1e-3,
            angle_tol: 0.01,
            collision_step: 0.01,
            time_tol: 1e-6,
        }
    }
}

/// [`validate_plan_with`] at the default tolerances.
pub fn validate_plan(plan: &Plan, problem: &Problem, cell: &Workcell) -> Result<(), PlanError> {
    validate_plan_with(plan, problem, cell, &ValidateOptions::default())
}

fn bad(what: impl Into<String>, time: f64, reason: impl Into<String>) -> PlanError {
    PlanError::Invalid {
        what: what.into(),
        time,
        reason: reason.into(),
    }
}

/// The configuration of a trajectory at `t` (linear between samples, clamped).
pub fn config_at(tr: &Trajectory, t: f64) -> Vec<f64> {
    let p = &tr.points;
    let k = p.partition_point(|x| x.t <= t);
    if k == 0 {
        return p.first().map(|x| x.q.clone()).unwrap_or_default();
    }
    if k >= p.len() {
        return p.last().map(|x| x.q.clone()).unwrap_or_default();
    }
    let (a, b) = (&p[k - 1], &p[k]);
    let w = if b.t > a.t {
        (t - a.t) / (b.t - a.t)
    } else {
        0.0
    };
    a.q.iter().zip(&b.q).map(|(x, y)| x + w * (y - x)).collect()
}

/// Validates `plan` against `problem` on `cell` (see the module docs).
pub fn validate_plan_with(
    plan: &Plan,
    problem: &Problem,
    cell: &Workcell,
    o: &ValidateOptions,
) -> Result<(), PlanError> {
    let tol = o.time_tol;
    let arm_index: BTreeMap<&str, usize> = cell
        .arms()
        .iter()
        .enumerate()
        .map(|(i, a)| (a.name(), i))
        .collect();
    // Schedule: every action once, in order, on one allowed arm.
    let mut span: BTreeMap<&str, (f64, f64)> = BTreeMap::new();
    let mut used = BTreeSet::new();
    for ovc in &problem.ovcs {
        let mut entries: Vec<_> = plan.schedule.iter().filter(|s| s.ovc == ovc.name).collect();
        entries.sort_by_key(|s| s.action);
        let what = format!("ovc `{}`", ovc.name);
        if entries.len() != ovc.actions.len()
            || entries.iter().enumerate().any(|(k, s)| s.action != k)
        {
            return Err(bad(
                &what,
                0.0,
                format!(
                    "{} of {} actions scheduled",
                    entries.len(),
                    ovc.actions.len()
                ),
            ));
        }
        let arm = &entries[0].arm;
        if ovc.arms.as_ref().is_some_and(|a| !a.contains(arm))
            || !arm_index.contains_key(arm.as_str())
        {
            return Err(bad(
                &what,
                entries[0].start,
                format!("arm `{arm}` not allowed"),
            ));
        }
        let mut prev_end = f64::NEG_INFINITY;
        for (s, act) in entries.iter().zip(&ovc.actions) {
            let w = format!("{what} action {}", s.action);
            if &s.arm != arm {
                return Err(bad(w, s.start, "actions of one OVC on two arms"));
            }
            if !act.locations.contains(&s.location) {
                return Err(bad(
                    w,
                    s.start,
                    format!("location `{}` not among its candidates", s.location),
                ));
            }
            let min = act.duration.unwrap_or_else(|| default_duration(&act.kind))[0];
            if s.end - s.start < min - tol || s.start < prev_end - tol {
                return Err(bad(w, s.start, "shorter than its minimum or out of order"));
            }
            prev_end = s.end;
            if let Some((st, _)) = problem
                .storages
                .iter()
                .find(|(_, d)| d.locations.contains(&s.location))
            {
                if !used.insert(s.location.as_str()) {
                    return Err(bad(
                        w,
                        s.start,
                        format!("slot `{}` of storage `{st}` used twice", s.location),
                    ));
                }
            }
        }
        span.insert(ovc.name.as_str(), (entries[0].start, prev_end));
    }
    // No overlap on an arm (an OVC's actions run back to back).
    let mut by_arm: BTreeMap<&str, Vec<(f64, f64, &str)>> = BTreeMap::new();
    for (name, &(s, e)) in &span {
        if let Some(x) = plan.schedule.iter().find(|x| x.ovc == *name) {
            by_arm.entry(x.arm.as_str()).or_default().push((s, e, name));
        }
    }
    for (arm, v) in &mut by_arm {
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
        for w in v.windows(2) {
            if w[1].0 < w[0].1 - tol {
                return Err(bad(
                    format!("arm `{arm}`"),
                    w[1].0,
                    format!("`{}` overlaps `{}`", w[1].2, w[0].2),
                ));
            }
        }
    }
    // Constraints.
    fn members<'a>(problem: &'a Problem, n: &'a str) -> Vec<&'a str> {
        match problem.groups.get(n) {
            Some(g) => g.iter().map(|s| s.as_str()).collect(),
            None => vec![n],
        }
    }
    for c in &problem.constraints {
        let what = format!("constraint `{}` -> `{}`", c.first, c.then);
        let get = |n: &str| {
            span.get(n)
                .copied()
                .ok_or_else(|| bad(&what, 0.0, format!("`{n}` not scheduled")))
        };
        let mut first_end = f64::NEG_INFINITY;
        for n in members(problem, &c.first) {
            first_end = first_end.max(get(n)?.1);
        }
        let mut then_start = f64::INFINITY;
        for n in members(problem, &c.then) {
            then_start = then_start.min(get(n)?.0);
        }
        if then_start < first_end - tol {
            return Err(bad(
                &what,
                then_start,
                format!("starts before {first_end:.3} s"),
            ));
        }
        if let Some(g) = c.max_gap
            && then_start - first_end > g + tol
        {
            return Err(bad(
                &what,
                then_start,
                format!("gap {:.3} s > max_gap {g} s", then_start - first_end),
            ));
        }
    }
    // Trajectories.
    let mut trs = Vec::new();
    for (i, arm) in cell.arms().iter().enumerate() {
        let what = format!("arm `{}`", arm.name());
        let tr = plan
            .trajectories
            .get(arm.name())
            .ok_or_else(|| bad(&what, 0.0, "no trajectory"))?;
        check_trajectory(tr, &TrajectoryLimits::of_arm(arm))
            .map_err(|e| bad(&what, 0.0, e.to_string()))?;
        let (first, last) = match (tr.points.first(), tr.points.last()) {
            (Some(f), Some(l)) => (f, l),
            _ => return Err(bad(&what, 0.0, "empty trajectory")),
        };
        if first.t.abs() > tol || last.t < plan.makespan - tol {
            return Err(bad(
                &what,
                last.t,
                format!(
                    "covers [{:.3}, {:.3}] s, not [0, makespan {:.3}]",
                    first.t, last.t, plan.makespan
                ),
            ));
        }
        for (p, when) in [(first, "start"), (last, "end")] {
            let d =
                p.q.iter()
                    .zip(arm.home())
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
            if d > 1e-6 {
                return Err(bad(
                    &what,
                    p.t,
                    format!("does not {when} at home (off by {d:.2e} rad)"),
                ));
            }
        }
        trs.push((i, tr));
    }
    // The tool at each action's pose.
    for s in &plan.schedule {
        let Some(&i) = arm_index.get(s.arm.as_str()) else {
            continue;
        };
        let what = format!("ovc `{}` action {} at `{}`", s.ovc, s.action, s.location);
        let goal = plan
            .grounded_locations
            .get(&s.location)
            .ok_or_else(|| bad(&what, s.start, "location not grounded"))?;
        let goal = isometry_from_pose(goal);
        let is_line = problem
            .ovcs
            .iter()
            .find(|x| x.name == s.ovc)
            .and_then(|x| x.actions.get(s.action))
            .is_some_and(|a| a.object == "line");
        let times: &[f64] = if is_line {
            &[s.start]
        } else {
            &[s.start, s.end]
        };
        let tr = trs
            .iter()
            .find(|(j, _)| *j == i)
            .map(|(_, t)| *t)
            .ok_or_else(|| bad(&what, s.start, "no trajectory"))?;
        for &t in times {
            let tcp = cell.arms()[i].fk(&config_at(tr, t));
            let dp = (tcp.translation.vector - goal.translation.vector).norm();
            let da = tcp.rotation.angle_to(&goal.rotation);
            if dp > o.position_tol || da > o.angle_tol {
                return Err(bad(
                    &what,
                    t,
                    format!("tool {:.1} mm / {da:.4} rad from the location", dp * 1e3),
                ));
            }
        }
    }
    // Arm-versus-arm collision at a fine step.
    if let [(a, ta), (b, tb)] = trs.as_slice() {
        let n = (plan.makespan / o.collision_step).ceil() as usize;
        for k in 0..=n {
            let t = (k as f64 * o.collision_step).min(plan.makespan);
            if cell.arms_collide(*a, &config_at(ta, t), *b, &config_at(tb, t)) {
                return Err(bad("arms", t, "the two arms collide"));
            }
        }
    }
    Ok(())
}
