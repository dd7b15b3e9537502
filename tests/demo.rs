//! `duet demo` as a user runs it: the whole system in one process ends with an executed
//! plan that an independent validator accepts; bad flags exit 2 and write nothing.
#![allow(missing_docs, clippy::unwrap_used)]

use std::process::Command;
use std::sync::Arc;

use duet_planner::language::{Language, SessionOptions, compile_with, showcases};
use duet_planner::plan::validate_plan;
use duet_protocol::Plan;
use duet_robots::Workcell;

fn duet(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_duet"))
        .args(args)
        .env("RUST_LOG", "error")
        .output()
        .unwrap()
}

#[test]
fn the_demo_teaches_plans_executes_and_writes_a_valid_plan_and_chart() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("demo.svg");
    let plan_path = dir.path().join("demo-plan.json");
    // showcase 1 keeps the debug-build test short; `duet demo` defaults to showcase 4
    let out = duet(&[
        "demo",
        "--showcase",
        "1",
        "--time-limit",
        "1",
        "--time-lapse",
        "10",
        "--teach-speed",
        "50",
        "--svg",
        svg.to_str().unwrap(),
        "--plan-out",
        plan_path.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stdout}\n{stderr}");
    // what the user reads: feedback per utterance, the job's course, the result
    for needle in [
        "task: o1: glue point at loc_1",
        "23 tasks",
        "job Published",
        "cell-b Executing",
        "cell-b Done",
        "job Done",
        "── result ──",
        "demonstrated",
        "left │",
        "right │",
    ] {
        assert!(stdout.contains(needle), "missing {needle:?} in\n{stdout}");
    }
    // the executed plan is a CONTRACTS §3 plan for cell-b that the validator accepts
    let plan: Plan = serde_json::from_str(&std::fs::read_to_string(&plan_path).unwrap()).unwrap();
    assert_eq!(plan.workcell, "cell-b");
    assert_eq!(plan.schedule.len(), 23);
    let problem = compile_with(
        &showcases::showcase(1),
        Arc::new(Language::builtin()),
        SessionOptions::default(),
    )
    .unwrap()
    .problem();
    let cell = Workcell::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/workcells/cell-b.toml"
    ))
    .unwrap();
    validate_plan(&plan, &problem, &cell).unwrap();
    let chart = std::fs::read_to_string(&svg).unwrap();
    assert!(chart.starts_with("<svg") && chart.matches("<title>o").count() == 23);
}

#[test]
fn bad_demo_flags_exit_2_name_the_flag_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("demo.svg");
    let plan_path = dir.path().join("demo-plan.json");
    let files = [
        "--svg",
        svg.to_str().unwrap(),
        "--plan-out",
        plan_path.to_str().unwrap(),
    ];
    let cases: [(&[&str], &str); 4] = [
        (&["--time-lapse", "0"], "--time-lapse"),
        (&["--teach-speed", "-3"], "--teach-speed"),
        (&["--workcell", "no/such/cell.toml"], "no/such/cell.toml"),
        (&["--showcase", "5"], "--showcase"),
    ];
    for (flags, named) in cases {
        let mut args = vec!["demo"];
        args.extend_from_slice(flags);
        args.extend_from_slice(&files);
        let out = duet(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{flags:?}: {stderr}");
        assert!(stderr.contains(named), "{flags:?}: {stderr}");
        assert!(
            !svg.exists() && !plan_path.exists(),
            "{flags:?} wrote a file"
        );
    }
}
