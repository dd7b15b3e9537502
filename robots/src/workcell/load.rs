//! Building a [`Workcell`] from TOML, validating every key.

use std::collections::{BTreeMap, BTreeSet};

use toml::{Table, Value};

use super::parse::{Keys, join};
use super::{FileResolver, Obstacle, Workcell, environment_of};
use crate::model::Chain;
use crate::{Arm, RobotsError, Tool};

pub(crate) fn build(
    text: &str,
    label: &str,
    files: &FileResolver<'_>,
) -> Result<Workcell, RobotsError> {
    let k = Keys { file: label };
    let root: Table = text.parse::<Table>().map_err(|e| {
        let span = e
            .span()
            .map(|s| line_of(text, s.start))
            .map(|l| format!("line {l}: "))
            .unwrap_or_default();
        k.err("<toml>", format!("{span}{}", e.message()))
    })?;
    k.only(
        &root,
        "",
        &["name", "world_frame", "arms", "obstacles", "frames"],
    )?;
    let name = k.string(&root, "", "name")?;
    let world_frame = k.string(&root, "", "world_frame")?;
    let mut hasher = blake3::Hasher::new();
    hasher.update(text.as_bytes());

    let arms_v = k.get(&root, "", "arms")?;
    let arms_arr = arms_v
        .as_array()
        .ok_or_else(|| k.err("arms", "expected an array of tables ([[arms]])"))?;
    if arms_arr.is_empty() {
        return Err(k.err("arms", "at least one arm is required"));
    }
    let mut arms = Vec::new();
    let mut names = BTreeSet::new();
    for (i, v) in arms_arr.iter().enumerate() {
        let path = format!("arms[{i}]");
        let t = k.table(v, &path)?;
        k.only(
            t,
            &path,
            &["name", "urdf", "world_from_base", "home", "tool"],
        )?;
        let arm_name = k.string(t, &path, "name")?;
        if !names.insert(arm_name.clone()) {
            return Err(k.err(
                &join(&path, "name"),
                format!("arm name \"{arm_name}\" is used twice"),
            ));
        }
        let urdf_path = k.string(t, &path, "urdf")?;
        let urdf_bytes = files(&urdf_path).map_err(|m| k.err(&join(&path, "urdf"), m))?;
        hasher.update(&urdf_bytes);
        let urdf_text = String::from_utf8(urdf_bytes)
            .map_err(|_| k.err(&join(&path, "urdf"), "URDF is not UTF-8"))?;
        let urdf_dir = match urdf_path.rfind('/') {
            Some(p) => urdf_path[..=p].to_string(),
            None => String::new(),
        };
        let meshes = |m: &str| -> Result<Vec<u8>, String> {
            let resolved = if m.starts_with('/') || m.contains("://") {
                m.to_string()
            } else {
                format!("{urdf_dir}{m}")
            };
            files(&resolved)
        };
        let chain = Chain::from_urdf_str(&urdf_text, &urdf_path, &meshes)
            .map_err(|e| k.err(&join(&path, "urdf"), e.to_string()))?;
        let world_from_base = k.pose(
            k.get(t, &path, "world_from_base")?,
            &join(&path, "world_from_base"),
        )?;
        let home_path = join(&path, "home");
        let home = k.numbers(k.get(t, &path, "home")?, &home_path, None)?;
        if home.len() != chain.dof() {
            return Err(k.err(
                &home_path,
                format!("{} values, the arm has {} joints", home.len(), chain.dof()),
            ));
        }
        for (j, (v, joint)) in home.iter().zip(&chain.joints).enumerate() {
            if *v < joint.limits.lower || *v > joint.limits.upper {
                return Err(k.err(
                    &format!("{home_path}[{j}]"),
                    format!(
                        "{v} is outside joint {}'s limits [{:.4}, {:.4}]",
                        joint.name, joint.limits.lower, joint.limits.upper
                    ),
                ));
            }
        }
        let tool_path = join(&path, "tool");
        let tool = tool(
            &k,
            k.table(k.get(t, &path, "tool")?, &tool_path)?,
            &tool_path,
        )?;
        arms.push(Arm::new(arm_name, chain, world_from_base, home, tool));
    }

    let mut obstacles = Vec::new();
    if let Some(v) = root.get("obstacles") {
        let arr = v
            .as_array()
            .ok_or_else(|| k.err("obstacles", "expected an array of tables ([[obstacles]])"))?;
        let mut seen = BTreeSet::new();
        for (i, v) in arr.iter().enumerate() {
            let path = format!("obstacles[{i}]");
            let t = k.table(v, &path)?;
            let oname = k.string(t, &path, "name")?;
            if !seen.insert(oname.clone()) {
                return Err(k.err(
                    &join(&path, "name"),
                    format!("obstacle name \"{oname}\" is used twice"),
                ));
            }
            let shape = k.shape(t, &path, &["name"])?;
            obstacles.push(Obstacle { name: oname, shape });
        }
    }

    let mut frames = BTreeMap::new();
    if let Some(v) = root.get("frames") {
        let t = k.table(v, "frames")?;
        for (fname, fv) in t {
            frames.insert(fname.clone(), k.pose(fv, &join("frames", fname))?);
        }
    }

    // Home configurations must be collision-free: a workcell that starts in collision is a typo.
    let environment = environment_of(&obstacles);
    let cell = Workcell {
        name,
        world_frame,
        arms,
        obstacles,
        frames,
        environment,
        source_hash: *hasher.finalize().as_bytes(),
    };
    for (i, arm) in cell.arms.iter().enumerate() {
        if cell.self_collides(i, arm.home()) {
            return Err(k.err(
                &format!("arms[{i}].home"),
                "the home configuration collides with the arm itself",
            ));
        }
        if cell.environment_collides(i, arm.home()) {
            return Err(k.err(
                &format!("arms[{i}].home"),
                "the home configuration collides with an obstacle",
            ));
        }
        for (j, other) in cell.arms.iter().enumerate().skip(i + 1) {
            if cell.arms_collide(i, arm.home(), j, other.home()) {
                return Err(k.err(
                    &format!("arms[{j}].home"),
                    format!("the home configurations of arms[{i}] and arms[{j}] collide"),
                ));
            }
        }
    }
    Ok(cell)
}

