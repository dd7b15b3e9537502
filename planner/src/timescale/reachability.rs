//! An independent solver for the same discrete problem: a backward pass computing the
//! largest controllable `b_k` (from which the end can still be reached at rest), then a
//! greedy forward pass taking the largest admissible acceleration (TOPP-RA's structure,
//! Pham & Pham 2018). Each step is a two-variable LP over `(b_k, a_k)`, solved here by
//! bisection on `b_k` with the feasible `a_k` interval computed in closed form; no
//! clarabel involved. On the same [`Grid`] it must agree with the cone program.

use super::TimescaleError;
use super::grid::Grid;

/// Constraint `α b + β a ≤ γ` in the step variables `(b_k, a_k)`.
#[derive(Clone, Copy)]
struct Half {
    alpha: f64,
    beta: f64,
    gamma: f64,
}

/// Bisection steps for the largest controllable `b_k` (relative precision 2⁻⁶⁰).
const BISECTIONS: usize = 60;

/// Bisection steps when the profile only seeds [`super::active`] (precision 2⁻²⁴ ≈ 6e-8,
/// far inside its margin).
pub(crate) const GUESS_BISECTIONS: usize = 24;

fn step_rows(grid: &Grid, k: usize, hi_next: f64) -> Vec<Half> {
    let two_ds = 2.0 * grid.ds(k);
    let mut out: Vec<Half> = grid
        .rows_of(k)
        .iter()
        .map(|r| Half {
            alpha: r.b0 + r.b1,
            beta: r.a + two_ds * r.b1,
            gamma: r.ub,
        })
        .collect();
    // 0 ≤ b_{k+1} = b + 2Δs a ≤ hi_next.
    out.push(Half {
        alpha: 1.0,
        beta: two_ds,
        gamma: hi_next,
    });
    out.push(Half {
        alpha: -1.0,
        beta: -two_ds,
        gamma: 0.0,
    });
    out
}

/// The admissible `a` interval at `b`, or `None` if empty.
fn a_range(rows: &[Half], b: f64) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for r in rows {
        let rest = r.gamma - r.alpha * b;
        if r.beta.abs() <= 1e-300 {
            if rest < -1e-12 * r.gamma.abs().max(1.0) {
                return None;
            }
        } else if r.beta > 0.0 {
            hi = hi.min(rest / r.beta);
        } else {
            lo = lo.max(rest / r.beta);
        }
    }
    let slack = 1e-12 * (lo.abs().max(hi.abs()).max(1.0));
    (lo <= hi + slack).then_some((lo, hi.max(lo)))
}

/// Solves the discrete time-optimal problem on `grid`; returns `b` at the grid points.
pub(crate) fn solve(grid: &Grid) -> Result<Vec<f64>, TimescaleError> {
    solve_with(grid, BISECTIONS)
}

/// [`solve`] with `bisections` steps per controllable bound.
pub(crate) fn solve_with(grid: &Grid, bisections: usize) -> Result<Vec<f64>, TimescaleError> {
    let kk = grid.intervals();
    // Backward: largest controllable b_k.
    let mut hi = vec![0.0; kk + 1];
    for k in (0..kk).rev() {
        let cap = grid.vcap[k];
        if cap == 0.0 {
            continue;
        }
        let rows = step_rows(grid, k, hi[k + 1]);
        let top = if cap.is_finite() {
            cap
        } else {
            // No velocity bound: bound by the acceleration rows with a = 0 … start wide.
            1e12
        };
        if a_range(&rows, top).is_some() {
            hi[k] = top;
            continue;
        }
        let (mut lo_b, mut hi_b) = (0.0, top);
        for _ in 0..bisections {
            let mid = 0.5 * (lo_b + hi_b);
            if a_range(&rows, mid).is_some() {
                lo_b = mid;
            } else {
                hi_b = mid;
            }
        }
        hi[k] = lo_b;
    }
    // Forward: greedy largest acceleration.
    let mut b = vec![0.0; kk + 1];
    for k in 0..kk {
        let rows = step_rows(grid, k, hi[k + 1]);
        let a = match a_range(&rows, b[k]) {
            Some((_, a_hi)) => a_hi,
            None => {
                return Err(TimescaleError::Infeasible {
                    reason: format!(
                        "forward pass left the controllable set at s = {:.6}",
                        grid.s[k]
                    ),
                });
            }
        };
        b[k + 1] = (b[k] + 2.0 * grid.ds(k) * a).clamp(0.0, hi[k + 1]);
    }
    Ok(b)
}
