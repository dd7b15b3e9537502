//! Per-joint speed and acceleration limits the time-scaling respects.

use super::TimescaleError;

/// Symmetric per-joint limits: `|q̇_j| ≤ vmax[j]`, `|q̈_j| ≤ amax[j]` (rad/s, rad/s²).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Limits {
    /// Joint names, in the order of the path's coordinates.
    pub joint_names: Vec<String>,
    /// Velocity limits (rad/s), positive.
    pub vmax: Vec<f64>,
    /// Acceleration limits (rad/s²), positive.
    pub amax: Vec<f64>,
}

/// iiwa 14 R820 maximum joint speeds (deg/s), from KUKA's data sheet.
pub const IIWA14_VMAX_DEG: [f64; 7] = [85.0, 85.0, 100.0, 75.0, 130.0, 135.0, 135.0];

/// Acceleration limits chosen for the iiwa 14 (deg/s²).
///
/// KUKA publishes no joint acceleration limits. These are conservative values for a
/// loaded arm: the heavy proximal joints A1–A4 reach full speed in about 0.5 s
/// (170–200 deg/s²), the wrist joints A5–A7 in about 0.4 s (300–340 deg/s²).
pub const IIWA14_AMAX_DEG: [f64; 7] = [170.0, 170.0, 200.0, 150.0, 325.0, 340.0, 340.0];

impl Limits {
    /// Builds limits, checking lengths agree and every limit is positive and finite.
    pub fn new(
        joint_names: Vec<String>,
        vmax: Vec<f64>,
        amax: Vec<f64>,
    ) -> Result<Self, TimescaleError> {
        let limits = Self {
            joint_names,
            vmax,
            amax,
        };
        limits.validate()?;
        Ok(limits)
    }

    /// The iiwa 14 R820 limits ([`IIWA14_VMAX_DEG`], [`IIWA14_AMAX_DEG`]) in rad, joints `A1`…`A7`
    /// prefixed by `prefix` (e.g. `"left_"`).
    pub fn iiwa14(prefix: &str) -> Self {
        Self {
            joint_names: (1..=7).map(|i| format!("{prefix}A{i}")).collect(),
            vmax: IIWA14_VMAX_DEG.iter().map(|d| d.to_radians()).collect(),
            amax: IIWA14_AMAX_DEG.iter().map(|d| d.to_radians()).collect(),
        }
    }

    /// Number of joints.
    pub fn len(&self) -> usize {
        self.vmax.len()
    }

    /// True when there are no joints.
    pub fn is_empty(&self) -> bool {
        self.vmax.is_empty()
    }

    /// Checks lengths agree and every limit is a positive finite number.
    pub fn validate(&self) -> Result<(), TimescaleError> {
        let n = self.joint_names.len();
        if self.vmax.len() != n || self.amax.len() != n || n == 0 {
            return Err(TimescaleError::InvalidLimits {
                reason: format!(
                    "{n} joint names, {} vmax, {} amax (need equal and > 0)",
                    self.vmax.len(),
                    self.amax.len()
                ),
            });
        }
        for j in 0..n {
            for (what, v) in [("vmax", self.vmax[j]), ("amax", self.amax[j])] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(TimescaleError::InvalidLimits {
                        reason: format!(
                            "joint {}: {what} = {v} is not a positive finite number",
                            self.joint_names[j]
                        ),
                    });
                }
            }
        }
        Ok(())
    }
}
