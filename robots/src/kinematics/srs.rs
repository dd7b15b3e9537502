//! Closed-form IK for spherical–revolute–spherical 7-DoF arms, parametrised by the arm angle.
//!
//! Canonical frame `C`: origin at the shoulder point S (where axes 1–3 meet), z along axis 1
//! in the zero pose, y along axis 2. In the zero pose the arm lies on the z line: elbow E at
//! `S + d_se z`, wrist W at `E + d_ew z`; odd axes are ±z, even axes ±y. With θᵢ = sᵢ qᵢ (sᵢ the
//! axis sign) the rotation is `R_all = Rz(θ1) Ry(θ2) Rz(θ3) Ry(θ4) Rz(θ5) Ry(θ6) Rz(θ7)` and
//! `W − S = Rz Ry Rz (θ1..3) · (d_se z + Ry(θ4) d_ew z)`.
//!
//! Given the flange pose: W follows from the flange offset; |SW| fixes θ4 up to sign (law of
//! cosines); the reference shoulder (θ3 = 0) puts the elbow in the vertical plane through SW;
//! the arm angle ψ rotates that shoulder about SW, `R_03 = Rot(SW, ψ) R_03°`; a Z-Y-Z
//! decomposition of `R_03` and of `R_47 = (R_03 Ry(θ4))ᵀ R_all` gives two branches each.

use nalgebra::{Isometry3, Matrix3, Rotation3, Unit, Vector3};

use crate::model::Chain;

const GEOMETRY_TOLERANCE: f64 = 1e-6;

/// The SRS structure of a chain, detected from its zero pose.
#[derive(Debug, Clone)]
pub struct SrsGeometry {
    /// Rotation base_from_c.
    base_from_c: Matrix3<f64>,
    /// Shoulder point in the base frame.
    shoulder: Vector3<f64>,
    d_se: f64,
    d_ew: f64,
    /// Wrist-to-flange vector in the zero pose, in C.
    w_to_flange: Vector3<f64>,
    /// Flange rotation in C at the zero pose.
    c_from_flange0: Matrix3<f64>,
    /// Axis signs sᵢ (θᵢ = sᵢ qᵢ).
    signs: [f64; 7],
}

