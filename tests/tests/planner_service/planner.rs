//! A simple but real planner for the tests: every action on the first capable arm, in the
//! taught order, at its first candidate location; straight joint-space moves between IK
//! solutions, each time-scaled (time-optimal, clarabel) by `duet_planner::timescale`, with
//! dwells for the actions.

use super::*;
use duet_planner::timescale::{JointPath, Limits, Options, time_optimal};
use duet_robots::Workcell;

const DT: f64 = 0.05;

/// Every budget `sequential` was called with, in this test binary.
static BUDGETS: std::sync::Mutex<Vec<Budget>> = std::sync::Mutex::new(Vec::new());

pub fn budgets() -> Vec<Budget> {
    BUDGETS.lock().map(|b| b.clone()).unwrap_or_default()
}

fn dwell(q: &[f64], t0: f64, d: f64, out: &mut Vec<duet_protocol::TrajectoryPoint>) {
    let n = (d / DT).ceil().max(1.0) as usize;
    for i in 1..=n {
        out.push(duet_protocol::TrajectoryPoint {
            t: t0 + d * i as f64 / n as f64,
            q: q.to_vec(),
            qd: vec![0.0; q.len()],
            qdd: vec![0.0; q.len()],
        });
    }
}

pub fn sequential(
    problem: &Problem,
    cell: &Workcell,
    budget: &Budget,
    progress: &mut dyn FnMut(f64, f64),
) -> Result<Plan, String> {
    if let Ok(mut b) = BUDGETS.lock() {
        b.push(*budget);
    }
    let kinds: Vec<&str> = problem
        .ovcs
        .iter()
        .flat_map(|o| o.actions.iter().map(|a| a.kind.as_str()))
        .collect();
    let arm = cell
        .arms()
        .iter()
        .find(|a| {
            kinds
                .iter()
                .all(|k| a.tool().capabilities.iter().any(|c| c == k))
        })
        .ok_or("no arm can do every action")?;
    let limits = Limits::new(
        arm.joint_names(),
        arm.limits().iter().map(|l| l.velocity).collect(),
        arm.limits().iter().map(|l| l.acceleration).collect(),
    )
    .map_err(|e| e.to_string())?;
    let mut q = arm.home().to_vec();
    let mut points = vec![duet_protocol::TrajectoryPoint {
        t: 0.0,
        q: q.clone(),
        qd: vec![0.0; q.len()],
        qdd: vec![0.0; q.len()],
    }];
    let mut t = 0.0;
    let mut schedule = Vec::new();
    let mut grounded = BTreeMap::new();
    let mut work = 0.0;
    let go = |to: &[f64],
              t: &mut f64,
              points: &mut Vec<duet_protocol::TrajectoryPoint>,
              from: &[f64]|
     -> Result<(), String> {
        if from.iter().zip(to).all(|(a, b)| (a - b).abs() < 1e-9) {
            return Ok(());
        }
        let path =
            JointPath::new(vec![from.to_vec(), to.to_vec()], 0.01).map_err(|e| e.to_string())?;
        let s = time_optimal(&path, &limits, &Options::default()).map_err(|e| e.to_string())?;
        let tr = s.trajectory(*t, DT).map_err(|e| e.to_string())?;
        points.extend(tr.points.into_iter().skip(1));
        *t += s.duration();
        Ok(())
    };
    for o in &problem.ovcs {
        for (i, a) in o.actions.iter().enumerate() {
            let loc = a
                .locations
                .first()
                .ok_or_else(|| format!("{}: no location", o.name))?;
            let world_from_tcp = cell
                .ground_location(problem, loc)
                .map_err(|e| e.to_string())?;
            grounded.insert(
                loc.clone(),
                duet_robots::pose_from_isometry(&world_from_tcp),
            );
            let sol = arm.ik(&world_from_tcp, &q);
            let target = sol
                .first()
                .ok_or_else(|| format!("{loc} is out of reach of {}", arm.name()))?
                .clone();
            go(&target, &mut t, &mut points, &q)?;
            q = target;
            let d = a.duration.map_or(2.0, |d| d[0]);
            let start = t;
            dwell(&q, t, d, &mut points);
            t += d;
            work += d;
            schedule.push(ScheduledAction {
                ovc: o.name.clone(),
                action: i,
                kind: a.kind.clone(),
                arm: arm.name().into(),
                location: loc.clone(),
                start,
                end: t,
            });
        }
    }
    let home = arm.home().to_vec();
    go(&home, &mut t, &mut points, &q)?;
    let lower_bound = work / cell.arms().len() as f64;
    progress(t, lower_bound);
    let mut trajectories = BTreeMap::new();
    trajectories.insert(
        arm.name().to_string(),
        Trajectory {
            joint_names: arm.joint_names(),
            points,
        },
    );
    Ok(Plan {
        version: duet_protocol::plan::PLAN_VERSION,
        workcell: cell.name().into(),
        makespan: t,
        lower_bound,
        optimal: false,
        grounded_locations: grounded,
        schedule,
        trajectories,
        strategy: "sequential (test)".into(),
        solve_time: 0.0,
    })
}
