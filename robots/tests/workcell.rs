//! Workcell loading: the shipped files, and errors that name the key.
mod common;

use duet_robots::{RobotsError, Workcell};

fn load_text(text: &str) -> Result<Workcell, RobotsError> {
    // Paths in the text are relative to the repository's workcells/ folder.
    let resolver = |name: &str| -> Result<Vec<u8>, String> {
        std::fs::read(common::root().join("workcells").join(name)).map_err(|e| e.to_string())
    };
    Workcell::from_toml_str(text, "test.toml", &resolver)
}

fn bench_text() -> String {
    std::fs::read_to_string(common::root().join("workcells/bench.toml")).expect("bench.toml")
}

fn key_of(result: Result<Workcell, RobotsError>) -> (String, String) {
    match result {
        Err(RobotsError::Workcell { key, message, .. }) => (key, message),
        Err(other) => panic!("unexpected error {other}"),
        Ok(_) => panic!("expected an error"),
    }
}

#[test]
fn shipped_workcells_load_with_arms_tools_and_frames() {
    for cell in [common::bench(), common::cell_b()] {
        assert_eq!(cell.arms().len(), 2);
        assert_eq!(cell.world_frame(), "world");
        for arm in cell.arms() {
            assert_eq!(arm.dof(), 7);
            assert!(arm.tool().capabilities.contains("glue"));
            assert!(arm.tool().capabilities.contains("pick"));
        }
        for f in ["workpiece", "small bolt storage", "big bolt storage"] {
            assert!(cell.frames().contains_key(f), "{f}");
        }
        assert!(cell.obstacles().iter().any(|o| o.name == "table"));
    }
    // cell-b swaps the storages: small bolts on the right (y < 0).
    let b = common::cell_b();
    let a = common::bench();
    assert!(a.frames()["small bolt storage"].translation.y > 0.0);
    assert!(b.frames()["small bolt storage"].translation.y < 0.0);
}

#[test]
fn wrong_home_length_names_the_key() {
    let home = "home = [0.0, 0.35, 0.0, -1.2, 0.0, 0.9, 0.0]";
    let text = bench_text();
    let second = text.rfind(home).expect("two homes");
    let edited = format!(
        "{}home = [0.0, 0.35, 0.0, -1.2, 0.0, 0.9]{}",
        &text[..second],
        &text[second + home.len()..]
    );
    let (key, message) = key_of(load_text(&edited));
    assert_eq!(key, "arms[1].home");
    assert_eq!(message, "6 values, the arm has 7 joints");
}

#[test]
fn errors_name_their_keys() {
    let cases: Vec<(String, &str)> = vec![
        (
            bench_text().replace("world_frame = \"world\"\n", ""),
            "world_frame",
        ),
        (
            bench_text().replacen("name = \"left\"", "name = \"right\"", 1),
            "arms[1].name",
        ),
        (
            bench_text().replacen(
                "home = [0.0, 0.35, 0.0, -1.2",
                "home = [0.0, 0.35, 0.0, -3.2",
                1,
            ),
            "arms[0].home[3]",
        ),
        (
            bench_text().replacen(
                "world_from_base = { p = [0.0, 0.4, 0.0] }",
                "world_from_base = { p = [0.0, 0.4] }",
                1,
            ),
            "arms[0].world_from_base.p",
        ),
        (
            bench_text().replacen(
                "world_from_base = { p = [0.0, -0.4, 0.0] }",
                "world_from_base = { p = [0.0, -0.4, 0.0], q = [0, 0, 0, 2] }",
                1,
            ),
            "arms[1].world_from_base.q",
        ),
        (
            bench_text().replacen(
                "capabilities = [\"glue\", \"pick\", \"place\"]",
                "capabilities = [\"glue\", 3]",
                1,
            ),
            "arms[0].tool.capabilities[1]",
        ),
        (
            bench_text().replacen("box = [1.6, 1.8, 0.05]", "box = [1.6, -1.8, 0.05]", 1),
            "obstacles[0].box[1]",
        ),
        (
            bench_text().replacen("box = [0.3, 0.3, 0.02]", "cylinder = { radius = 0.1 }", 1),
            "obstacles[1].cylinder.length",
        ),
        (
            bench_text().replacen(
                "urdf = \"../robots/urdf/iiwa14.urdf\"",
                "urdf = \"nope.urdf\"",
                1,
            ),
            "arms[0].urdf",
        ),
        (
            bench_text().replacen("workpiece = { p", "workpiece = { pp", 1),
            "frames.workpiece.pp",
        ),
        (
            bench_text().replacen(
                "[[obstacles]]\nname = \"table\"",
                "[[obstacles]]\nname = \"table\"\ncolour = \"red\"",
                1,
            ),
            "obstacles[0].colour",
        ),
        // A home configuration inside the table.
        (
            bench_text().replacen(
                "home = [0.0, 0.35, 0.0, -1.2",
                "home = [0.0, 1.9, 0.0, 0.0",
                1,
            ),
            "arms[0].home",
        ),
    ];
    for (text, want) in cases {
        let (key, message) = key_of(load_text(&text));
        assert_eq!(key, want, "message: {message}");
    }
}