fn rz(t: f64) -> Matrix3<f64> {
    let (s, c) = t.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

fn ry(t: f64) -> Matrix3<f64> {
    let (s, c) = t.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// Z-Y-Z decomposition `r = Rz(a) Ry(b) Rz(c)`, branch `sign = ±1` (sign of sin b).
/// Nearly singular cases (|sin b| < 1e-10) are reported by [`is_singular`].
fn zyz(r: &Matrix3<f64>, sign: f64) -> [f64; 3] {
    let sb = (r[(0, 2)] * r[(0, 2)] + r[(1, 2)] * r[(1, 2)]).sqrt();
    let b = (sign * sb).atan2(r[(2, 2)]);
    if sb < 1e-10 {
        // Singular: only a + c (or a − c) is defined; put it all on c.
        let c = r[(1, 0)].atan2(r[(0, 0)]);
        return [0.0, b, if r[(2, 2)] > 0.0 { c } else { -c }];
    }
    let a = (sign * r[(1, 2)]).atan2(sign * r[(0, 2)]);
    let c = (sign * r[(2, 1)]).atan2(-sign * r[(2, 0)]);
    [a, b, c]
}

impl SrsGeometry {
    /// Detects the SRS structure; `None` when the chain does not have it (then only the
    /// numeric solver is used).
    pub fn detect(chain: &Chain) -> Option<SrsGeometry> {
        if chain.dof() != 7 {
            return None;
        }
        let zero = vec![0.0; 7];
        let mut frames = Vec::new();
        let base_from_flange0 = chain.joint_frames(&zero, &mut frames);
        let axes: Vec<Vector3<f64>> = frames
            .iter()
            .zip(&chain.joints)
            .map(|(f, j)| f.rotation * j.axis.into_inner())
            .collect();
        let points: Vec<Vector3<f64>> = frames.iter().map(|f| f.translation.vector).collect();
        let z = axes[0];
        let y = axes[1];
        if z.dot(&y).abs() > GEOMETRY_TOLERANCE {
            return None;
        }
        let x = y.cross(&z);
        let base_from_c = Matrix3::from_columns(&[x, y, z]);
        // Shoulder: point on line 0 nearest to joint 1's origin.
        let shoulder = points[0] + z * (points[1] - points[0]).dot(&z);
        let off_z_line = |p: &Vector3<f64>| {
            let d = p - shoulder;
            (d - z * d.dot(&z)).norm()
        };
        let mut signs = [0.0; 7];
        for i in 0..7 {
            let want = if i % 2 == 0 { z } else { y };
            let s = axes[i].dot(&want);
            if (s.abs() - 1.0).abs() > GEOMETRY_TOLERANCE {
                return None;
            }
            signs[i] = s.signum();
            if off_z_line(&points[i]) > GEOMETRY_TOLERANCE {
                return None;
            }
        }
        let height = |p: &Vector3<f64>| (p - shoulder).dot(&z);
        // Axis 2 (index 1) through S; axes 4 and 6 (index 3, 5) mark E and W.
        if height(&points[1]).abs() > GEOMETRY_TOLERANCE {
            return None;
        }
        let d_se = height(&points[3]);
        let d_ew = height(&points[5]) - d_se;
        if d_se <= 1e-3 || d_ew <= 1e-3 {
            return None;
        }
        let wrist = shoulder + z * (d_se + d_ew);
        let c_from_base = base_from_c.transpose();
        Some(SrsGeometry {
            base_from_c,
            shoulder,
            d_se,
            d_ew,
            w_to_flange: c_from_base * (base_from_flange0.translation.vector - wrist),
            c_from_flange0: c_from_base * base_from_flange0.rotation.to_rotation_matrix().matrix(),
            signs,
        })
    }

    /// Shoulder–elbow and elbow–wrist distances.
    pub fn link_lengths(&self) -> (f64, f64) {
        (self.d_se, self.d_ew)
    }

    /// The arm angle of configuration `q` relative to the reference plane of its own wrist
    /// position (the ψ at which [`SrsGeometry::solve`] reproduces `q`'s elbow).
    pub fn arm_angle(&self, q: &[f64]) -> f64 {
        let th: Vec<f64> = (0..7).map(|i| self.signs[i] * q[i]).collect();
        let r03 = rz(th[0]) * ry(th[1]) * rz(th[2]);
        let elbow = r03 * Vector3::new(0.0, 0.0, self.d_se);
        let v = Vector3::new(
            self.d_ew * th[3].sin(),
            0.0,
            self.d_se + self.d_ew * th[3].cos(),
        );
        let sw = r03 * v;
        let r03_ref = self.reference(&sw, &v);
        let elbow_ref = r03_ref * Vector3::new(0.0, 0.0, self.d_se);
        let u = sw.normalize();
        let a = elbow_ref - u * elbow_ref.dot(&u);
        let b = elbow - u * elbow.dot(&u);
        u.dot(&a.cross(&b)).atan2(a.dot(&b))
    }

    fn reference(&self, sw: &Vector3<f64>, v: &Vector3<f64>) -> Matrix3<f64> {
        let r = (sw.x * sw.x + sw.y * sw.y).sqrt();
        let t1 = if r < 1e-12 { 0.0 } else { sw.y.atan2(sw.x) };
        let t2 = r.atan2(sw.z) - v.x.atan2(v.z);
        rz(t1) * ry(t2)
    }

    /// All closed-form solutions for `base_from_flange` at the given arm angles (radians),
    /// unfiltered by limits (angles wrapped to (−π, π]). Pushes 7-vectors into `out`, each
    /// with a flag set when a shoulder or wrist singularity made it approximate (callers verify
    /// those by forward kinematics).
    pub fn solve(
        &self,
        base_from_flange: &Isometry3<f64>,
        arm_angles: &[f64],
        out: &mut Vec<([f64; 7], bool)>,
    ) {
        let c_from_base = self.base_from_c.transpose();
        let r_target = c_from_base * base_from_flange.rotation.to_rotation_matrix().matrix();
        let p = c_from_base * (base_from_flange.translation.vector - self.shoulder);
        let r_all = r_target * self.c_from_flange0.transpose();
        let sw = p - r_all * self.w_to_flange;
        let l2 = sw.norm_squared();
        let c4 =
            (l2 - self.d_se * self.d_se - self.d_ew * self.d_ew) / (2.0 * self.d_se * self.d_ew);
        if !(-1.0 - 1e-12..=1.0 + 1e-12).contains(&c4) {
            return;
        }
        let t4a = c4.clamp(-1.0, 1.0).acos();
        let Some(u) = Unit::try_new(sw, 1e-9) else {
            return;
        };
        let elbows: &[f64] = if t4a < 1e-9 { &[0.0] } else { &[t4a, -t4a] };
        for &t4 in elbows {
            let v = Vector3::new(self.d_ew * t4.sin(), 0.0, self.d_se + self.d_ew * t4.cos());
            let r03_ref = self.reference(&sw, &v);
            let ry4 = ry(t4);
            for &psi in arm_angles {
                let r03 = Rotation3::from_axis_angle(&u, psi).matrix() * r03_ref;
                let r47 = (r03 * ry4).transpose() * r_all;
                let singular = is_singular(&r03) || is_singular(&r47);
                for s1 in [1.0, -1.0] {
                    let [t1, t2, t3] = zyz(&r03, s1);
                    for s2 in [1.0, -1.0] {
                        let [t5, t6, t7] = zyz(&r47, s2);
                        let th = [t1, t2, t3, t4, t5, t6, t7];
                        let mut q = [0.0; 7];
                        for i in 0..7 {
                            q[i] = wrap(self.signs[i] * th[i]);
                        }
                        out.push((q, singular));
                    }
                }
            }
        }
    }
}

fn is_singular(r: &Matrix3<f64>) -> bool {
    r[(0, 2)] * r[(0, 2)] + r[(1, 2)] * r[(1, 2)] < 1e-16
}

fn wrap(a: f64) -> f64 {
    let pi = std::f64::consts::PI;
    if a > pi {
        a - 2.0 * pi
    } else if a <= -pi {
        a + 2.0 * pi
    } else {
        a
    }
}
