//! Time-optimal scaling (clarabel), the reachability check, and a cheap duration estimate.

use super::grid::Grid;
use super::path::JointPath;
use super::{Limits, Scaling, TimescaleError, reachability, window};

/// Discretisation options.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Options {
    /// Number of uniform grid intervals along the path (piece boundaries are added to
    /// these). More is more accurate and slower; clarabel's time is about linear in it.
    pub grid_points: usize,
}

impl Default for Options {
    /// 100 intervals: durations within ~0.1 % of a 1000-interval solve on roadmap edges.
    fn default() -> Self {
        Self { grid_points: 100 }
    }
}

/// Grid size used by [`estimate_duration`].
pub const ESTIMATE_GRID_POINTS: usize = 40;

fn check_inputs(path: &JointPath, limits: &Limits) -> Result<(), TimescaleError> {
    limits.validate()?;
    if path.dof() != limits.len() {
        return Err(TimescaleError::JointCount {
            path: path.dof(),
            limits: limits.len(),
        });
    }
    Ok(())
}

/// The time-optimal scaling of `path` under `limits`, starting and ending at rest: the
/// optimum of the cone program of Verscheure et al. on the grid. The envelope of feasible
/// profiles gives it where it is feasible (no solver needed: a proof, see the module
/// docs); clarabel solves the windows around blend-arc rows where it is not.
///
/// The result is certified against the continuous limits (see [`Scaling`]), so its
/// [`Scaling::duration`] is achievable; a zero-length path gives duration 0.
pub fn time_optimal(
    path: &JointPath,
    limits: &Limits,
    options: &Options,
) -> Result<Scaling, TimescaleError> {
    scale_with(path, limits, options, window::solve)
}

/// The time-optimal scaling on the same grid as [`time_optimal`], computed independently
/// by a backward–forward reachability pass (no clarabel). Used to check the cone program;
/// also a fast solver in its own right.
pub fn time_optimal_reachability(
    path: &JointPath,
    limits: &Limits,
    options: &Options,
) -> Result<Scaling, TimescaleError> {
    scale_with(path, limits, options, reachability::solve)
}

/// The scaling whose profile `solve` computes on the grid of `options` (rest to rest,
/// certified); a zero-length path gives duration 0.
fn scale_with(
    path: &JointPath,
    limits: &Limits,
    options: &Options,
    solve: fn(&Grid) -> Result<Vec<f64>, TimescaleError>,
) -> Result<Scaling, TimescaleError> {
    check_inputs(path, limits)?;
    if path.length() == 0.0 {
        return Ok(Scaling::at_rest(path, limits, 0.0));
    }
    let grid = Grid::new(path, limits, options.grid_points)?;
    let b = solve(&grid)?;
    Scaling::from_profile(path, limits, grid.s, grid.span, b)
}

/// A fast, conservative travel time for schedulers (s): the duration of a certified,
/// feasible scaling on a coarse grid of [`ESTIMATE_GRID_POINTS`] intervals, so the arm can
/// always make it in this time. Typically within a few per cent above
/// [`time_optimal`]'s duration and ~10–50× cheaper.
pub fn estimate_duration(path: &JointPath, limits: &Limits) -> Result<f64, TimescaleError> {
    let options = Options {
        grid_points: ESTIMATE_GRID_POINTS,
    };
    Ok(time_optimal_reachability(path, limits, &options)?.duration())
}

/// A lower bound on any feasible duration (s): per straight segment of the waypoint
/// polyline, the slowest joint at full speed. Costs one pass over the waypoints.
pub fn duration_lower_bound(waypoints: &[Vec<f64>], limits: &Limits) -> f64 {
    waypoints
        .windows(2)
        .map(|w| {
            w[0].iter()
                .zip(&w[1])
                .zip(&limits.vmax)
                .map(|((a, b), v)| (b - a).abs() / v)
                .fold(0.0, f64::max)
        })
        .sum()
}
