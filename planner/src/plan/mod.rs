//! The planner's single entry point: a compiled [`Problem`] on a [`Workcell`] → a complete
//! CONTRACTS §3 [`Plan`] with trajectories.
//!
//! Pipeline ([`plan`]):
//! 1. ground ([`ground_on_workcell`]): world poses, IK stations, roadmap travel times, the
//!    vertex clash table;
//! 2. solve ([`solve`]) for minimum makespan;
//! 3. time-scale every travel of each arm: the roadmap path's configurations become a
//!    [`JointPath`] (corners blended within [`PlanOptions::corner_tolerance`] of the
//!    collision-checked edges) fitted to the slot the schedule allots ([`FitMode::Exact`]).
//!    Before solving, every travel time is set to its path's time-optimal duration on the
//!    fitting grid ([`raise_travel_times`]; the roadmap's sum of rest-to-rest edge times is
//!    far longer). When a used travel still needs more than its slot, that travel time is
//!    raised and the problem solved again (at most [`PlanOptions::rescale_rounds`] times),
//!    so the schedule's slots are always long enough; dwells hold still, both arms start
//!    and end at home;
//! 4. per-arm [`Trajectory`](duet_protocol::Trajectory)s sampled at most [`PlanOptions::dt`] apart.
//!
//! [`validate_plan`] re-checks a plan independently of all of this.

mod error;
pub mod gantt;
mod parts;
mod service;
mod trajectory;
mod validate;

use std::time::{Duration, Instant};

use duet_protocol::{Plan, Problem};
use duet_robots::{RoadmapOptions, Workcell};

use crate::staams::{CellGrounding, Outcome, Progress, SolveOptions, ground_on_workcell, solve};
use crate::timescale::{FitMode, JointPath};

pub use error::PlanError;
pub use service::{Planner, StaamsPlanner};
pub use trajectory::{arm_limits, travel_path};
pub use validate::{ValidateOptions, validate_plan, validate_plan_with};

/// Planner settings.
#[derive(Debug, Clone)]
pub struct PlanOptions {
    /// The solver's settings (time limit, seed).
    pub solve: SolveOptions,
    /// Roadmap construction.
    pub roadmap: RoadmapOptions,
    /// Trajectory sample spacing (s), at most 0.05.
    pub dt: f64,
    /// Grid intervals of the slot-fitting cone programs.
    pub grid_points: usize,
    /// How often travel times may be raised and the problem re-solved.
    pub rescale_rounds: usize,
    /// How a travel meets its slot.
    pub fit: FitMode,
    /// Corner blend tolerance of travel paths (rad); the blends stay this close to the
    /// collision-checked roadmap edges (the collision table's padding covers it).
    pub corner_tolerance: f64,
    /// Before solving, set every travel time to its scaled path's time-optimal duration on
    /// the fitting grid (cost: one reachability solve per station pair); otherwise only the
    /// travels a solution uses are raised, round by round.
    pub scale_all_travels: bool,
    /// A slot at most this much (relative) longer than its travel's time-optimal duration
    /// is met by slowing the time-optimal scaling uniformly (exact arrival, every limit
    /// kept: velocities scale by `1/λ`, accelerations by `1/λ²`) instead of solving the
    /// smoothest-fit cone program: the certified travel times make most slots this tight,
    /// and the cone program costs ~20× more. 0 always fits.
    pub stretch_fit: f64,
    /// Split each travel into timed parts along its time-scaling (`plan/parts.rs`), so the
    /// other arm may come near a path's start once the arm is past it: faster plans where
    /// the arms take turns on a workpiece, but weaker lower bounds (a bound may only
    /// assume that two occupancies never overlap when every part of one clashes with every
    /// part of the other). `false`: a travel blocks its whole path for its whole duration.
    /// Takes effect in [`raise_travel_times`] (so with `scale_all_travels`).
    pub split_travels: bool,
}

