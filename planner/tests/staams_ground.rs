//! Grounding a compiled problem (CONTRACTS §2) into a STAAMS instance and back to a plan.

#![allow(clippy::unwrap_used)]

use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::Duration;

use duet_planner::staams::{
    NoClash, SolveOptions, StaamsError, StationLayout, solve, to_plan, validate,
};
use duet_protocol::{Action, Constraint, LocationDef, Ovc, Plan, Pose, Problem, StorageDef};

fn problem() -> Problem {
    let mut p = Problem {
        version: 1,
        ..Problem::default()
    };
    for (i, name) in ["loc_5", "loc_6", "loc_11"].iter().enumerate() {
        p.locations.insert(
            name.to_string(),
            LocationDef {
                frame: "workpiece".into(),
                pose: Pose::from_translation([0.1 * i as f64, 0.0, 0.0]),
            },
        );
    }
    p.storages.insert(
        "small bolt storage".into(),
        StorageDef {
            frame: "small bolt storage".into(),
            corners: vec![],
            locations: vec!["loc_5".into(), "loc_6".into()],
        },
    );
    let act = |kind: &str, object: &str, locs: &[&str], d: Option<[f64; 2]>| Action {
        kind: kind.into(),
        object: object.into(),
        locations: locs.iter().map(|s| s.to_string()).collect(),
        duration: d,
    };
    p.ovcs = vec![
        Ovc {
            name: "o1".into(),
            arms: None,
            actions: vec![act("glue", "point", &["loc_11"], Some([1.7, 2.3]))],
        },
        Ovc {
            name: "o2".into(),
            arms: None,
            actions: vec![
                act("pick", "small bolt", &["loc_5", "loc_6"], None),
                act("place", "small bolt", &["loc_11"], None),
            ],
        },
        Ovc {
            name: "o3".into(),
            arms: None,
            actions: vec![act("pick", "small bolt", &["loc_5", "loc_6"], None)],
        },
    ];
    p.groups.insert("g".into(), vec!["o1".into(), "o2".into()]);
    p.constraints = vec![
        Constraint::starts_after_end("o1", "o2", Some(20.0)),
        Constraint::starts_after_end("g", "o3", None),
    ];
    p
}

#[test]
fn grounds_solves_and_becomes_a_plan() {
    let p = problem();
    // The right arm cannot reach the storage and has two IK solutions at loc_11.
    let configs = |a: usize, l: &str| match (a, l) {
        (1, "loc_5" | "loc_6") => 0,
        (1, "loc_11") => 2,
        _ => 1,
    };
    let layout = StationLayout::new(&p, &["left", "right"], configs);
    assert_eq!(layout.stations[1].len(), 3);
    let inst = layout
        .build(
            &p,
            |_, _, _| true,
            |_, f, t| if f == t { 0.0 } else { 1.0 },
            Arc::new(NoClash),
        )
        .unwrap();
    assert_eq!(
        inst.capable_arms(1),
        vec![0],
        "only the left arm reaches the storage"
    );
    let out = solve(
        &inst,
        &SolveOptions {
            time_limit: Duration::from_secs(2),
            ..SolveOptions::default()
        },
        &mut |_| {},
    )
    .unwrap();
    validate(&inst, &out.schedule).unwrap();
    assert!(out.optimal);
    let mut poses = BTreeMap::new();
    for (n, l) in &p.locations {
        poses.insert(n.clone(), l.pose);
    }
    let plan = to_plan(&inst, &out, "bench", "staams", &poses);
    assert_eq!(plan.schedule.len(), 4);
    let picks: Vec<&str> = plan
        .schedule
        .iter()
        .filter(|s| s.kind == "pick")
        .map(|s| s.location.as_str())
        .collect();
    assert_eq!(picks.len(), 2);
    assert_ne!(picks[0], picks[1], "a storage slot is used once");
    let json = serde_json::to_string(&plan).unwrap();
    let back: Plan = serde_json::from_str(&json).unwrap();
    assert_eq!(back, plan);
}

#[test]
fn unknown_group_is_named() {
    let mut p = problem();
    p.constraints
        .push(Constraint::starts_after_end("nope", "o1", None));
    let layout = StationLayout::new(&p, &["left"], |_, _| 1);
    let e = layout
        .build(&p, |_, _, _| true, |_, _, _| 1.0, Arc::new(NoClash))
        .unwrap_err();
    assert!(
        matches!(&e, StaamsError::Unknown { name, .. } if name == "nope"),
        "{e}"
    );
}

#[test]
fn a_line_visits_its_start_then_its_end() {
    let mut p = problem();
    p.ovcs.truncate(1);
    p.constraints.clear();
    p.groups.clear();
    p.ovcs[0].actions[0].object = "line".into();
    p.ovcs[0].actions[0].locations = vec!["loc_5".into(), "loc_11".into()];
    let layout = StationLayout::new(&p, &["left"], |_, _| 1);
    let inst = layout
        .build(
            &p,
            |_, _, _| true,
            |_, f, t| if f == t { 0.0 } else { 1.0 },
            Arc::new(NoClash),
        )
        .unwrap();
    assert_eq!(inst.tasks[0].actions.len(), 2);
    let out = solve(&inst, &SolveOptions::default(), &mut |_| {}).unwrap();
    validate(&inst, &out.schedule).unwrap();
    // Out 1 s, glue 1.7 s at the start, 1 s stroke to the end, back 1 s.
    assert!((out.makespan - 4.7).abs() < 1e-9, "{}", out.makespan);
    let plan = to_plan(&inst, &out, "bench", "staams", &BTreeMap::new());
    assert_eq!(plan.schedule.len(), 1);
    assert_eq!(plan.schedule[0].location, "loc_5");
    assert!((plan.schedule[0].end - 3.7).abs() < 1e-9);
}

#[test]
fn gantt_chart_has_one_bar_per_action() {
    let p = problem();
    let layout = StationLayout::new(&p, &["left", "right"], |_, _| 1);
    let inst = layout
        .build(
            &p,
            |_, _, _| true,
            |_, f, t| if f == t { 0.0 } else { 1.0 },
            Arc::new(NoClash),
        )
        .unwrap();
    let out = solve(&inst, &SolveOptions::default(), &mut |_| {}).unwrap();
    let svg = duet_planner::staams::gantt_svg(&inst, &out.schedule);
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert_eq!(
        svg.matches(r#"class="action""#).count(),
        out.schedule.entries.len()
    );
}
