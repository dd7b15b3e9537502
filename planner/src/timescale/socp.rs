//! The second-order cone program of Verscheure et al. (2009), assembled for clarabel.
//!
//! Variables `x = [b_0..b_K, c_0..c_K, d_0..d_{K−1}]`; the path acceleration is
//! eliminated, `a_k = (b_{k+1} − b_k)/(2Δs_k)`, which keeps the KKT system small:
//!
//! - zero cone: `b_k = 0` where the motion rests;
//! - nonnegative cone: `b_k ≤ vcap_k`, the acceleration rows of [`Grid`], and for slot
//!   fitting `Σ 2Δs_k d_k ≤ T`;
//! - second-order cones `‖(2c_k, b_k − 1)‖ ≤ b_k + 1` (i.e. `c_k² ≤ b_k`) and
//!   `‖(2, d_k − u_k)‖ ≤ d_k + u_k` with `u_k = c_k + c_{k+1}` (i.e. `d_k u_k ≥ 1`).
//!
//! Time-optimal: minimise `Σ 2Δs_k d_k`, an upper bound of the traversal time
//! `Σ 2Δs_k/(√b_k + √b_{k+1})` that is tight at the optimum. Slot fitting: minimise
//! `Σ_k Δs_k Σ_j (q′_j a_k + q″_j b_k)²/amax_j²`, the integral over the path of the squared
//! normalised joint accelerations (a convex quadratic), subject to the time bound `T`.

use super::TimescaleError;
use super::grid::Grid;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

/// What to optimise.
pub(crate) enum Objective<'a> {
    /// Least traversal time.
    TimeOptimal,
    /// Smoothest within `duration` seconds; needs `q′`, `q″` per interval start.
    Smooth {
        /// Time bound (s).
        duration: f64,
        /// Per interval: `(q′_j/amax_j, q″_j/amax_j)` at its start, per joint.
        derivs: &'a [Vec<(f64, f64)>],
    },
}

#[derive(Default)]
struct Triplets {
    i: Vec<usize>,
    j: Vec<usize>,
    v: Vec<f64>,
    rhs: Vec<f64>,
}

impl Triplets {
    fn row(&mut self, entries: &[(usize, f64)], rhs: f64) {
        let r = self.rhs.len();
        for &(j, v) in entries {
            if v != 0.0 {
                self.i.push(r);
                self.j.push(j);
                self.v.push(v);
            }
        }
        self.rhs.push(rhs);
    }
}

/// Which linear rows of the full problem enter the cone program (see [`super::active`]).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct RowSet {
    /// Per grid point: keep its speed cap `b_k ≤ vcap_k`.
    pub vcap: Vec<bool>,
    /// Per row of `grid.rows`: keep it.
    pub rows: Vec<bool>,
}

impl RowSet {
    /// Every row: the full problem.
    pub fn all(grid: &Grid) -> Self {
        Self {
            vcap: vec![true; grid.s.len()],
            rows: vec![true; grid.rows.len()],
        }
    }
}

/// Solves the full cone program on `grid`; returns `b` at the grid points.
pub(crate) fn solve(grid: &Grid, objective: &Objective<'_>) -> Result<Vec<f64>, TimescaleError> {
    solve_rows(grid, objective, &RowSet::all(grid))
}

