//! Per-arm trajectories of a schedule: travels time-scaled and fitted to their slots,
//! dwells held still, sampled at most `dt` apart.

use std::collections::BTreeMap;

use duet_protocol::{Trajectory, TrajectoryPoint};
use duet_robots::{Arm, Workcell};

use super::{PlanError, PlanOptions};
use crate::staams::{CellGrounding, Occupancy, Schedule, StationId};
use crate::timescale::{
    JointPath, Limits, Options, Scaling, fit_to_duration, time_optimal, time_optimal_reachability,
};

/// The time-scaling limits of an arm: its URDF velocity and acceleration limits, joint names
/// in order (the same numbers `TrajectoryLimits::of_arm` checks against).
pub fn arm_limits(arm: &Arm) -> Limits {
    let l = arm.limits();
    Limits {
        joint_names: arm.joint_names(),
        vmax: l.iter().map(|j| j.velocity).collect(),
        amax: l.iter().map(|j| j.acceleration).collect(),
    }
}

/// The configurations of the roadmap path of arm `a` from station `from` to station `to`
/// (the same Dijkstra path the travel time and the clash table use).
pub fn travel_path(g: &CellGrounding, a: usize, from: StationId, to: StationId) -> Vec<Vec<f64>> {
    travel_path_ids(g, a, from, to).1
}

/// [`travel_path`] with the roadmap vertex of each configuration.
pub(crate) fn travel_path_ids(
    g: &CellGrounding,
    a: usize,
    from: StationId,
    to: StationId,
) -> (Vec<usize>, Vec<Vec<f64>>) {
    let rm = &g.roadmaps.roadmaps[a];
    let (u, v) = (g.station_vertex[a][from], g.station_vertex[a][to]);
    let ids = match rm.shortest_path(u, v) {
        Some(p) => p.vertices,
        None => vec![u, v],
    };
    let mut kept = Vec::new();
    let mut out: Vec<Vec<f64>> = Vec::new();
    for i in ids {
        let q = &rm.vertices[i];
        // Repeated configurations would make zero-length spans.
        if out
            .last()
            .is_none_or(|l| l.iter().zip(q).any(|(a, b)| (a - b).abs() > 1e-9))
        {
            out.push(q.clone());
            kept.push(i);
        }
    }
    (kept, out)
}

/// The trajectory of an unsplit travel in its slot: the time-optimal scaling slowed
/// uniformly when the slot is at most [`PlanOptions::stretch_fit`] longer (or the fit is
/// not exact), else the smoothest fit (clarabel can stall on long blended paths: the
/// caller falls back to the reachability solver's scaling, then holds still).
fn fit_travel(
    path: &JointPath,
    limits: &Limits,
    slot: f64,
    opts: &PlanOptions,
    options: &Options,
) -> Result<Scaling, crate::timescale::TimescaleError> {
    let optimal = time_optimal(path, limits, options)?;
    if slot <= optimal.duration() * (1.0 + opts.stretch_fit) {
        let mut s = optimal;
        if opts.fit == crate::timescale::FitMode::Exact {
            s.stretch_to(slot);
        }
        Ok(s)
    } else {
        fit_to_duration(path, limits, slot, opts.fit, options)
    }
}

fn push(points: &mut Vec<TrajectoryPoint>, p: TrajectoryPoint) {
    if points.last().is_none_or(|l| p.t > l.t + 1e-9) {
        points.push(p);
    }
}

fn hold(points: &mut Vec<TrajectoryPoint>, q: &[f64], start: f64, end: f64, dt: f64) {
    let n = ((end - start) / dt).ceil().max(1.0) as usize;
    for i in 0..=n {
        let t = if i == n {
            end
        } else {
            start + (end - start) * i as f64 / n as f64
        };
        push(
            points,
            TrajectoryPoint {
                t,
                q: q.to_vec(),
                qd: vec![0.0; q.len()],
                qdd: vec![0.0; q.len()],
            },
        );
    }
}

