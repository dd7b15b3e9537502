//! A time-scaling `s(t)` of a path: its profile `b = ṡ²` on the grid, its certification
//! against the continuous limits, and sampling into trajectory points.
//!
//! **Certification.** The optimisation enforces the limits at grid points only. On
//! straight pieces that is exact (`q̈ = q′a` is constant per interval and `b` is linear).
//! On blend arcs the constraint functions vary inside an interval, so each arc interval
//! is evaluated at sub-points and bounded in between by the second-derivative bound
//! `max f ≤ max(f at ends) + h²/8 · sup|f″|` (with `sup|f″|` from the arc's radius). If the
//! bound exceeds a limit by the factor ρ, the whole motion is slowed uniformly by
//! `λ = max(ρ_v, √ρ_a) ≥ 1` (time `×λ`, velocities `/λ`, accelerations `/λ²`). The
//! resulting trajectory respects the limits at every instant, not just at samples.

use super::path::JointPath;
use super::{Limits, TimescaleError};
use duet_protocol::{Trajectory, TrajectoryPoint};

/// Target relative length of a certification sub-interval on an arc (`h / r`).
const SUB_STEP: f64 = 0.05;
/// At most this many certification sub-intervals per grid interval.
const MAX_SUB: usize = 64;

/// A time-scaling of a [`JointPath`]: when the arm is where along the path.
#[derive(Debug, Clone)]
pub struct Scaling {
    path: JointPath,
    joint_names: Vec<String>,
    /// Grid points (empty for a zero-length path).
    s: Vec<f64>,
    /// `ṡ²` at grid points (before the stretch).
    b: Vec<f64>,
    /// Span of the path containing each interval.
    span: Vec<usize>,
    /// Cumulative unstretched time at grid points.
    tau: Vec<f64>,
    /// Uniform time stretch `λ ≥ 1` applied to the profile.
    stretch: f64,
    /// Rest time for a zero-length path (s).
    hold: f64,
}

impl Scaling {
    /// A scaling that stays at the path's start for `hold` seconds (zero-length paths).
    pub(crate) fn at_rest(path: &JointPath, limits: &Limits, hold: f64) -> Self {
        Self {
            path: path.clone(),
            joint_names: limits.joint_names.clone(),
            s: Vec::new(),
            b: Vec::new(),
            span: Vec::new(),
            tau: Vec::new(),
            stretch: 1.0,
            hold,
        }
    }

    /// Builds and certifies a scaling from `b` on grid `s` (spans per interval).
    pub(crate) fn from_profile(
        path: &JointPath,
        limits: &Limits,
        s: Vec<f64>,
        span: Vec<usize>,
        mut b: Vec<f64>,
    ) -> Result<Self, TimescaleError> {
        let n = s.len();
        for v in &mut b {
            *v = v.max(0.0);
        }
        b[0] = 0.0;
        b[n - 1] = 0.0;
        let mut tau = Vec::with_capacity(n);
        tau.push(0.0);
        for k in 0..n - 1 {
            let den = b[k].sqrt() + b[k + 1].sqrt();
            let ds = s[k + 1] - s[k];
            if den <= 0.0 || !den.is_finite() {
                return Err(TimescaleError::Infeasible {
                    reason: format!(
                        "the speed profile is zero on [{:.6}, {:.6}] of the path",
                        s[k],
                        s[k + 1]
                    ),
                });
            }
            tau.push(tau[k] + 2.0 * ds / den);
        }
        let mut scaling = Self {
            path: path.clone(),
            joint_names: limits.joint_names.clone(),
            s,
            b,
            span,
            tau,
            stretch: 1.0,
            hold: 0.0,
        };
        scaling.stretch = scaling.certify(limits);
        Ok(scaling)
    }

    /// Total duration (s).
    pub fn duration(&self) -> f64 {
        match self.tau.last() {
            Some(t) => t * self.stretch,
            None => self.hold,
        }
    }

    /// The uniform slow-down applied by certification or by fitting (≥ 1).
    pub fn stretch(&self) -> f64 {
        self.stretch
    }

    /// The path this scaling moves along.
    pub fn path(&self) -> &JointPath {
        &self.path
    }

    /// Number of grid points of the underlying profile (0 for a zero-length path).
    pub fn grid_len(&self) -> usize {
        self.s.len()
    }

    /// Slows the whole motion uniformly so it lasts `duration` (never shortens it):
    /// velocities scale by `1/λ`, accelerations by `1/λ²`, so every limit still holds.
    pub fn stretch_to(&mut self, duration: f64) {
        match self.tau.last() {
            Some(&t) if t > 0.0 => self.stretch = self.stretch.max(duration / t),
            _ => self.hold = duration,
        }
    }

    fn ak(&self, k: usize) -> f64 {
        (self.b[k + 1] - self.b[k]) / (2.0 * (self.s[k + 1] - self.s[k]))
    }

