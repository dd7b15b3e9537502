//! What the agent needs of the workcell file: arms (joint names, limits, home, base pose,
//! tool), detected frames, and the file texts for the [`WorkcellDescription`].
//!
//! The file is the fleet's workcell TOML (`name`, `world_frame`, `[[arms]]` with `name`,
//! `urdf`, `world_from_base`, `home`, `tool`; `[[obstacles]]`; `[frames]`). This module reads
//! only what the agent uses, through [`load_cell`]; the full model (kinematics, collision)
//! is `duet_robots::Workcell`'s, and `load_cell` is the one place to swap for it.

use std::collections::BTreeMap;
use std::path::Path;

use duet_protocol::messages::{ArmSummary, DetectedFrames, WorkcellDescription};
use duet_protocol::{FrameDef, Pose};
use toml::{Table, Value};

use crate::agent::AgentError;
use crate::driver::JointLimit;

/// One arm of the workcell, as the agent needs it.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmConfig {
    /// Arm name.
    pub name: String,
    /// Joint names in chain order.
    pub joint_names: Vec<String>,
    /// Joint limits, same order.
    pub limits: Vec<JointLimit>,
    /// Home configuration (rad).
    pub home: Vec<f64>,
    /// `world_from_base`.
    pub world_from_base: Pose,
    /// Tool name.
    pub tool: String,
    /// Tool capabilities.
    pub capabilities: Vec<String>,
}

/// The workcell as the agent sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct CellConfig {
    /// Workcell name.
    pub name: String,
    /// World frame name.
    pub world_frame: String,
    /// Arms, in file order.
    pub arms: Vec<ArmConfig>,
    /// Frames the detector reports (from `[frames]`), in the world frame.
    pub frames: BTreeMap<String, FrameDef>,
    /// The file's text.
    pub toml_text: String,
    /// URDF texts by the path written in the file.
    pub urdfs: BTreeMap<String, String>,
}

impl CellConfig {
    /// The arm named `name`.
    pub fn arm(&self, name: &str) -> Option<&ArmConfig> {
        self.arms.iter().find(|a| a.name == name)
    }

    /// The description published for planners elsewhere.
    pub fn description(&self) -> WorkcellDescription {
        WorkcellDescription {
            workcell: self.name.clone(),
            config_toml: self.toml_text.clone(),
            urdfs: self.urdfs.clone(),
            arms: self
                .arms
                .iter()
                .map(|a| ArmSummary {
                    name: a.name.clone(),
                    joint_names: a.joint_names.clone(),
                    world_from_base: a.world_from_base,
                    home: a.home.clone(),
                    tool: a.tool.clone(),
                    capabilities: a.capabilities.clone(),
                })
                .collect(),
        }
    }

    /// The frames the detector reports.
    pub fn detected_frames(&self) -> DetectedFrames {
        DetectedFrames {
            workcell: self.name.clone(),
            frames: self.frames.clone(),
        }
    }
}

/// Reads the workcell file at `path` (URDF paths relative to the file's folder).
pub fn load_cell(path: &Path) -> Result<CellConfig, AgentError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| AgentError::Config {
        file: file.clone(),
        key: String::new(),
        detail: e.to_string(),
    })?;
    let dir = path.parent().unwrap_or(Path::new("."));
    parse_cell(&text, &file, &|p: &str| {
        std::fs::read_to_string(dir.join(p)).map_err(|e| format!("{}: {e}", dir.join(p).display()))
    })
}