impl Default for PlanOptions {
    /// 10 s solve, default roadmaps, 0.05 s samples, 60 grid intervals, 20 rounds, exact fit,
    /// 0.01 rad corner blends, all travels scaled up front, slots within 1 % stretched,
    /// travels split into timed parts.
    fn default() -> Self {
        PlanOptions {
            solve: SolveOptions::default(),
            roadmap: RoadmapOptions::default(),
            dt: 0.05,
            grid_points: 60,
            rescale_rounds: 20,
            fit: FitMode::Exact,
            corner_tolerance: 0.01,
            scale_all_travels: true,
            stretch_fit: 0.01,
            split_travels: true,
        }
    }
}

/// Grounds, solves and time-scales; the plan's strategy is `staams`.
pub fn plan(
    problem: &Problem,
    cell: &Workcell,
    opts: &PlanOptions,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Plan, PlanError> {
    let t0 = Instant::now();
    let mut g = ground_on_workcell(problem, cell, &opts.roadmap)?;
    let grounded = t0.elapsed();
    let (outcome, raised) = solve_scaled(&mut g, cell, opts, progress, t0)?;
    let solved = t0.elapsed();
    let mut plan = crate::staams::to_plan(
        &g.instance,
        &outcome,
        cell.name(),
        "staams",
        &g.world_from_location,
    );
    plan.trajectories = trajectory::trajectories(&g, cell, &outcome.schedule, opts)?;
    plan.solve_time = t0.elapsed().as_secs_f64();
    tracing::info!(
        ground_s = grounded.as_secs_f64(),
        scale_and_solve_s = (solved - grounded).as_secs_f64(),
        trajectories_s = plan.solve_time - solved.as_secs_f64(),
        raised,
        makespan = plan.makespan,
        "planned"
    );
    Ok(plan)
}

/// Sets every travel time of `g.instance` to the certified duration of its scaled path
/// (see [`PlanOptions::scale_all_travels`]): the roadmap's estimate (a sum of rest-to-rest
/// edge times) is usually far longer than the blended path needs, and sometimes shorter;
/// the certified duration is what the fitted trajectory takes. Returns how many were
/// changed. Use it before [`crate::staams::compare`] so the baselines are timed like the
/// plan.
pub fn raise_travel_times(g: &mut CellGrounding, cell: &Workcell, opts: &PlanOptions) -> usize {
    let limits: Vec<_> = cell.arms().iter().map(arm_limits).collect();
    // every station pair of an arm is independent: one thread per arm
    let needs: Vec<Vec<ArmNeed>> = {
        let g = &*g;
        std::thread::scope(|scope| {
            let handles: Vec<_> = limits
                .iter()
                .enumerate()
                .map(|(a, lim)| scope.spawn(move || arm_needs(g, a, lim, opts)))
                .collect();
            // a panic is re-raised: running the same deterministic work again would repeat it
            handles
                .into_iter()
                .map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
                .collect()
        })
    };
    let mut raised = 0;
    let mut oracle = g.vertex_clash.clone().filter(|_| opts.split_travels);
    for (a, arm_needs) in needs.into_iter().enumerate() {
        for (f, t, need, split) in arm_needs {
            if need * 1.001 != g.instance.arms[a].travel(f, t) {
                g.instance.arms[a].set_travel(f, t, need * 1.001);
                raised += 1;
            }
            if let Some(vc) = &mut oracle {
                vc.split_travel(a, f, t, &split);
            }
        }
    }
    if let Some(vc) = oracle {
        g.instance = g.instance.with_clash(std::sync::Arc::new(vc));
    }
    raised
}

/// A station pair's certified travel time and its timed parts.
type ArmNeed = (
    usize,
    usize,
    f64,
    Vec<(crate::staams::PartTiming, Vec<usize>)>,
);

/// The certified travel time of every station pair `(from, to)` of arm `a`, and the
/// travel's timed parts along its time-scaling ([`parts::of`]; none when it has no
/// scaling).
fn arm_needs(
    g: &CellGrounding,
    a: usize,
    lim: &crate::timescale::Limits,
    opts: &PlanOptions,
) -> Vec<ArmNeed> {
    let n = g.instance.arms[a].stations.len();
    let mut out = Vec::new();
    for f in 0..n {
        for t in 0..n {
            if f == t {
                continue;
            }
            let (ids, waypoints) = trajectory::travel_path_ids(g, a, f, t);
            if let Ok(p) = JointPath::new(waypoints, opts.corner_tolerance) {
                match scaled_travel(&p, lim, opts) {
                    Some(sc) => out.push((f, t, sc.duration(), parts::of(&sc, &p, &ids))),
                    None => out.push((f, t, UNSCALABLE_TRAVEL, Vec::new())),
                }
            }
        }
    }
    out
}

/// Travel time (s) given to a path no scaling could be certified for: the solver and the
/// baselines treat it as unusable ([`crate::staams::UNUSABLE_TRAVEL`]).
pub const UNSCALABLE_TRAVEL: f64 = crate::staams::UNUSABLE_TRAVEL;

/// The time a travel along `path` needs: the time-optimal duration (reachability solver)
/// on the grid the slot fitting uses ([`PlanOptions::grid_points`]), so the fitted
/// trajectory is sure to make it (a coarser grid checks fewer points and can come out
/// shorter than the fit's optimum); when that fails, the optimum on a 4× finer grid;
/// [`UNSCALABLE_TRAVEL`] when neither works.
fn needed(path: &JointPath, limits: &crate::timescale::Limits, opts: &PlanOptions) -> f64 {
    scaled_travel(path, limits, opts).map_or(UNSCALABLE_TRAVEL, |s| s.duration())
}

/// The time-scaling behind [`needed`]; a split travel's trajectory is this scaling slowed
/// uniformly to its slot, so its parts' timings hold.
pub(crate) fn scaled_travel(
    path: &JointPath,
    limits: &crate::timescale::Limits,
    opts: &PlanOptions,
) -> Option<crate::timescale::Scaling> {
    [opts.grid_points, opts.grid_points * 4]
        .into_iter()
        .find_map(|grid_points| {
            let o = crate::timescale::Options { grid_points };
            crate::timescale::time_optimal_reachability(path, limits, &o)
                .ok()
                .filter(|s| s.duration().is_finite())
        })
}

/// Solves, raising travel times a scaled path cannot meet and re-solving; returns the
/// outcome and how many travel times were raised in total.
pub fn solve_scaled(
    g: &mut CellGrounding,
    cell: &Workcell,
    opts: &PlanOptions,
    progress: &mut dyn FnMut(&Progress),
    t0: Instant,
) -> Result<(Outcome, usize), PlanError> {
    let limits: Vec<_> = cell.arms().iter().map(arm_limits).collect();
    let mut raised = 0;
    if opts.scale_all_travels {
        raised += raise_travel_times(g, cell, opts);
    }
    // The solver's time limit starts once the travel times are known.
    let t0 = t0.max(Instant::now());
    let mut round = 0;
    loop {
        let remaining = opts.solve.time_limit.saturating_sub(t0.elapsed());
        let so = SolveOptions {
            time_limit: remaining.max(Duration::from_millis(50)),
            ..opts.solve.clone()
        };
        let outcome = solve(&g.instance, &so, progress)?;
        let mut changed = 0;
        for (a, tl) in outcome.schedule.timelines.iter().enumerate() {
            for seg in tl {
                let crate::staams::Occupancy::Travel(f, t) = seg.occupancy else {
                    continue;
                };
                let waypoints = travel_path(g, a, f, t);
                let path = JointPath::new(waypoints, opts.corner_tolerance).map_err(|e| {
                    PlanError::Timescale {
                        arm: g.layout.arms[a].clone(),
                        what: format!("path {f} -> {t}"),
                        reason: e.to_string(),
                    }
                })?;
                let need = needed(&path, &limits[a], opts);
                let have = seg.end - seg.start;
                if need > have * (1.0 + 1e-9) {
                    g.instance.arms[a].raise_travel(f, t, need * 1.001);
                    changed += 1;
                }
            }
        }
        raised += changed;
        if changed == 0 {
            return Ok((outcome, raised));
        }
        round += 1;
        if round > opts.rescale_rounds {
            return Err(PlanError::Slots {
                rounds: round,
                remaining: changed,
            });
        }
    }
}
