//! The time-optimal cone program solved on its near-active rows (a cutting-plane loop).
//!
//! Most of the linear rows of the full problem (speed caps, every joint's acceleration at
//! both ends of every interval) are slack at the optimum: on a blend arc each interval has
//! up to 28 rows and one or two bind. The reachability pass ([`super::reachability`])
//! gives a near-optimal profile cheaply, so:
//!
//! 1. keep the rows whose slack at that profile is within [`MARGIN`] of their bound;
//! 2. solve the cone program with only those rows (all cones, the zero cone and the
//!    objective are unchanged, so it is a relaxation of the full problem);
//! 3. check the solution against every dropped row; add the violated ones and re-solve.
//!
//! A relaxation's optimum that satisfies every row of the full problem is the full
//! problem's optimum, so the result is exact (up to the solver's tolerance), whatever the
//! quality of the guess; a bad guess only costs rounds. After [`MAX_ROUNDS`] the full
//! problem is solved. Infeasibility of a relaxation proves the full problem infeasible.

use super::TimescaleError;
use super::grid::Grid;
use super::reachability;
use super::socp::{self, Objective, RowSet};

/// A row is kept when its value at the guess is within this fraction of its bound.
pub(crate) const MARGIN: f64 = 0.05;

/// A dropped row counts as violated beyond this relative excess.
const VIOLATION: f64 = 1e-6;

/// Relaxations solved before falling back to the full problem.
const MAX_ROUNDS: usize = 4;

fn has_cap(cap: f64) -> bool {
    cap > 0.0 && cap.is_finite()
}

/// The rows within `margin` of their bound at profile `b`.
pub(crate) fn near_active(grid: &Grid, b: &[f64], margin: f64) -> RowSet {
    let vcap = grid
        .vcap
        .iter()
        .zip(b)
        .map(|(&cap, &bk)| has_cap(cap) && bk >= cap * (1.0 - margin))
        .collect();
    let mut rows = vec![false; grid.rows.len()];
    for k in 0..grid.intervals() {
        let first = grid.row_start[k];
        for (i, r) in grid.rows_of(k).iter().enumerate() {
            let (c0, c1) = grid.coeffs(k, r);
            rows[first + i] = c0 * b[k] + c1 * b[k + 1] >= r.ub - margin * r.ub.abs();
        }
    }
    RowSet { vcap, rows }
}

/// Adds to `keep` every dropped row that `b` violates; returns how many.
pub(crate) fn add_violated(grid: &Grid, b: &[f64], keep: &mut RowSet) -> usize {
    let mut added = 0;
    for (k, (&cap, &bk)) in grid.vcap.iter().zip(b).enumerate() {
        if has_cap(cap) && !keep.vcap[k] && bk > cap * (1.0 + VIOLATION) {
            keep.vcap[k] = true;
            added += 1;
        }
    }
    for k in 0..grid.intervals() {
        let first = grid.row_start[k];
        for (i, r) in grid.rows_of(k).iter().enumerate() {
            if keep.rows[first + i] {
                continue;
            }
            let (c0, c1) = grid.coeffs(k, r);
            if c0 * b[k] + c1 * b[k + 1] > r.ub + VIOLATION * r.ub.abs().max(1.0) {
                keep.rows[first + i] = true;
                added += 1;
            }
        }
    }
    added
}