/// Parses a workcell file's text; `read_urdf` resolves the URDF paths it names.
pub fn parse_cell(
    text: &str,
    file: &str,
    read_urdf: &dyn Fn(&str) -> Result<String, String>,
) -> Result<CellConfig, AgentError> {
    let err = |key: &str, detail: String| AgentError::Config {
        file: file.to_string(),
        key: key.to_string(),
        detail,
    };
    let root: Table = text
        .parse()
        .map_err(|e: toml::de::Error| err("", e.to_string()))?;
    let string = |t: &Table, path: &str, key: &str| -> Result<String, AgentError> {
        match t.get(key) {
            Some(Value::String(s)) if !s.is_empty() => Ok(s.clone()),
            Some(_) => Err(err(&join(path, key), "expected a non-empty string".into())),
            None => Err(err(&join(path, key), "missing".into())),
        }
    };
    let name = string(&root, "", "name")?;
    let world_frame = string(&root, "", "world_frame")?;
    let arms_v = root
        .get("arms")
        .and_then(Value::as_array)
        .ok_or_else(|| err("arms", "expected an array of tables ([[arms]])".into()))?;
    let mut arms = Vec::new();
    let mut urdfs = BTreeMap::new();
    for (i, v) in arms_v.iter().enumerate() {
        let path = format!("arms[{i}]");
        let t = v
            .as_table()
            .ok_or_else(|| err(&path, "expected a table".into()))?;
        let arm_name = string(t, &path, "name")?;
        if arms.iter().any(|a: &ArmConfig| a.name == arm_name) {
            return Err(err(
                &join(&path, "name"),
                format!("arm `{arm_name}` is named twice"),
            ));
        }
        let urdf_path = string(t, &path, "urdf")?;
        let urdf_text = read_urdf(&urdf_path).map_err(|e| err(&join(&path, "urdf"), e))?;
        let limits = urdf_limits(&urdf_text).map_err(|e| err(&join(&path, "urdf"), e))?;
        let home_path = join(&path, "home");
        let home = numbers(t.get("home"), &home_path).map_err(|e| err(&home_path, e))?;
        if home.len() != limits.len() {
            return Err(err(
                &home_path,
                format!("{} values, the arm has {} joints", home.len(), limits.len()),
            ));
        }
        let base_path = join(&path, "world_from_base");
        let world_from_base =
            pose(t.get("world_from_base"), &base_path).map_err(|e| err(&base_path, e))?;
        let tool_path = join(&path, "tool");
        let tool_t = t
            .get("tool")
            .and_then(Value::as_table)
            .ok_or_else(|| err(&tool_path, "expected a table".into()))?;
        let tool = string(tool_t, &tool_path, "name")?;
        let capabilities = tool_t
            .get("capabilities")
            .and_then(Value::as_array)
            .map(|a| {
                a.iter()
                    .filter_map(|c| c.as_str().map(str::to_string))
                    .collect()
            })
            .unwrap_or_default();
        urdfs.insert(urdf_path, urdf_text);
        arms.push(ArmConfig {
            name: arm_name,
            joint_names: limits.iter().map(|l| l.name.clone()).collect(),
            limits,
            home,
            world_from_base,
            tool,
            capabilities,
        });
    }
    if arms.is_empty() {
        return Err(err("arms", "at least one arm is required".into()));
    }
    let mut frames = BTreeMap::new();
    if let Some(v) = root.get("frames") {
        let t = v
            .as_table()
            .ok_or_else(|| err("frames", "expected a table".into()))?;
        for (fname, fv) in t {
            let p = join("frames", fname);
            let pose = pose(Some(fv), &p).map_err(|e| err(&p, e))?;
            frames.insert(
                fname.clone(),
                FrameDef {
                    parent: world_frame.clone(),
                    pose,
                },
            );
        }
    }
    Ok(CellConfig {
        name,
        world_frame,
        arms,
        frames,
        toml_text: text.to_string(),
        urdfs,
    })
}

