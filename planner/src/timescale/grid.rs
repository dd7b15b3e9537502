//! The discretisation shared by the clarabel problem and the reachability check.
//!
//! Grid points `s_0 = 0 < … < s_K = L`: each smooth piece of the path is divided evenly
//! so the spacing is about `L / grid_points`, and arcs are divided further so no interval
//! turns by more than [`MAX_ARC_STEP`]. Every interval lies inside one smooth piece, and
//! sharp corners are grid points.
//! On interval `k` the path acceleration `a_k = s̈` is constant and `b = ṡ²` is linear,
//! `b_{k+1} = b_k + 2 Δs_k a_k`. Constraints, written as rows
//! `c_b0·b_k + c_b1·b_{k+1} + c_a·a_k ≤ ub` (scaled by `1/amax_j`):
//!
//! - `|q′_j a_k + q″_j b| ≤ amax_j` at both ends of the interval (on a line, where it is the
//!   same constraint at both ends, only the tightest joint's row is kept);
//! - `b_k ≤ min_j vmax_j² / q′_j²` at every grid point;
//! - `b = 0` at the start, the end and every sharp corner.

use super::path::JointPath;
use super::{Limits, TimescaleError};

/// Largest turning angle (rad) of one grid interval on a blend arc: arcs get at least
/// `angle / MAX_ARC_STEP` intervals whatever the uniform spacing.
const MAX_ARC_STEP: f64 = 0.1;

/// One linear constraint on interval `k`: `b0·b_k + b1·b_{k+1} + a·a_k ≤ ub`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Row {
    pub b0: f64,
    pub b1: f64,
    pub a: f64,
    pub ub: f64,
}

/// Grid and constraints for one path and limits.
#[derive(Debug, Clone)]
pub(crate) struct Grid {
    /// Grid points (K+1).
    pub s: Vec<f64>,
    /// Span of the path containing each interval (K).
    pub span: Vec<usize>,
    /// Upper bound on `b` at each grid point (K+1); 0 where the motion must rest.
    pub vcap: Vec<f64>,
    /// Acceleration rows, grouped per interval.
    pub rows: Vec<Row>,
    /// `rows[row_start[k]..row_start[k+1]]` belong to interval `k` (K+1 entries).
    pub row_start: Vec<usize>,
}

impl Grid {
    /// Number of intervals K.
    pub fn intervals(&self) -> usize {
        self.s.len() - 1
    }

    /// `Δs_k`.
    pub fn ds(&self, k: usize) -> f64 {
        self.s[k + 1] - self.s[k]
    }

    /// Time to traverse the grid along the profile `b` (`b = ṡ²` at the points; linear in
    /// `s` between them, so interval `k` takes `2Δs_k / (√b_k + √b_{k+1})`), before any
    /// certification (what the cone programs' tests compare).
    #[cfg(test)]
    pub fn traversal_time(&self, b: &[f64]) -> f64 {
        (0..self.intervals())
            .map(|k| 2.0 * self.ds(k) / (b[k].max(0.0).sqrt() + b[k + 1].max(0.0).sqrt()))
            .sum()
    }

    /// Rows of interval `k`.
    pub fn rows_of(&self, k: usize) -> &[Row] {
        &self.rows[self.row_start[k]..self.row_start[k + 1]]
    }

    /// `(coefficient of b_k, coefficient of b_{k+1})` of row `r` of interval `k`, with the
    /// path acceleration `a_k = (b_{k+1} − b_k)/(2Δs_k)` eliminated.
    pub fn coeffs(&self, k: usize, r: &Row) -> (f64, f64) {
        let inv = 1.0 / (2.0 * self.ds(k));
        (r.b0 - r.a * inv, r.b1 + r.a * inv)
    }

    /// The sub-grid of points `first..=last` (their intervals and rows), `first < last`.
    pub fn slice(&self, first: usize, last: usize) -> Self {
        let (r0, r1) = (self.row_start[first], self.row_start[last]);
        Self {
            s: self.s[first..=last].to_vec(),
            span: self.span[first..last].to_vec(),
            vcap: self.vcap[first..=last].to_vec(),
            rows: self.rows[r0..r1].to_vec(),
            row_start: self.row_start[first..=last]
                .iter()
                .map(|i| i - r0)
                .collect(),
        }
    }