#[test]
fn toml_syntax_error_names_the_line() {
    let text = bench_text().replacen("name = \"left\"", "name = ", 1);
    let (key, message) = key_of(load_text(&text));
    assert_eq!(key, "<toml>");
    assert!(message.starts_with("line 9"), "{message}");
}

#[test]
fn bad_urdf_is_reported_with_the_arm_key() {
    let urdf =
        std::fs::read_to_string(common::root().join("robots/urdf/iiwa14.urdf")).expect("urdf");
    let broken = urdf.replacen("acceleration=\"5.235988\"", "", 1);
    assert_ne!(broken, urdf);
    let text = bench_text();
    let resolver = |name: &str| -> Result<Vec<u8>, String> {
        if name.ends_with("iiwa14.urdf") {
            Ok(broken.clone().into_bytes())
        } else {
            Err("no".into())
        }
    };
    let (key, message) = key_of(Workcell::from_toml_str(&text, "t", &resolver));
    assert_eq!(key, "arms[0].urdf");
    assert!(
        message.contains("joint \"iiwa_a1\"") && message.contains("acceleration"),
        "{message}"
    );
}

#[test]
fn from_text_and_load_agree() {
    let text = bench_text();
    let a = load_text(&text).expect("loads");
    let b = common::bench();
    assert_eq!(a.source_hash(), b.source_hash());
    assert_eq!(a.arms()[1].fk(&[0.1; 7]), b.arms()[1].fk(&[0.1; 7]));
}

#[test]
fn urdf_meshes_become_convex_hulls_relative_to_the_urdf() {
    let urdf = r#"<?xml version="1.0"?>
<robot name="stick" version="1.2">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="1" velocity="1" acceleration="2"/>
  </joint>
  <link name="arm">
    <collision><origin xyz="0 0 0.25" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/cube.obj" scale="0.1 0.1 0.5"/></geometry></collision>
  </link>
</robot>"#;
    let cube = "v -0.5 -0.5 -0.5\nv 0.5 -0.5 -0.5\nv -0.5 0.5 -0.5\nv 0.5 0.5 -0.5\nv -0.5 -0.5 0.5\nv 0.5 -0.5 0.5\nv -0.5 0.5 0.5\nv 0.5 0.5 0.5\nf 1 2 3\n";
    let text = r#"
name = "mesh"
world_frame = "world"
[[arms]]
name = "stick"
urdf = "robots/stick.urdf"
world_from_base = { p = [0.0, 0.0, 0.0] }
home = [0.0]
[arms.tool]
name = "none"
flange_from_tcp = { p = [0.0, 0.0, 0.0] }
capabilities = []
[[obstacles]]
name = "post"
box = [0.1, 0.1, 0.1]
pose = { p = [0.4, 0.0, 0.1] }
"#;
    let resolver = |name: &str| -> Result<Vec<u8>, String> {
        match name {
            "robots/stick.urdf" => Ok(urdf.as_bytes().to_vec()),
            "robots/meshes/cube.obj" => Ok(cube.as_bytes().to_vec()),
            other => Err(format!("no file {other}")),
        }
    };
    let cell = Workcell::from_toml_str(text, "mesh.toml", &resolver).expect("loads");
    let arm = &cell.arms()[0];
    assert!(matches!(
        arm.bodies()[1].shapes[0],
        duet_robots::collision::CollisionShape::Parry { .. }
    ));
    // Upright: the 0.5 m stick (0.1 .. 0.6 high) is clear of the post at x = 0.4.
    assert!(cell.config_free(0, &[0.0]));
    // Tipped 80° towards +x: it lies across the post.
    assert!(cell.environment_collides(0, &[80f64.to_radians()]));
    assert!(cell.clearance(0, &[0.0]) > 0.25);
}