/// Every arm's trajectory over `[0, makespan]`, keyed by arm name. The arms are scaled in
/// parallel (one thread each): their travels are independent once the schedule is fixed.
pub fn trajectories(
    g: &CellGrounding,
    cell: &Workcell,
    schedule: &Schedule,
    opts: &PlanOptions,
) -> Result<BTreeMap<String, Trajectory>, PlanError> {
    let results: Vec<Result<Option<(String, Trajectory)>, PlanError>> =
        std::thread::scope(|scope| {
            let handles: Vec<_> = schedule
                .timelines
                .iter()
                .enumerate()
                .map(|(a, tl)| scope.spawn(move || arm_trajectory(g, cell, a, tl, opts)))
                .collect();
            handles
                .into_iter()
                .map(|h| {
                    h.join().unwrap_or_else(|_| {
                        Err(PlanError::Timescale {
                            arm: String::new(),
                            what: "trajectory thread".into(),
                            reason: "panicked".into(),
                        })
                    })
                })
                .collect()
        });
    let mut out = BTreeMap::new();
    for r in results {
        if let Some((name, traj)) = r? {
            out.insert(name, traj);
        }
    }
    Ok(out)
}

/// Arm `a`'s trajectory for its timeline `tl` (`None` when the cell has no such arm).
fn arm_trajectory(
    g: &CellGrounding,
    cell: &Workcell,
    a: usize,
    tl: &[crate::staams::Segment],
    opts: &PlanOptions,
) -> Result<Option<(String, Trajectory)>, PlanError> {
    let dt = opts.dt.clamp(1e-3, 0.05);
    let options = Options {
        grid_points: opts.grid_points,
    };
    let Some(arm) = cell.arms().get(a) else {
        return Ok(None);
    };
    let name = g.layout.arms[a].clone();
    let limits = arm_limits(arm);
    let rm = &g.roadmaps.roadmaps[a];
    let mut points = Vec::new();
    for seg in tl {
        match seg.occupancy {
            Occupancy::Dwell(s) => {
                let q = &rm.vertices[g.station_vertex[a][s]];
                hold(&mut points, q, seg.start, seg.end, dt);
            }
            Occupancy::Travel(f, t) => {
                let err = |e: crate::timescale::TimescaleError| PlanError::Timescale {
                    arm: name.clone(),
                    what: format!("travel {f} -> {t} at {:.3} s", seg.start),
                    reason: e.to_string(),
                };
                let path =
                    JointPath::new(travel_path(g, a, f, t), opts.corner_tolerance).map_err(err)?;
                let slot = seg.end - seg.start;
                let split = !g.instance.clash_oracle().travel_parts(a, f, t).is_empty();
                // a split travel's parts are timed on this scaling, slowed uniformly
                let fitted = if split {
                    super::scaled_travel(&path, &limits, opts)
                        .map(|mut s| {
                            s.stretch_to(slot);
                            s
                        })
                        .ok_or_else(|| crate::timescale::TimescaleError::Infeasible {
                            reason: "no reachability scaling on either fitting grid (the \
                                     one its parts were timed on)"
                                .into(),
                        })
                } else {
                    fit_travel(&path, &limits, slot, opts, &options)
                };
                let scaled = match fitted {
                    Ok(s) => s,
                    Err(e) if split => return Err(err(e)),
                    Err(_) => time_optimal_reachability(&path, &limits, &options).map_err(err)?,
                };
                if scaled.duration() > slot + 1e-6 {
                    return Err(err(crate::timescale::TimescaleError::AllotmentTooShort {
                        allotted: slot,
                        optimal: scaled.duration(),
                        short_by: scaled.duration() - slot,
                    }));
                }
                let tr = scaled.trajectory(seg.start, dt).map_err(err)?;
                let last = tr.points.last().map(|p| (p.t, p.q.clone()));
                for p in tr.points {
                    push(&mut points, p);
                }
                if let Some((te, q)) = last
                    && te < seg.end - 1e-9
                {
                    hold(&mut points, &q, te, seg.end, dt);
                }
            }
        }
    }
    Ok(Some((
        name,
        Trajectory {
            joint_names: limits.joint_names.clone(),
            points,
        },
    )))
}