    /// The grids `parts` as one: each part's first point follows the previous part's last
    /// through a *link*, an interval of zero length with no rows, which costs no time and
    /// couples nothing, so one cone program solves all parts at once.
    pub fn stack(parts: &[Grid]) -> Self {
        let mut out = Self {
            s: Vec::new(),
            span: Vec::new(),
            vcap: Vec::new(),
            rows: Vec::new(),
            row_start: Vec::new(),
        };
        for part in parts {
            if let (Some(&end), Some(&start)) = (out.s.last(), part.s.first()) {
                // The link.
                out.span.push(part.span.first().copied().unwrap_or(0));
                out.row_start.push(out.rows.len());
                out.s.extend(part.s.iter().map(|x| x - start + end));
            } else {
                out.s.extend_from_slice(&part.s);
            }
            out.span.extend_from_slice(&part.span);
            out.vcap.extend_from_slice(&part.vcap);
            let base = out.rows.len();
            out.row_start
                .extend(part.row_start[..part.intervals()].iter().map(|i| i + base));
            out.rows.extend_from_slice(&part.rows);
        }
        out.row_start.push(out.rows.len());
        out
    }

    /// Builds the grid with about `intervals` uniform intervals on a path of positive length.
    pub fn new(
        path: &JointPath,
        limits: &Limits,
        intervals: usize,
    ) -> Result<Self, TimescaleError> {
        if intervals < 2 {
            return Err(TimescaleError::InvalidOption {
                name: "grid_points",
                reason: format!("{intervals} intervals; need at least 2"),
            });
        }
        let len = path.length();
        let h = len / intervals as f64;
        let mut s: Vec<f64> = vec![0.0];
        let mut span: Vec<usize> = Vec::new();
        for (i, sp) in path.spans().iter().enumerate() {
            let mut n = (sp.len / h).round().max(1.0);
            if let Some(r) = sp.radius() {
                n = n.max((sp.len / r / MAX_ARC_STEP).ceil());
            }
            let n = n as usize;
            for m in 1..=n {
                s.push(if m == n {
                    sp.s0 + sp.len
                } else {
                    sp.s0 + sp.len * m as f64 / n as f64
                });
                span.push(i);
            }
        }
        let k_int = s.len() - 1;
        let mut vcap = vec![f64::INFINITY; k_int + 1];
        let mut rows = Vec::new();
        let mut row_start = Vec::with_capacity(k_int + 1);
        for k in 0..k_int {
            row_start.push(rows.len());
            let is_line = path.spans()[span[k]].is_line();
            for (end, sk) in [(0usize, s[k]), (1, s[k + 1])] {
                let p = path.eval_in(span[k], sk);
                for j in 0..limits.len() {
                    let dq = p.dq[j];
                    if dq != 0.0 {
                        let cap = (limits.vmax[j] / dq).powi(2);
                        vcap[k + end] = vcap[k + end].min(cap);
                    }
                }
                if is_line {
                    // q″ = 0: the joints' rows are parallel; only the tightest matters.
                    if end == 0 {
                        let c = (0..limits.len())
                            .map(|j| (p.dq[j] / limits.amax[j]).abs())
                            .fold(0.0, f64::max);
                        for sign in [1.0, -1.0] {
                            rows.push(Row {
                                b0: 0.0,
                                b1: 0.0,
                                a: sign * c,
                                ub: 1.0,
                            });
                        }
                    }
                    continue;
                }
                for j in 0..limits.len() {
                    let (dq, ddq) = (p.dq[j] / limits.amax[j], p.ddq[j] / limits.amax[j]);
                    if dq == 0.0 && ddq == 0.0 {
                        continue;
                    }
                    for sign in [1.0, -1.0] {
                        let (cb0, cb1) = if end == 0 { (ddq, 0.0) } else { (0.0, ddq) };
                        rows.push(Row {
                            b0: sign * cb0,
                            b1: sign * cb1,
                            a: sign * dq,
                            ub: 1.0,
                        });
                    }
                }
            }
        }
        row_start.push(rows.len());
        vcap[0] = 0.0;
        vcap[k_int] = 0.0;
        for &stop in path.stops() {
            let k = s.partition_point(|&x| x < stop - 1e-12 * len.max(1.0));
            if let Some(v) = vcap.get_mut(k) {
                *v = 0.0;
            }
        }
        Ok(Self {
            s,
            span,
            vcap,
            rows,
            row_start,
        })
    }
}