/// Non-fixed joints of a URDF, in file order, with their limits.
fn urdf_limits(text: &str) -> Result<Vec<JointLimit>, String> {
    let robot = urdf_rs::read_from_string(text).map_err(|e| format!("URDF: {e}"))?;
    let mut out = Vec::new();
    for j in &robot.joints {
        match j.joint_type {
            urdf_rs::JointType::Fixed => continue,
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Prismatic => {}
            _ => {
                return Err(format!(
                    "joint `{}`: only revolute and prismatic joints are supported",
                    j.name
                ));
            }
        }
        let usable = j.limit.velocity > 0.0 && j.limit.lower < j.limit.upper;
        if !usable {
            return Err(format!(
                "joint `{}`: limits lower={} upper={} velocity={} are not usable",
                j.name, j.limit.lower, j.limit.upper, j.limit.velocity
            ));
        }
        out.push(JointLimit {
            name: j.name.clone(),
            min: j.limit.lower,
            max: j.limit.upper,
            v_max: j.limit.velocity,
        });
    }
    if out.is_empty() {
        return Err("URDF has no movable joint".into());
    }
    Ok(out)
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

fn numbers(v: Option<&Value>, path: &str) -> Result<Vec<f64>, String> {
    let arr = v
        .and_then(Value::as_array)
        .ok_or_else(|| format!("{path}: expected an array of numbers"))?;
    arr.iter()
        .enumerate()
        .map(|(i, x)| match x {
            Value::Float(f) if f.is_finite() => Ok(*f),
            Value::Integer(n) => Ok(*n as f64),
            _ => Err(format!("{path}[{i}]: expected a finite number")),
        })
        .collect()
}

/// `{ p = [..], q = [x, y, z, w] }` or with `rpy` / `rpy_deg` (radians / degrees, roll
/// about x, then pitch about y, then yaw about z, in the fixed frame).
fn pose(v: Option<&Value>, path: &str) -> Result<Pose, String> {
    let t = v
        .and_then(Value::as_table)
        .ok_or_else(|| "expected a table { p = [x, y, z], q = [x, y, z, w] }".to_string())?;
    let p = match t.get("p") {
        Some(v) => numbers(Some(v), &join(path, "p"))?,
        None => vec![0.0; 3],
    };
    if p.len() != 3 {
        return Err(format!("p has {} values, expected 3", p.len()));
    }
    let q = if let Some(v) = t.get("q") {
        let q = numbers(Some(v), &join(path, "q"))?;
        if q.len() != 4 {
            return Err(format!("q has {} values, expected 4", q.len()));
        }
        [q[0], q[1], q[2], q[3]]
    } else if let Some(v) = t.get("rpy").or_else(|| t.get("rpy_deg")) {
        let mut r = numbers(Some(v), &join(path, "rpy"))?;
        if r.len() != 3 {
            return Err(format!("rpy has {} values, expected 3", r.len()));
        }
        if t.contains_key("rpy_deg") {
            r.iter_mut().for_each(|x| *x = x.to_radians());
        }
        quat_from_rpy(r[0], r[1], r[2])
    } else {
        [0.0, 0.0, 0.0, 1.0]
    };
    let pose = Pose {
        p: [p[0], p[1], p[2]],
        q,
    };
    pose.validate()?;
    Ok(pose)
}

fn quat_from_rpy(roll: f64, pitch: f64, yaw: f64) -> [f64; 4] {
    let (sr, cr) = (roll / 2.0).sin_cos();
    let (sp, cp) = (pitch / 2.0).sin_cos();
    let (sy, cy) = (yaw / 2.0).sin_cos();
    [
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    const URDF: &str = r#"<robot name="two">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="tcp"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="1" velocity="1.5"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1.0"/></joint>
  <joint name="flange" type="fixed"><parent link="l2"/><child link="tcp"/></joint>
</robot>"#;

    const CELL: &str = r#"
name = "cell-t"
world_frame = "world"
[[arms]]
name = "left"
urdf = "two.urdf"
world_from_base = { p = [0, 0.3, 0], rpy_deg = [0, 0, 90] }
home = [0.0, 0.1]
tool = { name = "gun", flange_from_tcp = { p = [0, 0, 0.1] }, capabilities = ["glue"] }
[frames]
workpiece = { p = [0.5, 0, 0.02] }
"#;

    #[test]
    fn reads_arms_limits_and_frames() {
        let c = parse_cell(CELL, "cell.toml", &|_| Ok(URDF.to_string())).unwrap();
        assert_eq!(c.name, "cell-t");
        let a = c.arm("left").unwrap();
        assert_eq!(a.joint_names, vec!["j1", "j2"]);
        assert_eq!(a.limits[1].v_max, 1.0);
        assert!((a.world_from_base.q[2] - (std::f64::consts::FRAC_PI_4).sin()).abs() < 1e-9);
        assert_eq!(c.frames["workpiece"].parent, "world");
        assert_eq!(c.description().arms[0].capabilities, vec!["glue"]);
        assert_eq!(c.description().urdfs["two.urdf"], URDF);
    }

    #[test]
    fn errors_name_file_and_key() {
        let bad = CELL.replace("home = [0.0, 0.1]", "home = [0.0]");
        let e = parse_cell(&bad, "cell.toml", &|_| Ok(URDF.to_string())).unwrap_err();
        let s = e.to_string();
        assert!(s.contains("cell.toml") && s.contains("arms[0].home"), "{s}");
        let e = parse_cell(CELL, "cell.toml", &|p| Err(format!("{p}: not found"))).unwrap_err();
        assert!(e.to_string().contains("arms[0].urdf"), "{e}");
    }
}
