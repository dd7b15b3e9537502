//! Re-grounding for a target workcell: the workcell rebuilt from its
//! `WorkcellDescription` (TOML + URDF texts) with its `[frames]` replaced by the frames its
//! detector reports (`DetectedFrames`, resolved to the world frame), and a check that every
//! frame the problem's locations need is among them (an error naming the frame otherwise).

use duet_protocol::messages::{DetectedFrames, WorkcellDescription};
use duet_protocol::{Pose, Problem};
use duet_robots::Workcell;

/// The workcell as described, with its frames replaced by the detected ones.
pub fn regrounded_workcell(
    desc: &WorkcellDescription,
    detected: &DetectedFrames,
) -> Result<Workcell, String> {
    let label = format!("workcell {} (from its description)", desc.workcell);
    let mut root: toml::Table = desc
        .config_toml
        .parse()
        .map_err(|e| format!("{label}: {e}"))?;
    let world = root
        .get("world_frame")
        .and_then(|v| v.as_str())
        .unwrap_or("world")
        .to_string();
    let mut frames = toml::Table::new();
    for name in detected.frames.keys() {
        let pose = world_from(detected, &world, name, 0)?;
        let mut t = toml::Table::new();
        t.insert("p".into(), floats(&pose.p));
        t.insert("q".into(), floats(&pose.q));
        frames.insert(name.clone(), toml::Value::Table(t));
    }
    root.insert("frames".into(), toml::Value::Table(frames));
    let text = toml::to_string(&root).map_err(|e| format!("{label}: {e}"))?;
    let urdfs = desc.urdfs.clone();
    let resolver = move |name: &str| -> Result<Vec<u8>, String> {
        urdfs
            .get(name)
            .map(|s| s.clone().into_bytes())
            .ok_or_else(|| format!("the description carries no file {name:?}"))
    };
    Workcell::from_toml_str(&text, &label, &resolver).map_err(|e| e.to_string())
}

fn floats(v: &[f64]) -> toml::Value {
    toml::Value::Array(v.iter().map(|x| toml::Value::Float(*x)).collect())
}

fn world_from(d: &DetectedFrames, world: &str, name: &str, depth: usize) -> Result<Pose, String> {
    let f = d.frames.get(name).ok_or_else(|| {
        format!(
            "detected frame {name:?} is not reported by workcell {}",
            d.workcell
        )
    })?;
    if depth > d.frames.len() {
        return Err(format!("detected frame {name:?}: its parents form a cycle"));
    }
    if f.parent == world {
        return Ok(f.pose);
    }
    Ok(world_from(d, world, &f.parent, depth + 1)?.compose(&f.pose))
}

/// Checks every location the problem's OVCs use grounds in `workcell`; the error names the
/// location and the missing frame.
pub fn check_grounding(problem: &Problem, workcell: &Workcell) -> Result<(), String> {
    let used: std::collections::BTreeSet<&String> = problem
        .ovcs
        .iter()
        .flat_map(|o| o.actions.iter().flat_map(|a| a.locations.iter()))
        .collect();
    for name in used {
        workcell
            .ground_location(problem, name)
            .map_err(|e| format!("re-grounding at {}: {e}", workcell.name()))?;
    }
    Ok(())
}