fn tool(k: &Keys<'_>, t: &Table, path: &str) -> Result<Tool, RobotsError> {
    k.only(
        t,
        path,
        &["name", "flange_from_tcp", "capabilities", "shapes"],
    )?;
    let name = k.string(t, path, "name")?;
    let flange_from_tcp = k.pose(
        k.get(t, path, "flange_from_tcp")?,
        &join(path, "flange_from_tcp"),
    )?;
    let cap_path = join(path, "capabilities");
    let caps = k
        .get(t, path, "capabilities")?
        .as_array()
        .ok_or_else(|| k.err(&cap_path, "expected an array of strings"))?;
    let mut capabilities = BTreeSet::new();
    for (i, c) in caps.iter().enumerate() {
        match c {
            Value::String(s) if !s.is_empty() => {
                capabilities.insert(s.clone());
            }
            _ => return Err(k.err(&format!("{cap_path}[{i}]"), "expected a non-empty string")),
        }
    }
    let mut shapes = Vec::new();
    if let Some(v) = t.get("shapes") {
        let sp = join(path, "shapes");
        let arr = v
            .as_array()
            .ok_or_else(|| k.err(&sp, "expected an array of shape tables"))?;
        for (i, s) in arr.iter().enumerate() {
            let p = format!("{sp}[{i}]");
            shapes.push(k.shape(k.table(s, &p)?, &p, &[])?);
        }
    }
    Ok(Tool {
        name,
        flange_from_tcp,
        capabilities,
        shapes,
    })
}

fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}
