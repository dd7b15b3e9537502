//! `duet workcell check FILE [--problem PROBLEM.json]`: loads and validates a workcell, prints
//! its arms, tools, obstacles and frames, and with a problem, which locations each arm reaches
//! (grounded pose = detected frame × location pose; reachable = an in-limit IK solution free
//! of self- and environment collision).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::Subcommand;
use duet_robots::Workcell;
use nalgebra::Isometry3;

/// `duet workcell ...`
#[derive(Debug, Subcommand)]
pub enum WorkcellCommand {
    /// Validate a workcell TOML and print what it contains.
    Check {
        /// The workcell file.
        file: PathBuf,
        /// A compiled problem (JSON): report which of its locations each arm can reach.
        #[arg(long)]
        problem: Option<PathBuf>,
    },
    /// Run the workcell agent (simulated arms): serve the description and detected frames,
    /// receive, verify and execute trajectories, publish joint states and status.
    Run(super::workcell_agent::RunArgs),
}

/// Runs a workcell subcommand. `check` exits with code 2 when some visited location is
/// reachable by no arm, or the files are bad.
pub fn run(cmd: WorkcellCommand) -> ExitCode {
    match cmd {
        WorkcellCommand::Check { file, problem } => match check(&file, problem.as_deref()) {
            Ok(code) => code,
            Err(e) => super::report(super::CliError::input(e)),
        },
        WorkcellCommand::Run(args) => match super::workcell_agent::run_agent(args) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => super::report(e),
        },
    }
}

fn check(file: &std::path::Path, problem: Option<&std::path::Path>) -> anyhow::Result<ExitCode> {
    {
        {
            let cell = Workcell::load(file)?;
            print!("{}", describe(&cell));
            let Some(problem_path) = problem else {
                return Ok(ExitCode::SUCCESS);
            };
            let text = std::fs::read_to_string(problem_path)
                .with_context(|| format!("cannot read {}", problem_path.display()))?;
            let problem: duet_protocol::Problem = serde_json::from_str(&text)
                .with_context(|| format!("{}: not a compiled problem", problem_path.display()))?;
            let (report, unreachable) = reachability(&cell, &problem)?;
            print!("{report}");
            Ok(if unreachable > 0 {
                ExitCode::from(2)
            } else {
                ExitCode::SUCCESS
            })
        }
    }
}

fn fmt_pose(iso: &Isometry3<f64>) -> String {
    let t = iso.translation.vector;
    let (r, p, y) = iso.rotation.euler_angles();
    format!(
        "p = [{:.4}, {:.4}, {:.4}], rpy_deg = [{:.1}, {:.1}, {:.1}]",
        t.x,
        t.y,
        t.z,
        r.to_degrees(),
        p.to_degrees(),
        y.to_degrees()
    )
}

/// Human-readable summary of a workcell (sorted, deterministic).
pub fn describe(cell: &Workcell) -> String {
    let mut s = format!(
        "workcell {} (world frame \"{}\")\n",
        cell.name(),
        cell.world_frame()
    );
    s += &format!("arms ({}):\n", cell.arms().len());
    for arm in cell.arms() {
        s += &format!(
            "  {}: {} ({} joints: {}), base {}, IK {}\n",
            arm.name(),
            arm.chain().name,
            arm.dof(),
            arm.joint_names().join(" "),
            fmt_pose(arm.world_from_base()),
            if arm.has_closed_form_ik() {
                "closed form (arm angle)"
            } else {
                "numeric"
            }
        );
        let home: Vec<String> = arm.home().iter().map(|v| format!("{v:.3}")).collect();
        s += &format!("    home [{}]\n", home.join(", "));
        let tool = arm.tool();
        let caps: Vec<&str> = tool.capabilities.iter().map(String::as_str).collect();
        s += &format!(
            "    tool \"{}\": flange_from_tcp {}, capabilities: {}\n",
            tool.name,
            fmt_pose(&tool.flange_from_tcp),
            if caps.is_empty() {
                "none".to_string()
            } else {
                caps.join(", ")
            }
        );
    }
    s += &format!("obstacles ({}):\n", cell.obstacles().len());
    for o in cell.obstacles() {
        s += &format!(
            "  {}: {:?} at {}\n",
            o.name,
            shape_kind(&o.shape.geometry),
            fmt_pose(&o.shape.body_from_shape)
        );
    }
    s += &format!("frames ({}):\n", cell.frames().len());
    for (name, f) in cell.frames() {
        s += &format!("  {name}: {}\n", fmt_pose(f));
    }
    s
}

fn shape_kind(g: &duet_robots::model::ShapeGeometry) -> &'static str {
    use duet_robots::model::ShapeGeometry::*;
    match g {
        Capsule { .. } => "capsule",
        Cylinder { .. } => "cylinder",
        Box { .. } => "box",
        Sphere { .. } => "sphere",
        ConvexHull { .. } => "convex hull",
    }
}

