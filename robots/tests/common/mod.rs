#![allow(dead_code, missing_docs)]
use duet_robots::Workcell;

pub fn root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

pub fn bench() -> Workcell {
    Workcell::load(root().join("workcells/bench.toml")).expect("bench.toml loads")
}

pub fn cell_b() -> Workcell {
    Workcell::load(root().join("workcells/cell-b.toml")).expect("cell-b.toml loads")
}

/// A one-arm workcell text with the given URDF path (relative to the repository root).
pub fn single_arm_toml(urdf: &str, home: &str) -> String {
    format!(
        r#"
name = "solo"
world_frame = "world"
[[arms]]
name = "solo"
urdf = "{urdf}"
world_from_base = {{ p = [0.0, 0.0, 0.0] }}
home = {home}
[arms.tool]
name = "none"
flange_from_tcp = {{ p = [0.0, 0.0, 0.0] }}
capabilities = []
"#
    )
}

pub fn fs_resolver(name: &str) -> Result<Vec<u8>, String> {
    std::fs::read(root().join(name)).map_err(|e| e.to_string())
}
