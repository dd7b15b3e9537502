//! Slot fitting: the smoothest scaling that fits the time the schedule allots.

use super::grid::Grid;
use super::path::JointPath;
use super::{Limits, Options, Scaling, TimescaleError, socp, time_optimal};

/// How the allotted time is to be met.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum FitMode {
    /// Arrive exactly at the allotted time (at rest).
    Exact,
    /// Arrive no later than the allotted time (possibly a little earlier).
    NoLaterThan,
}

/// Relative slack below which an allotment equal to the optimum counts as equal.
const EQUAL_REL: f64 = 1e-9;
/// Re-solves with a tightened bound when certification overshoots the allotment.
const RETRIES: usize = 3;
/// Extra relative tightening per retry, so a retry lands below the allotment.
const RETRY_MARGIN: f64 = 1e-5;

/// The smoothest scaling of `path` that takes the allotted `allotted` seconds (`Exact`) or
/// at most that (`NoLaterThan`): least `∫ Σ_j (q̈_j/amax_j)² ds` (see the `socp` module
/// docs) subject to the limits and the time bound, solved with clarabel.
///
/// Errors with [`TimescaleError::AllotmentTooShort`], saying by how much, when `allotted`
/// is shorter than [`time_optimal`]'s duration on the same grid.
pub fn fit_to_duration(
    path: &JointPath,
    limits: &Limits,
    allotted: f64,
    mode: FitMode,
    options: &Options,
) -> Result<Scaling, TimescaleError> {
    if !(allotted.is_finite() && allotted >= 0.0) {
        return Err(TimescaleError::InvalidOption {
            name: "allotted",
            reason: format!("allotted time {allotted} s must be finite and ≥ 0"),
        });
    }
    let optimal = time_optimal(path, limits, options)?;
    let t_opt = optimal.duration();
    if allotted < t_opt * (1.0 - EQUAL_REL) {
        return Err(TimescaleError::AllotmentTooShort {
            allotted,
            optimal: t_opt,
            short_by: t_opt - allotted,
        });
    }
    let finish = |mut s: Scaling| {
        if mode == FitMode::Exact {
            s.stretch_to(allotted);
        }
        s
    };
    if path.length() == 0.0 || allotted <= t_opt * (1.0 + 1e-6) {
        return Ok(finish(optimal));
    }
    let grid = Grid::new(path, limits, options.grid_points)?;
    let derivs: Vec<Vec<(f64, f64)>> = (0..grid.intervals())
        .map(|k| {
            let p = path.eval_in(grid.span[k], grid.s[k]);
            (0..limits.len())
                .map(|j| (p.dq[j] / limits.amax[j], p.ddq[j] / limits.amax[j]))
                .collect()
        })
        .collect();
    // The cone program bounds the uncertified time; certification then slows arcs down by
    // about the optimum's own stretch, so aim that much lower from the start.
    let raw_optimum = t_opt / optimal.stretch();
    let mut bound = allotted / optimal.stretch();
    for _ in 0..=RETRIES {
        let objective = socp::Objective::Smooth {
            duration: bound,
            derivs: &derivs,
        };
        let b = socp::solve(&grid, &objective)?;
        let s = Scaling::from_profile(path, limits, grid.s.clone(), grid.span.clone(), b)?;
        let d = s.duration();
        if d <= allotted {
            return Ok(finish(s));
        }
        // Certification slowed it past the allotment: aim lower, but not below the optimum.
        bound = (bound * allotted / d * (1.0 - RETRY_MARGIN)).max(raw_optimum);
    }
    // Fall back to the certified optimum slowed down uniformly: always fits.
    Ok(finish(optimal))
}
