//! The workcell as the agent sees it: the fleet's one workcell format, read by
//! [`duet_robots::Workcell`] (kinematics, collision model, detected frames), plus what the
//! agent needs at hand (per-arm joint names, limits, home, tool) and the file texts it
//! publishes in its [`WorkcellDescription`].
//!
//! [`load_cell`] reads a file (URDF paths relative to it); [`parse_cell`] takes the text and a
//! resolver for the files it names (every text file it resolves is carried in the
//! description, so a planner elsewhere rebuilds the same workcell).

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::{Arc, Mutex};

use duet_protocol::FrameDef;
use duet_protocol::Pose;
use duet_protocol::messages::{ArmSummary, DetectedFrames, WorkcellDescription};
use duet_robots::Workcell;
use duet_robots::workcell::FileResolver;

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
#[derive(Debug, Clone)]
pub struct CellConfig {
    /// Workcell name.
    pub name: String,
    /// World frame name.
    pub world_frame: String,
    /// Arms, in file order (the model's arm order).
    pub arms: Vec<ArmConfig>,
    /// Frames the detector reports (from `[frames]`), in the world frame.
    pub frames: BTreeMap<String, FrameDef>,
    /// The file's text.
    pub toml_text: String,
    /// Text files the workcell file pulled in (URDFs), by the path written in it.
    pub urdfs: BTreeMap<String, String>,
    model: Arc<Workcell>,
}

impl CellConfig {
    /// The arm named `name`.
    pub fn arm(&self, name: &str) -> Option<&ArmConfig> {
        self.arms.iter().find(|a| a.name == name)
    }

    /// The full model (kinematics, collision), shared.
    pub fn model(&self) -> &Arc<Workcell> {
        &self.model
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
    let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    parse_cell(&text, &file, &move |p: &str| {
        std::fs::read(dir.join(p)).map_err(|e| format!("{}: {e}", dir.join(p).display()))
    })
}

/// Parses a workcell file's text (`file` names it in errors) with
/// [`duet_robots::Workcell::from_toml_str`]; `files` resolves the paths it names.
pub fn parse_cell(
    text: &str,
    file: &str,
    files: &FileResolver<'_>,
) -> Result<CellConfig, AgentError> {
    let seen: Mutex<BTreeMap<String, String>> = Mutex::default();
    let recording = |name: &str| -> Result<Vec<u8>, String> {
        let bytes = files(name)?;
        if let Ok(s) = std::str::from_utf8(&bytes) {
            seen.lock()
                .unwrap_or_else(|p| p.into_inner())
                .insert(name.to_string(), s.to_string());
        }
        Ok(bytes)
    };
    let model = Workcell::from_toml_str(text, file, &recording)?;
    let urdfs = seen.into_inner().unwrap_or_else(|p| p.into_inner());
    let arms = model
        .arms()
        .iter()
        .map(|a| {
            let names = a.joint_names();
            ArmConfig {
                name: a.name().to_string(),
                limits: names
                    .iter()
                    .zip(a.limits())
                    .map(|(n, l)| JointLimit {
                        name: n.clone(),
                        min: l.lower,
                        max: l.upper,
                        v_max: l.velocity,
                    })
                    .collect(),
                joint_names: names,
                home: a.home().to_vec(),
                world_from_base: duet_robots::pose_from_isometry(a.world_from_base()),
                tool: a.tool().name.clone(),
                capabilities: a.tool().capabilities.iter().cloned().collect(),
            }
        })
        .collect();
    let world_frame = model.world_frame().to_string();
    let frames = model
        .frames()
        .iter()
        .map(|(n, iso)| {
            (
                n.clone(),
                FrameDef {
                    parent: world_frame.clone(),
                    pose: duet_robots::pose_from_isometry(iso),
                },
            )
        })
        .collect();
    Ok(CellConfig {
        name: model.name().to_string(),
        world_frame,
        arms,
        frames,
        toml_text: text.to_string(),
        urdfs,
        model: Arc::new(model),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const URDF: &str = r#"<robot name="two" version="1.2">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="tcp"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="1" velocity="1.5" acceleration="5"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1.0" acceleration="5"/></joint>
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

    fn urdf(_: &str) -> Result<Vec<u8>, String> {
        Ok(URDF.as_bytes().to_vec())
    }

    #[test]
    fn reads_arms_limits_and_frames() {
        let c = parse_cell(CELL, "cell.toml", &urdf).unwrap();
        assert_eq!(c.name, "cell-t");
        let a = c.arm("left").unwrap();
        assert_eq!(a.joint_names, vec!["j1", "j2"]);
        assert_eq!(a.limits[1].v_max, 1.0);
        assert!((a.world_from_base.q[2] - (std::f64::consts::FRAC_PI_4).sin()).abs() < 1e-9);
        assert_eq!(c.frames["workpiece"].parent, "world");
        assert_eq!(c.description().arms[0].capabilities, vec!["glue"]);
        assert_eq!(c.description().urdfs["two.urdf"], URDF);
        assert_eq!(c.model().arms().len(), 1);
    }

    #[test]
    fn errors_name_file_and_key() {
        let bad = CELL.replace("home = [0.0, 0.1]", "home = [0.0]");
        let e = parse_cell(&bad, "cell.toml", &urdf).unwrap_err();
        let s = e.to_string();
        assert!(s.contains("cell.toml") && s.contains("arms[0].home"), "{s}");
        let e = parse_cell(CELL, "cell.toml", &|p| Err(format!("{p}: not found"))).unwrap_err();
        assert!(e.to_string().contains("arms[0].urdf"), "{e}");
        // one format in the fleet: a key the robots reader does not know is refused here too
        let typo = CELL.replace("home =", "hmoe = [0.0, 0.1]\nhome =");
        let e = parse_cell(&typo, "cell.toml", &urdf).unwrap_err();
        assert!(e.to_string().contains("hmoe"), "{e}");
    }
}