/// Solves the cone program on `grid` with only the linear rows in `keep` (the zero cone
/// and the cones are always complete); returns `b` at the grid points.
pub(crate) fn solve_rows(
    grid: &Grid,
    objective: &Objective<'_>,
    keep: &RowSet,
) -> Result<Vec<f64>, TimescaleError> {
    let kk = grid.intervals();
    let nb = kk + 1;
    let (ib, ic, id) = (0, nb, 2 * nb);
    let n = 2 * nb + kk;
    let mut t = Triplets::default();
    let mut cones = Vec::new();

    // Zero cone.
    let zero_start = t.rhs.len();
    for k in 0..nb {
        if grid.vcap[k] == 0.0 {
            t.row(&[(ib + k, 1.0)], 0.0);
        }
    }
    cones.push(SupportedConeT::ZeroConeT(t.rhs.len() - zero_start));

    // Nonnegative cone: rhs − A x ≥ 0.
    let nn_start = t.rhs.len();
    for k in 0..nb {
        let cap = grid.vcap[k];
        if cap > 0.0 && cap.is_finite() && keep.vcap[k] {
            t.row(&[(ib + k, 1.0)], cap);
        }
    }
    for k in 0..kk {
        let inv = 1.0 / (2.0 * grid.ds(k));
        let first = grid.row_start[k];
        for (i, r) in grid.rows_of(k).iter().enumerate() {
            if !keep.rows[first + i] {
                continue;
            }
            t.row(
                &[(ib + k, r.b0 - r.a * inv), (ib + k + 1, r.b1 + r.a * inv)],
                r.ub,
            );
        }
    }
    if let Objective::Smooth { duration, .. } = objective {
        let entries: Vec<(usize, f64)> = (0..kk).map(|k| (id + k, 2.0 * grid.ds(k))).collect();
        t.row(&entries, *duration);
    }
    cones.push(SupportedConeT::NonnegativeConeT(t.rhs.len() - nn_start));

    // c_k² ≤ b_k.
    for k in 0..nb {
        t.row(&[(ib + k, -1.0)], 1.0);
        t.row(&[(ib + k, -1.0)], -1.0);
        t.row(&[(ic + k, -2.0)], 0.0);
        cones.push(SupportedConeT::SecondOrderConeT(3));
    }
    // d_k (c_k + c_{k+1}) ≥ 1.
    for k in 0..kk {
        t.row(&[(id + k, -1.0), (ic + k, -1.0), (ic + k + 1, -1.0)], 0.0);
        t.row(&[(id + k, -1.0), (ic + k, 1.0), (ic + k + 1, 1.0)], 0.0);
        t.row(&[], 2.0);
        cones.push(SupportedConeT::SecondOrderConeT(3));
    }

    let m = t.rhs.len();
    let a_mat = CscMatrix::new_from_triplets(m, n, t.i, t.j, t.v);
    let mut q = vec![0.0; n];
    let (mut pi, mut pj, mut pv) = (Vec::new(), Vec::new(), Vec::new());
    let problem = match objective {
        Objective::TimeOptimal => {
            for k in 0..kk {
                q[id + k] = 2.0 * grid.ds(k);
            }
            "time-optimal"
        }
        Objective::Smooth { derivs, .. } => {
            for (k, per_joint) in derivs.iter().enumerate().take(kk) {
                let w = 2.0 * grid.ds(k);
                let inv = 1.0 / (2.0 * grid.ds(k));
                // q̈_j/amax_j = g0·b_k + g1·b_{k+1}; accumulate Σ_j g gᵀ.
                let (mut p00, mut p01, mut p11) = (0.0, 0.0, 0.0);
                for &(dq, ddq) in per_joint {
                    let (g0, g1) = (ddq - dq * inv, dq * inv);
                    p00 += g0 * g0;
                    p01 += g0 * g1;
                    p11 += g1 * g1;
                }
                for (r, c, v) in [(k, k, p00), (k, k + 1, p01), (k + 1, k + 1, p11)] {
                    if v != 0.0 {
                        pi.push(ib + r);
                        pj.push(ib + c);
                        pv.push(w * v);
                    }
                }
            }
            "slot-fitting"
        }
    };
    let p_mat = CscMatrix::new_from_triplets(n, n, pi, pj, pv);
    // Looser gaps than clarabel's defaults (1e-8) cut the iterations by a quarter; the
    // profile is certified afterwards, so feasibility never rests on the tolerance.
    let fast = DefaultSettings {
        verbose: false,
        max_iter: 200,
        tol_gap_abs: 1e-6,
        tol_gap_rel: 1e-6,
        tol_feas: 1e-7,
        iterative_refinement_enable: false,
        ..DefaultSettings::default()
    };
    let careful = DefaultSettings {
        verbose: false,
        ..DefaultSettings::default()
    };
    let mut status = SolverStatus::Unsolved;
    for settings in [fast, careful] {
        let mut solver =
            DefaultSolver::new(&p_mat, &q, &a_mat, &t.rhs, &cones, settings).map_err(|e| {
                TimescaleError::Solver {
                    problem,
                    status: format!("setup error {e}"),
                }
            })?;
        solver.solve();
        status = solver.solution.status;
        if matches!(status, SolverStatus::Solved | SolverStatus::AlmostSolved) {
            return Ok(solver.solution.x[ib..ib + nb].to_vec());
        }
    }
    match status {
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            Err(TimescaleError::Infeasible {
                reason: format!("clarabel: the {problem} problem is primal infeasible"),
            })
        }
        other => Err(TimescaleError::Solver {
            problem,
            status: format!("{other:?}"),
        }),
    }
}
