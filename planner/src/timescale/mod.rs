//! Time-scaling: joint trajectories along a path, time-optimal or fitted to a slot.
//!
//! Concepts:
//! - [`JointPath`]: the waypoint polyline with circular corner blends within a tolerance,
//!   parametrised by joint-space arc length `s`.
//! - A *scaling* `s(t)`, described by `b(s) = ṡ²` and `a(s) = s̈` on a grid; joint motion
//!   follows as `q̇ = q′√b`, `q̈ = q′a + q″b`. Velocity and acceleration limits are
//!   linear in `(a, b)`, and the traversal time `Σ 2Δs/(√b_k + √b_{k+1})` is convex, so
//!   the time-optimal problem is a second-order cone program (Verscheure et al. 2009).
//!   [`time_optimal`] returns its exact optimum on the grid: the *envelope* of all
//!   feasible profiles (a forward pass under the backward controllable bound) is the
//!   optimum wherever it is feasible itself (always on straight pieces); on blend arcs,
//!   where a row may trade one grid point's speed against its neighbour's, clarabel solves
//!   the cone program on small windows around those rows, grown until their boundaries
//!   meet the envelope (a lemma in `window.rs` proves the joined profile optimal). Paths
//!   with no such row never call clarabel.
//! - Slot fitting ([`fit_to_duration`]): the smoothest scaling that meets the time the
//!   schedule allots, exactly or no later; also a cone program.
//! - A [`Scaling`] is certified against the continuous limits and sampled into
//!   [`duet_protocol::TrajectoryPoint`]s (`t, q, q̇, q̈`) at most `dt` apart.
//! - An independent backward–forward reachability solver on the same grid
//!   ([`time_optimal_reachability`]) checks the cone program, and on a coarse grid gives
//!   the scheduler a cheap, conservative travel time ([`estimate_duration`]).
//!
//! ```
//! use duet_planner::timescale::{JointPath, Limits, Options, FitMode, time_optimal, fit_to_duration};
//! let path = JointPath::new(vec![vec![0.0; 7], vec![0.5; 7], vec![1.0, 0.0, 0.5, 0.0, 0.5, 0.0, 0.5]], 0.05)?;
//! let limits = Limits::iiwa14("left_");
//! let fastest = time_optimal(&path, &limits, &Options::default())?;
//! let slot = fit_to_duration(&path, &limits, fastest.duration() + 1.0, FitMode::Exact, &Options::default())?;
//! let points = slot.sample(0.05)?;
//! assert!((points.last().map(|p| p.t).unwrap_or(0.0) - (fastest.duration() + 1.0)).abs() < 1e-9);
//! # Ok::<(), duet_planner::timescale::TimescaleError>(())
//! ```

mod active;
mod error;
mod fit;
mod grid;
mod limits;
mod optimal;
mod path;
mod reachability;
mod scaling;
mod socp;
mod window;

pub use error::TimescaleError;
pub use fit::{FitMode, fit_to_duration};
pub use limits::{IIWA14_AMAX_DEG, IIWA14_VMAX_DEG, Limits};
pub use optimal::{
    ESTIMATE_GRID_POINTS, Options, duration_lower_bound, estimate_duration, time_optimal,
    time_optimal_reachability,
};
pub use path::{JointPath, Piece, Span};
pub use scaling::Scaling;

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests;