/// Which problem locations each arm reaches; returns the report and the number of visited
/// locations (those an action may use) no arm reaches. Storage corners only define their
/// storage's frame and are never visited, so they are listed but not counted.
/// Errors name the location that cannot be grounded.
pub fn reachability(
    cell: &Workcell,
    problem: &duet_protocol::Problem,
) -> anyhow::Result<(String, usize)> {
    let mut s = format!("locations ({}):\n", problem.locations.len());
    let mut per_arm = vec![0usize; cell.arms().len()];
    let mut unreachable = 0;
    let visited: std::collections::BTreeSet<&str> = problem
        .ovcs
        .iter()
        .flat_map(|o| o.actions.iter())
        .chain(
            problem
                .templates
                .values()
                .flat_map(|t| t.ovcs.iter())
                .flat_map(|o| o.actions.iter()),
        )
        .flat_map(|a| a.locations.iter().map(String::as_str))
        .collect();
    for name in problem.locations.keys() {
        let world_from_location = cell.ground_location(problem, name)?;
        let mut line = format!("  {name}: {}", fmt_pose(&world_from_location));
        let mut any = false;
        for (i, arm) in cell.arms().iter().enumerate() {
            let sols = arm.ik(&world_from_location, arm.home());
            let free = sols.iter().filter(|q| cell.config_free(i, q)).count();
            if free > 0 {
                per_arm[i] += 1;
                any = true;
                line += &format!(
                    "; {}: yes ({free} free of {} IK solutions)",
                    arm.name(),
                    sols.len()
                );
            } else if sols.is_empty() {
                line += &format!("; {}: no (out of reach)", arm.name());
            } else {
                line += &format!(
                    "; {}: no (all {} IK solutions collide)",
                    arm.name(),
                    sols.len()
                );
            }
        }
        if !visited.contains(name.as_str()) {
            line += "  (not visited: a storage corner or an unused location)";
        } else if !any {
            unreachable += 1;
            line += "  <- reachable by no arm";
        }
        s += &line;
        s += "\n";
    }
    let n = problem.locations.len();
    for (arm, count) in cell.arms().iter().zip(&per_arm) {
        s += &format!("{} reaches {count}/{n}\n", arm.name());
    }
    s += &format!("visited locations reachable by no arm: {unreachable}\n");
    Ok((s, unreachable))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn root() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
    }

    #[test]
    fn describes_the_bench_sorted() {
        let cell = Workcell::load(root().join("workcells/bench.toml")).expect("loads");
        let text = describe(&cell);
        assert!(text.starts_with(
            "workcell bench (world frame \"world\")\narms (2):\n  left: iiwa14 (7 joints"
        ));
        assert!(
            text.contains("tool \"glue gripper\": flange_from_tcp p = [0.0000, 0.0000, 0.1500]")
        );
        let big = text.find("  big bolt storage:").expect("frame");
        let wp = text.find("  workpiece:").expect("frame");
        assert!(big < wp, "frames sorted");
    }

    #[test]
    fn showcase_4_is_reachable_at_both_workcells() {
        let rec = duet_edge::read_jsonl(root().join("recordings/showcase4.jsonl")).expect("reads");
        let problem = duet_planner::compile(&rec).expect("compiles");
        for file in ["workcells/bench.toml", "workcells/cell-b.toml"] {
            let cell = Workcell::load(root().join(file)).expect("loads");
            let (report, unreachable) = reachability(&cell, &problem).expect("grounds");
            assert_eq!(unreachable, 0, "{file}: {report}");
        }
    }

    #[test]
    fn reports_reach_per_arm_and_unreachable_locations() {
        let cell = Workcell::load(root().join("workcells/bench.toml")).expect("loads");
        let text = std::fs::read_to_string(root().join("robots/tests/data/bench-problem.json"))
            .expect("problem");
        let problem: duet_protocol::Problem = serde_json::from_str(&text).expect("parses");
        let (report, unreachable) = reachability(&cell, &problem).expect("grounds");
        assert_eq!(unreachable, 1, "{report}");
        assert!(report.contains("loc_far: "), "{report}");
        // The storage on the left is reached by the left arm only; the board by both.
        let line = |n: &str| {
            report
                .lines()
                .find(|l| l.starts_with(&format!("  {n}:")))
                .expect(n)
                .to_string()
        };
        assert!(
            line("loc_3").contains("left: yes") && line("loc_3").contains("right: no"),
            "{report}"
        );
        assert!(
            line("loc_11").contains("left: yes") && line("loc_11").contains("right: yes"),
            "{report}"
        );
        assert!(report.contains("left reaches 5/6"), "{report}");
    }

    #[test]
    fn unknown_frame_names_the_location() {
        let cell = Workcell::load(root().join("workcells/bench.toml")).expect("loads");
        let mut problem = duet_protocol::Problem::new();
        problem.locations.insert(
            "loc_x".into(),
            duet_protocol::problem::LocationDef {
                frame: "shelf".into(),
                pose: duet_protocol::Pose::IDENTITY,
            },
        );
        let err = reachability(&cell, &problem).expect_err("unknown frame");
        assert!(
            err.to_string()
                .starts_with("location loc_x: frame \"shelf\""),
            "{err}"
        );
    }
}