    /// The uniform slow-down `λ ≥ 1` that makes the continuous motion respect the limits.
    fn certify(&self, limits: &Limits) -> f64 {
        let mut rho_v: f64 = 0.0; // max of q̇²/vmax²
        let mut rho_a: f64 = 0.0; // max of |q̈|/amax
        for k in 0..self.s.len() - 1 {
            let a = self.ak(k);
            let (s0, s1) = (self.s[k], self.s[k + 1]);
            let span = &self.path.spans()[self.span[k]];
            let r = span.radius();
            let sub = match r {
                None => 1,
                Some(r) => ((s1 - s0) / (SUB_STEP * r))
                    .ceil()
                    .clamp(2.0, MAX_SUB as f64) as usize,
            };
            let h = (s1 - s0) / sub as f64;
            let bmax = self.b[k].max(self.b[k + 1]);
            let mut prev: Option<(Vec<f64>, Vec<f64>)> = None;
            for i in 0..=sub {
                let u = h * i as f64;
                let bs = (self.b[k] + 2.0 * a * u).max(0.0);
                let p = self.path.eval_in(self.span[k], s0 + u);
                let f: Vec<f64> = p.dq.iter().map(|d| d * d * bs).collect();
                let g: Vec<f64> =
                    p.dq.iter()
                        .zip(&p.ddq)
                        .map(|(d, dd)| (d * a + dd * bs).abs())
                        .collect();
                if let Some((pf, pg)) = &prev {
                    for j in 0..limits.len() {
                        let (mut fv, mut gv) = (f[j].max(pf[j]), g[j].max(pg[j]));
                        if let Some(r) = r {
                            let m = span.arc_weight(j);
                            let mv = 4.0 * m * m * bmax / (r * r) + 8.0 * m * m * a.abs() / r;
                            let ma = m * (5.0 * a.abs() / (r * r) + bmax / (r * r * r));
                            fv += h * h / 8.0 * mv;
                            gv += h * h / 8.0 * ma;
                        }
                        rho_v = rho_v.max(fv / (limits.vmax[j] * limits.vmax[j]));
                        rho_a = rho_a.max(gv / limits.amax[j]);
                    }
                }
                prev = Some((f, g));
            }
        }
        1f64.max(rho_v.sqrt()).max(rho_a.sqrt())
    }

    /// The grid interval `k` the motion is in at time `t` (clamped to `[0, duration]`) and
    /// its arc length there; `None` for a zero-length path.
    fn locate(&self, t: f64) -> Option<(usize, f64)> {
        let last = self.s.len().checked_sub(2)?;
        let tau = (t / self.stretch).clamp(0.0, self.tau[self.tau.len() - 1]);
        let k = self
            .tau
            .partition_point(|&x| x <= tau)
            .saturating_sub(1)
            .min(last);
        let local = tau - self.tau[k];
        let (s0, s1) = (self.s[k], self.s[k + 1]);
        let s = (s0 + self.b[k].sqrt() * local + 0.5 * self.ak(k) * local * local).clamp(s0, s1);
        Some((k, s))
    }

    /// Where along the path (arc length) the motion is at time `t` (clamped to
    /// `[0, duration]`).
    pub fn arc_at(&self, t: f64) -> f64 {
        self.locate(t).map_or(0.0, |(_, s)| s)
    }

    /// The state `(q, q̇, q̈)` at time `t` (clamped to `[0, duration]`).
    pub fn state(&self, t: f64) -> TrajectoryPoint {
        let Some((k, s)) = self.locate(t) else {
            let dof = self.path.dof();
            return TrajectoryPoint {
                t,
                q: self.path.position(0.0),
                qd: vec![0.0; dof],
                qdd: vec![0.0; dof],
            };
        };
        let lam = self.stretch;
        let a = self.ak(k);
        let s0 = self.s[k];
        let bs = (self.b[k] + 2.0 * a * (s - s0)).max(0.0);
        let sd = bs.sqrt();
        let p = self.path.eval_in(self.span[k], s);
        TrajectoryPoint {
            t,
            q: p.q,
            qd: p.dq.iter().map(|d| d * sd / lam).collect(),
            qdd: p
                .dq
                .iter()
                .zip(&p.ddq)
                .map(|(d, dd)| (d * a + dd * bs) / (lam * lam))
                .collect(),
        }
    }

    /// Samples at equal steps of at most `dt` seconds from `t = 0` to `duration()` inclusive
    /// (times relative to the motion's start; see [`Scaling::trajectory`] to offset them).
    pub fn sample(&self, dt: f64) -> Result<Vec<TrajectoryPoint>, TimescaleError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(TimescaleError::InvalidOption {
                name: "dt",
                reason: format!("sample step {dt} must be positive and finite"),
            });
        }
        let total = self.duration();
        let steps = (total / dt).ceil().max(0.0) as usize;
        if steps == 0 {
            return Ok(vec![self.state(0.0)]);
        }
        Ok((0..=steps)
            .map(|i| {
                let t = if i == steps {
                    total
                } else {
                    total * i as f64 / steps as f64
                };
                self.state(t)
            })
            .collect())
    }

    /// A [`Trajectory`] sampled every ≤ `dt` seconds, with times offset by `t0` seconds.
    pub fn trajectory(&self, t0: f64, dt: f64) -> Result<Trajectory, TimescaleError> {
        let mut points = self.sample(dt)?;
        for p in &mut points {
            p.t += t0;
        }
        Ok(Trajectory {
            joint_names: self.joint_names.clone(),
            points,
        })
    }
}