/// Sets `b` to zero at rests, then moves each `b_k` in turn (start to end) to the largest value the rows and its speed cap
/// allow with its neighbours fixed, never below what rows bounding it from below need.
///
/// An interior-point solution stops a tolerance short of its binding bounds (a few 1e-6
/// relative on speed caps); on a feasible point, raising a coordinate within the rows keeps
/// it feasible and, the traversal time being decreasing in every `b_k`, no slower.
pub(crate) fn polish(grid: &Grid, b: &mut [f64]) {
    let kk = grid.intervals();
    // The zero cone holds to the solver's tolerance only (b ≈ 1e-8 at a rest is a speed
    // of 1e-4 through a sharp corner): rests are exactly zero.
    for (bk, &cap) in b.iter_mut().zip(&grid.vcap) {
        if cap == 0.0 {
            *bk = 0.0;
        }
    }
    for k in 0..=kk {
        let cap = grid.vcap[k];
        if cap == 0.0 {
            continue;
        }
        let (mut hi, mut lo) = (cap, 0.0_f64);
        let mut bound = |c: f64, rest: f64| {
            if c > 0.0 {
                hi = hi.min(rest / c);
            } else if c < 0.0 {
                lo = lo.max(rest / c);
            }
        };
        if k > 0 {
            for r in grid.rows_of(k - 1) {
                let (c0, c1) = grid.coeffs(k - 1, r);
                bound(c1, r.ub - c0 * b[k - 1]);
            }
        }
        if k < kk {
            for r in grid.rows_of(k) {
                let (c0, c1) = grid.coeffs(k, r);
                bound(c0, r.ub - c1 * b[k + 1]);
            }
        }
        if hi.is_finite() && hi >= lo && hi > b[k] {
            b[k] = hi;
        }
    }
}

/// The full cone program's optimum computed by clarabel on its near-active rows.
pub(crate) fn solve(grid: &Grid) -> Result<Vec<f64>, TimescaleError> {
    let objective = Objective::TimeOptimal;
    let Ok(guess) = reachability::solve_with(grid, reachability::GUESS_BISECTIONS) else {
        // No guess (the reachability pass found no profile): let clarabel decide.
        return socp::solve(grid, &objective);
    };
    solve_from(grid, &guess)
}

/// [`solve`] with the near-active rows taken at `guess` (any profile on `grid`).
pub(crate) fn solve_from(grid: &Grid, guess: &[f64]) -> Result<Vec<f64>, TimescaleError> {
    let objective = Objective::TimeOptimal;
    let mut keep = near_active(grid, guess, MARGIN);
    for _ in 0..MAX_ROUNDS {
        let b = match socp::solve_rows(grid, &objective, &keep) {
            Ok(b) => b,
            Err(e @ TimescaleError::Infeasible { .. }) => return Err(e),
            Err(_) => break,
        };
        if add_violated(grid, &b, &mut keep) == 0 {
            let mut b = b;
            polish(grid, &mut b);
            return Ok(b);
        }
    }
    socp::solve(grid, &objective)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::timescale::Scaling;
    use crate::timescale::tests::random_case;
    use rand::SeedableRng;

    #[test]
    fn reduced_rows_give_the_full_problems_optimum() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for case in 0..16 {
            let (path, limits, grid) = random_case(&mut rng, case);
            let mut full = socp::solve(&grid, &Objective::TimeOptimal).unwrap();
            polish(&grid, &mut full);
            let reduced = solve(&grid).unwrap();
            let (tf, tr) = (grid.traversal_time(&full), grid.traversal_time(&reduced));
            let certified = |b: Vec<f64>| {
                Scaling::from_profile(&path, &limits, grid.s.clone(), grid.span.clone(), b)
                    .unwrap()
                    .duration()
            };
            let (cf, cr) = (certified(full), certified(reduced));
            eprintln!(
                "case {case}: raw {tf} {tr} {:.2e} certified {cf} {cr} {:.2e}",
                (tr - tf) / tf,
                (cr - cf) / cf
            );
            // Both are interior-point solutions at a 1e-6 gap tolerance: their profiles
            // agree to a few 1e-6; certification (which slows for residual violations on
            // arcs) adds up to ~2e-5.
            assert!(
                ((tr - tf) / tf).abs() < 1e-5,
                "case {case}: raw {tf} vs {tr}"
            );
            assert!(((cr - cf) / cf).abs() < 5e-5, "case {case}: {cf} vs {cr}");
        }
    }
}
