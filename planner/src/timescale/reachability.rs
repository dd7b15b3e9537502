//! An independent solver for the same discrete problem: a backward pass computing the
//! largest controllable `b_k` (from which the end can still be reached at rest), then a
//! greedy forward pass taking the largest admissible acceleration (TOPP-RA's structure,
//! Pham & Pham 2018). Each step is a two-variable LP over `(b_k, a_k)`, solved here by
//! bisection on `b_k` with the feasible `a_k` interval computed in closed form; no
//! clarabel involved. On the same [`Grid`] it must agree with the cone program.
//!
//! The backward pass also yields [`envelope`], the pointwise upper bound of all feasible
//! profiles that [`super::window`] starts the exact optimum from. The check shares that
//! backward pass with [`super::time_optimal`], not its forward pass (greedy here, the
//! envelope's maximum over the whole reachable interval there) nor clarabel's windows.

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
pub(crate) const BISECTIONS: usize = 60;

/// Bisection steps when the profile only seeds [`super::active`] (precision 2⁻²⁴ ≈ 6e-8,
/// far inside its margin).
pub(crate) const GUESS_BISECTIONS: usize = 24;

/// Writes into `out` the step constraints of interval `k` (its rows, and
/// `0 ≤ b_{k+1} ≤ hi_next`).
fn step_rows(grid: &Grid, k: usize, hi_next: f64, out: &mut Vec<Half>) {
    let two_ds = 2.0 * grid.ds(k);
    out.clear();
    for r in grid.rows_of(k) {
        out.push(Half {
            alpha: r.b0 + r.b1,
            beta: r.a + two_ds * r.b1,
            gamma: r.ub,
        });
    }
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

/// The search ceiling for `b` under speed cap `cap` (no cap: start wide, the acceleration
/// rows bound it).
fn top_of(cap: f64) -> f64 {
    if cap.is_finite() { cap } else { 1e12 }
}

/// The backward pass: the largest controllable `b_k` (from which the grid's end can be
/// reached within its cap, 0 on a whole path) at every point.
fn backward(grid: &Grid, bisections: usize, rows: &mut Vec<Half>) -> Vec<f64> {
    let kk = grid.intervals();
    let lines = &mut Vec::new();
    // The last point may move up to its cap (a rest, 0, on a whole path; a window of it
    // may end in motion).
    let mut hi = vec![0.0; kk + 1];
    hi[kk] = top_of(grid.vcap[kk]);
    for k in (0..kk).rev() {
        let cap = grid.vcap[k];
        if cap == 0.0 {
            continue;
        }
        step_rows(grid, k, hi[k + 1], rows);
        let top = top_of(cap);
        if a_range(rows, top).is_some() {
            hi[k] = top;
            continue;
        }
        // The a-interval's ends as lines in b: a ≤ (γ − αb)/β for β > 0, ≥ for β < 0.
        lines.clear();
        lines.extend(rows.iter().filter(|h| h.beta.abs() > 1e-300).map(|h| Line {
            at_zero: h.gamma / h.beta,
            slope: -h.alpha / h.beta,
            upper: h.beta > 0.0,
        }));
        hi[k] = largest(top, lines, |b| a_range(rows, b).is_some(), bisections);
    }
    hi
}

/// A bound `at_zero + slope·t` on the other step variable: from above (`upper`) or below.
#[derive(Clone, Copy)]
struct Line {
    at_zero: f64,
    slope: f64,
    upper: bool,
}

/// Newton steps of [`largest`] before it falls back to bisection (a piecewise-linear
/// root is exact after as many steps as pieces it crosses, typically 1–3).
const NEWTON_STEPS: usize = 32;

/// The largest `t ∈ [0, top]` at which the lowest upper line is above the highest lower
/// line (`t = 0` is feasible, `top` is not). Their gap is concave and piecewise linear in
/// `t`, so Newton's method from `top` stays right of the root and lands on it exactly;
/// the result is checked with `feasible`, and bisection (`bisections` steps) takes over
/// if the check fails.
fn largest(top: f64, lines: &[Line], feasible: impl Fn(f64) -> bool, bisections: usize) -> f64 {
    let mut t = top;
    for _ in 0..NEWTON_STEPS {
        let (mut up, mut up_slope, mut lo, mut lo_slope) =
            (f64::INFINITY, 0.0, f64::NEG_INFINITY, 0.0);
        for l in lines {
            let v = l.at_zero + l.slope * t;
            if l.upper && v < up {
                (up, up_slope) = (v, l.slope);
            } else if !l.upper && v > lo {
                (lo, lo_slope) = (v, l.slope);
            }
        }
        let (gap, slope) = (up - lo, up_slope - lo_slope);
        if gap >= 0.0 || slope >= 0.0 || !gap.is_finite() {
            break;
        }
        let next = t - gap / slope;
        // Also stops on NaN.
        if next.partial_cmp(&t) != Some(std::cmp::Ordering::Less) {
            break;
        }
        t = next.max(0.0);
    }
    if feasible(t) {
        return t;
    }
    let (mut lo_t, mut hi_t) = (0.0, t);
    for _ in 0..bisections {
        let mid = 0.5 * (lo_t + hi_t);
        if feasible(mid) {
            lo_t = mid;
        } else {
            hi_t = mid;
        }
    }
    lo_t
}

/// The *envelope* `u` of the full problem: `u_k` is the largest `b_k` of any profile that
/// starts at the grid's first point within its cap, satisfies every row up to `k` and can
/// still reach the end. Every feasible profile lies below it pointwise (by induction:
/// `b_k ≤ u_k`, and `b_{k+1}` is reached from some `x = b_k ∈ [0, u_k]` within the
/// backward bound). Computed as the backward pass, then forward
/// `u_{k+1} = max { y ≤ hi_{k+1} : ∃ x ∈ [0, u_k] satisfying interval k's rows }`,
/// each maximum found by [`largest`] with the `x` interval in closed form (bisection
/// fallback: relative precision `2^-bisections`).
///
/// A pair `(u_k, u_{k+1})` can violate only rows with two positive coefficients
/// `c₀b_k + c₁b_{k+1} ≤ ub`: `u_{k+1}` is reached from some `x* ≤ u_k`, so a row with
/// `c₀ ≤ 0` holds at `(u_k, u_{k+1})` as it does at `(x*, u_{k+1})`; and `u_k` has some
/// feasible successor `y' ≤ u_{k+1}`, so a row with `c₁ ≤ 0` holds as it does at
/// `(u_k, y')`.
pub(crate) fn envelope(grid: &Grid, bisections: usize) -> Vec<f64> {
    let kk = grid.intervals();
    let mut rows = Vec::new();
    let hi = backward(grid, bisections, &mut rows);
    let mut u = vec![0.0; kk + 1];
    u[0] = hi[0];
    let mut pairs: Vec<(f64, f64, f64)> = Vec::new();
    let mut lines = Vec::new();
    for k in 0..kk {
        pairs.clear();
        pairs.extend(grid.rows_of(k).iter().map(|r| {
            let (c0, c1) = grid.coeffs(k, r);
            (c0, c1, r.ub)
        }));
        let (x_hi, y_top) = (u[k], hi[k + 1]);
        // Is there an x ∈ [0, x_hi] with c0·x ≤ ub − c1·y for every row?
        let reachable = |y: f64| {
            let (mut lo, mut up) = (0.0_f64, x_hi);
            for &(c0, c1, ub) in &pairs {
                let rest = ub - c1 * y;
                if c0 > 0.0 {
                    up = up.min(rest / c0);
                } else if c0 < 0.0 {
                    lo = lo.max(rest / c0);
                } else if rest < -1e-12 * ub.abs().max(1.0) {
                    return false;
                }
            }
            lo <= up + 1e-12 * up.abs().max(lo.abs()).max(1.0)
        };
        if reachable(y_top) {
            u[k + 1] = y_top;
            continue;
        }
        // The x-interval's ends as lines in y: x ≤ (ub − c1·y)/c0 for c0 > 0, ≥ for c0 < 0.
        lines.clear();
        lines.push(Line {
            at_zero: x_hi,
            slope: 0.0,
            upper: true,
        });
        lines.push(Line {
            at_zero: 0.0,
            slope: 0.0,
            upper: false,
        });
        lines.extend(
            pairs
                .iter()
                .filter(|&&(c0, _, _)| c0 != 0.0)
                .map(|&(c0, c1, ub)| Line {
                    at_zero: ub / c0,
                    slope: -c1 / c0,
                    upper: c0 > 0.0,
                }),
        );
        u[k + 1] = largest(y_top, &lines, reachable, bisections);
    }
    u
}

/// Solves the discrete time-optimal problem on `grid`; returns `b` at the grid points.
/// The first point starts at the largest controllable value (0 where the grid starts at
/// rest, as a whole path does).
pub(crate) fn solve(grid: &Grid) -> Result<Vec<f64>, TimescaleError> {
    solve_with(grid, BISECTIONS)
}

/// [`solve`] with `bisections` steps per controllable bound.
pub(crate) fn solve_with(grid: &Grid, bisections: usize) -> Result<Vec<f64>, TimescaleError> {
    let kk = grid.intervals();
    let mut rows = Vec::new();
    let hi = backward(grid, bisections, &mut rows);
    // Forward: greedy largest acceleration.
    let mut b = vec![0.0; kk + 1];
    b[0] = hi[0];
    for k in 0..kk {
        step_rows(grid, k, hi[k + 1], &mut rows);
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

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn newton_finds_the_same_bound_as_bisection() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for case in 0..500 {
            // Lines through a feasible t = 0 (upper above lower there).
            let lines: Vec<Line> = (0..rng.random_range(2..12))
                .map(|i| {
                    let upper = i % 2 == 0;
                    let at_zero = if upper {
                        rng.random_range(0.0..2.0)
                    } else {
                        rng.random_range(-2.0..0.0)
                    };
                    Line {
                        at_zero,
                        slope: rng.random_range(-3.0..3.0),
                        upper,
                    }
                })
                .collect();
            let feasible = |t: f64| {
                let up = lines
                    .iter()
                    .filter(|l| l.upper)
                    .map(|l| l.at_zero + l.slope * t)
                    .fold(f64::INFINITY, f64::min);
                let lo = lines
                    .iter()
                    .filter(|l| !l.upper)
                    .map(|l| l.at_zero + l.slope * t)
                    .fold(f64::NEG_INFINITY, f64::max);
                lo <= up + 1e-12
            };
            let top = 10.0;
            if feasible(top) {
                continue;
            }
            let newton = largest(top, &lines, feasible, BISECTIONS);
            let bisection = largest(top, &[], feasible, BISECTIONS);
            assert!(feasible(newton), "case {case}");
            assert!(
                (newton - bisection).abs() < 1e-9 * top,
                "case {case}: newton {newton} bisection {bisection}"
            );
        }
    }
}
