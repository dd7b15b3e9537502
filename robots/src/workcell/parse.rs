//! Reading TOML values with key paths in every error.

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use toml::{Table, Value};

use crate::RobotsError;
use crate::model::{ShapeGeometry, ShapeModel};

/// Error factory for one workcell file.
pub(crate) struct Keys<'a> {
    pub file: &'a str,
}

impl Keys<'_> {
    pub fn err(&self, key: &str, message: impl Into<String>) -> RobotsError {
        RobotsError::Workcell {
            file: self.file.to_string(),
            key: key.to_string(),
            message: message.into(),
        }
    }

    /// Rejects keys of `t` not in `allowed` (catches typos such as `hme`).
    pub fn only(&self, t: &Table, path: &str, allowed: &[&str]) -> Result<(), RobotsError> {
        for k in t.keys() {
            if !allowed.contains(&k.as_str()) {
                return Err(self.err(
                    &join(path, k),
                    format!("unknown key (expected one of: {})", allowed.join(", ")),
                ));
            }
        }
        Ok(())
    }

    pub fn get<'v>(&self, t: &'v Table, path: &str, key: &str) -> Result<&'v Value, RobotsError> {
        t.get(key)
            .ok_or_else(|| self.err(&join(path, key), "missing"))
    }

    pub fn string(&self, t: &Table, path: &str, key: &str) -> Result<String, RobotsError> {
        match self.get(t, path, key)? {
            Value::String(s) if !s.trim().is_empty() => Ok(s.clone()),
            Value::String(_) => Err(self.err(&join(path, key), "must not be empty")),
            other => Err(self.err(
                &join(path, key),
                format!("expected a string, found {}", other.type_str()),
            )),
        }
    }

    pub fn table<'v>(&self, v: &'v Value, path: &str) -> Result<&'v Table, RobotsError> {
        v.as_table()
            .ok_or_else(|| self.err(path, format!("expected a table, found {}", v.type_str())))
    }

    pub fn number(&self, v: &Value, path: &str) -> Result<f64, RobotsError> {
        let x = match v {
            Value::Float(f) => *f,
            Value::Integer(i) => *i as f64,
            other => {
                return Err(self.err(
                    path,
                    format!("expected a number, found {}", other.type_str()),
                ));
            }
        };
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.err(path, "must be finite"))
        }
    }

    pub fn positive(&self, v: &Value, path: &str) -> Result<f64, RobotsError> {
        let x = self.number(v, path)?;
        if x > 0.0 {
            Ok(x)
        } else {
            Err(self.err(path, format!("{x} must be positive")))
        }
    }

    pub fn numbers(
        &self,
        v: &Value,
        path: &str,
        len: Option<usize>,
    ) -> Result<Vec<f64>, RobotsError> {
        let arr = v.as_array().ok_or_else(|| {
            self.err(
                path,
                format!("expected an array of numbers, found {}", v.type_str()),
            )
        })?;
        if let Some(n) = len {
            if arr.len() != n {
                return Err(self.err(path, format!("{} values, expected {n}", arr.len())));
            }
        }
        arr.iter()
            .enumerate()
            .map(|(i, x)| self.number(x, &format!("{path}[{i}]")))
            .collect()
    }

    /// A pose `{ p = [x, y, z], q = [x, y, z, w] }`, or with `rpy = [r, p, y]` (radians) or
    /// `rpy_deg` instead of `q`; `p` defaults to zero, the rotation to identity.
    pub fn pose(&self, v: &Value, path: &str) -> Result<Isometry3<f64>, RobotsError> {
        let t = self.table(v, path)?;
        self.only(t, path, &["p", "q", "rpy", "rpy_deg"])?;
        let p = match t.get("p") {
            Some(v) => self.numbers(v, &join(path, "p"), Some(3))?,
            None => vec![0.0; 3],
        };
        let given: Vec<&str> = ["q", "rpy", "rpy_deg"]
            .into_iter()
            .filter(|k| t.contains_key(*k))
            .collect();
        if given.len() > 1 {
            return Err(self.err(
                path,
                format!(
                    "give one of q, rpy, rpy_deg (found {})",
                    given.join(" and ")
                ),
            ));
        }
        let rotation = if let Some(v) = t.get("q") {
            let q = self.numbers(v, &join(path, "q"), Some(4))?;
            let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
            if (n - 1.0).abs() > 1e-2 {
                return Err(self.err(
                    &join(path, "q"),
                    format!("quaternion has norm {n:.4}, expected 1"),
                ));
            }
            UnitQuaternion::from_quaternion(Quaternion::new(q[3], q[0], q[1], q[2]))
        } else if let Some(v) = t.get("rpy") {
            let r = self.numbers(v, &join(path, "rpy"), Some(3))?;
            UnitQuaternion::from_euler_angles(r[0], r[1], r[2])
        } else if let Some(v) = t.get("rpy_deg") {
            let r = self.numbers(v, &join(path, "rpy_deg"), Some(3))?;
            let d = std::f64::consts::PI / 180.0;
            UnitQuaternion::from_euler_angles(r[0] * d, r[1] * d, r[2] * d)
        } else {
            UnitQuaternion::identity()
        };
        Ok(Isometry3::from_parts(
            Translation3::new(p[0], p[1], p[2]),
            rotation,
        ))
    }

    /// A shape: exactly one of `box = [sx, sy, sz]` (full sizes), `cylinder = { radius, length }`,
    /// `capsule = { radius, length }` (length between cap centres), `sphere = { radius }`; and an
    /// optional `pose`. Other keys of `t` must be listed in `extra`.
    pub fn shape(&self, t: &Table, path: &str, extra: &[&str]) -> Result<ShapeModel, RobotsError> {
        let mut allowed = vec!["box", "cylinder", "capsule", "sphere", "pose"];
        allowed.extend_from_slice(extra);
        self.only(t, path, &allowed)?;
        let kinds: Vec<&str> = ["box", "cylinder", "capsule", "sphere"]
            .into_iter()
            .filter(|k| t.contains_key(*k))
            .collect();
        let [kind] = kinds.as_slice() else {
            return Err(self.err(
                path,
                format!(
                    "give exactly one of box, cylinder, capsule, sphere (found {})",
                    kinds.len()
                ),
            ));
        };
        let kp = join(path, kind);
        let v = &t[*kind];
        let radius_length = |v: &Value| -> Result<(f64, f64), RobotsError> {
            let s = self.table(v, &kp)?;
            self.only(s, &kp, &["radius", "length"])?;
            Ok((
                self.positive(self.get(s, &kp, "radius")?, &join(&kp, "radius"))?,
                self.positive(self.get(s, &kp, "length")?, &join(&kp, "length"))?,
            ))
        };
        let geometry = match *kind {
            "box" => {
                let s = self.numbers(v, &kp, Some(3))?;
                for (i, x) in s.iter().enumerate() {
                    if *x <= 0.0 {
                        return Err(self.err(&format!("{kp}[{i}]"), "must be positive"));
                    }
                }
                ShapeGeometry::Box {
                    half_extents: [s[0] / 2.0, s[1] / 2.0, s[2] / 2.0],
                }
            }
            "cylinder" => {
                let (radius, length) = radius_length(v)?;
                ShapeGeometry::Cylinder {
                    half_length: length / 2.0,
                    radius,
                }
            }
            "capsule" => {
                let (radius, length) = radius_length(v)?;
                ShapeGeometry::Capsule {
                    half_length: length / 2.0,
                    radius,
                }
            }
            _ => {
                let s = self.table(v, &kp)?;
                self.only(s, &kp, &["radius"])?;
                ShapeGeometry::Sphere {
                    radius: self.positive(self.get(s, &kp, "radius")?, &join(&kp, "radius"))?,
                }
            }
        };
        let body_from_shape = match t.get("pose") {
            Some(v) => self.pose(v, &join(path, "pose"))?,
            None => Isometry3::identity(),
        };
        Ok(ShapeModel {
            body_from_shape,
            geometry,
        })
    }
}

pub(crate) fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else if key.contains(' ') {
        format!("{path}.\"{key}\"")
    } else {
        format!("{path}.{key}")
    }
}
