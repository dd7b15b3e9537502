//! Numeric IK: damped least squares with joint-limit clamping and seeded random restarts.

use nalgebra::{Isometry3, Matrix6, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::pose_error;
use crate::model::Chain;

const MAX_ITERATIONS: usize = 80;

/// One Levenberg–Marquardt descent from `start` towards `base_from_flange`. Returns the
/// configuration when both position and rotation errors drop below `tolerance`.
pub fn descend(
    chain: &Chain,
    base_from_flange: &Isometry3<f64>,
    start: &[f64],
    tolerance: f64,
) -> Option<Vec<f64>> {
    let n = chain.dof();
    let mut q = start.to_vec();
    for (v, j) in q.iter_mut().zip(&chain.joints) {
        *v = v.clamp(j.limits.lower, j.limits.upper);
    }
    let identity = Isometry3::identity();
    let mut lambda: f64 = 1e-3;
    let mut last = f64::INFINITY;
    for _ in 0..MAX_ITERATIONS {
        let (current, jac) = chain.jacobian(&q, &identity);
        let e: Vector6<f64> = pose_error(&current, base_from_flange);
        let ep = e.fixed_rows::<3>(0).norm();
        let er = e.fixed_rows::<3>(3).norm();
        if ep <= tolerance && er <= tolerance {
            return Some(q);
        }
        let norm = e.norm();
        lambda = if norm < last {
            (lambda * 0.5).max(1e-9)
        } else {
            (lambda * 4.0).min(1.0)
        };
        last = norm;
        let jjt: Matrix6<f64> = &jac * jac.transpose() + Matrix6::identity() * lambda;
        let y = jjt.cholesky()?.solve(&e);
        let dq = jac.transpose() * y;
        for i in 0..n {
            let l = &chain.joints[i].limits;
            q[i] = (q[i] + dq[i]).clamp(l.lower, l.upper);
        }
    }
    None
}

/// Numeric IK: a descent from `seed`, then up to `restarts` descents from random in-limit
/// configurations (a fixed-seed RNG, so results are reproducible). Returns every distinct
/// solution found (at most `want`).
pub fn solve(
    chain: &Chain,
    base_from_flange: &Isometry3<f64>,
    seed: &[f64],
    restarts: usize,
    tolerance: f64,
    want: usize,
) -> Vec<Vec<f64>> {
    let mut out: Vec<Vec<f64>> = Vec::new();
    let mut rng = ChaCha8Rng::seed_from_u64(0x1c0ffee);
    let mut start = seed.to_vec();
    for attempt in 0..=restarts {
        if attempt > 0 {
            for (v, j) in start.iter_mut().zip(&chain.joints) {
                *v = rng.random_range(j.limits.lower..=j.limits.upper);
            }
        }
        if let Some(q) = descend(chain, base_from_flange, &start, tolerance) {
            let dup = out
                .iter()
                .any(|o| o.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-3));
            if !dup {
                out.push(q);
                if out.len() >= want {
                    break;
                }
            }
        }
    }
    out
}
