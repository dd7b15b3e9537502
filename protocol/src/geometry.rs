//! Poses as they cross the wire and appear in the CONTRACTS formats.
//!
//! A [`Pose`] is a rigid transform `parent_from_child`: a translation `p` in metres and a unit
//! quaternion `q = [x, y, z, w]`. Maths beyond composition lives in `robots` (nalgebra);
//! this module only carries, validates and composes.

use serde::{Deserialize, Serialize};

/// A rigid transform `parent_from_child`: position `p` (metres) and unit quaternion
/// `q = [x, y, z, w]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct Pose {
    /// Translation of the child origin, expressed in the parent frame (metres).
    pub p: [f64; 3],
    /// Rotation parent_from_child as a quaternion `[x, y, z, w]`.
    pub q: [f64; 4],
}

/// Tolerance on `|q| - 1` accepted by [`Pose::validate`] (recorders round to ~3 decimals).
pub const QUATERNION_NORM_TOLERANCE: f64 = 1e-2;

impl Default for Pose {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Pose {
    /// The identity transform.
    pub const IDENTITY: Pose = Pose {
        p: [0.0, 0.0, 0.0],
        q: [0.0, 0.0, 0.0, 1.0],
    };

    /// A pure translation.
    pub fn from_translation(p: [f64; 3]) -> Self {
        Pose {
            p,
            q: [0.0, 0.0, 0.0, 1.0],
        }
    }

    /// A rotation of `angle` radians about the z axis, then translated by `p`.
    pub fn from_xyz_yaw(p: [f64; 3], yaw: f64) -> Self {
        let (s, c) = (yaw / 2.0).sin_cos();
        Pose {
            p,
            q: [0.0, 0.0, s, c],
        }
    }

    /// Checks that every number is finite and the quaternion has (nearly) unit norm.
    /// Returns a short description of what is wrong.
    pub fn validate(&self) -> Result<(), String> {
        if let Some(i) = self.p.iter().position(|v| !v.is_finite()) {
            return Err(format!("p[{i}] is not a finite number"));
        }
        if let Some(i) = self.q.iter().position(|v| !v.is_finite()) {
            return Err(format!("q[{i}] is not a finite number"));
        }
        let n = self.q.iter().map(|v| v * v).sum::<f64>().sqrt();
        if (n - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
            return Err(format!("quaternion q has norm {n:.4}, expected 1"));
        }
        Ok(())
    }

    /// The same pose with its quaternion scaled to unit norm (and `w >= 0`).
    pub fn normalized(&self) -> Pose {
        let n = self.q.iter().map(|v| v * v).sum::<f64>().sqrt();
        let s = if self.q[3] < 0.0 { -1.0 / n } else { 1.0 / n };
        Pose {
            p: self.p,
            q: [self.q[0] * s, self.q[1] * s, self.q[2] * s, self.q[3] * s],
        }
    }

    /// Rotates a vector by this pose's rotation.
    pub fn rotate(&self, v: [f64; 3]) -> [f64; 3] {
        let [x, y, z, w] = self.q;
        // t = 2 * cross(q.xyz, v); v' = v + w t + cross(q.xyz, t)
        let t = [
            2.0 * (y * v[2] - z * v[1]),
            2.0 * (z * v[0] - x * v[2]),
            2.0 * (x * v[1] - y * v[0]),
        ];
        [
            v[0] + w * t[0] + (y * t[2] - z * t[1]),
            v[1] + w * t[1] + (z * t[0] - x * t[2]),
            v[2] + w * t[2] + (x * t[1] - y * t[0]),
        ]
    }

    /// Applies the transform to a point: `parent_point = self * child_point`.
    pub fn transform_point(&self, v: [f64; 3]) -> [f64; 3] {
        let r = self.rotate(v);
        [r[0] + self.p[0], r[1] + self.p[1], r[2] + self.p[2]]
    }

    /// Composition: `a_from_c = a_from_b.compose(&b_from_c)`.
    pub fn compose(&self, b_from_c: &Pose) -> Pose {
        let [x1, y1, z1, w1] = self.q;
        let [x2, y2, z2, w2] = b_from_c.q;
        let q = [
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        ];
        Pose {
            p: self.transform_point(b_from_c.p),
            q,
        }
    }

    /// The inverse transform: `child_from_parent`.
    pub fn inverse(&self) -> Pose {
        let [x, y, z, w] = self.q;
        let inv = Pose {
            p: [0.0; 3],
            q: [-x, -y, -z, w],
        };
        let p = inv.rotate(self.p);
        Pose {
            p: [-p[0], -p[1], -p[2]],
            q: inv.q,
        }
    }

    /// Euclidean distance between the two origins (metres).
    pub fn distance(&self, other: &Pose) -> f64 {
        let d = [
            self.p[0] - other.p[0],
            self.p[1] - other.p[1],
            self.p[2] - other.p[2],
        ];
        (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
    }

    /// Rotation angle between the two orientations (radians, in `[0, π]`).
    pub fn angle_to(&self, other: &Pose) -> f64 {
        let dot: f64 = self.q.iter().zip(other.q.iter()).map(|(a, b)| a * b).sum();
        2.0 * dot.abs().min(1.0).acos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &Pose, b: &Pose) -> bool {
        a.distance(b) < 1e-9 && a.angle_to(b) < 1e-6
    }

    #[test]
    fn compose_with_inverse_is_identity() {
        let a = Pose::from_xyz_yaw([0.3, -0.2, 0.1], 0.7);
        let b = Pose {
            p: [0.1, 0.2, 0.3],
            q: [0.1, 0.2, 0.3, 0.927_361_849_549_570_3],
        }
        .normalized();
        assert!(close(&a.compose(&a.inverse()), &Pose::IDENTITY));
        assert!(close(&b.inverse().compose(&b), &Pose::IDENTITY));
        let ab = a.compose(&b);
        assert!(close(&ab.compose(&b.inverse()), &a));
    }

    #[test]
    fn yaw_rotates_x_to_y() {
        let r = Pose::from_xyz_yaw([0.0; 3], std::f64::consts::FRAC_PI_2);
        let v = r.rotate([1.0, 0.0, 0.0]);
        assert!((v[0]).abs() < 1e-12 && (v[1] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn validate_names_the_bad_component() {
        let mut p = Pose::IDENTITY;
        p.p[1] = f64::NAN;
        assert!(p.validate().unwrap_err().contains("p[1]"));
        let q = Pose {
            p: [0.0; 3],
            q: [0.0, 0.0, 0.0, 2.0],
        };
        assert!(q.validate().unwrap_err().contains("norm"));
    }
}
