//! The `duet` binary as a user runs it: output, exit codes, files written or not.
#![allow(missing_docs, clippy::unwrap_used)]

use std::path::Path;
use std::process::Command;

use duet_protocol::Pose;
use duet_protocol::recording::{
    ButtonRecord, FrameRecord, Header, PoseRecord, Record, Recording, SpeechRecord,
};

fn duet(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_duet"))
        .args(args)
        .output()
        .unwrap()
}

/// Four minutes of 60 Hz poses, eight utterances, eight presses.
fn long_recording() -> Recording {
    let mut records = vec![Record::Frame(FrameRecord {
        t: 0.0,
        name: "workpiece".into(),
        parent: "bench".into(),
        pose: Pose::from_xyz_yaw([0.55, 0.02, 0.03], 0.174),
    })];
    for i in 0..(240 * 60) {
        let t = i as f64 / 60.0;
        records.push(Record::Pose(PoseRecord {
            t,
            device: "tool".into(),
            parent: "bench".into(),
            pose: Pose::from_translation([
                0.5 + 0.1 * (t * 0.3).sin(),
                0.1 * (t * 0.2).cos(),
                0.05,
            ]),
        }));
        if i % 1800 == 600 {
            records.push(Record::Speech(SpeechRecord {
                t,
                text: "glue a point here".into(),
                words: vec![],
            }));
        }
        for (offset, pressed) in [(660, true), (690, false)] {
            if i % 1800 == offset {
                records.push(Record::Button(ButtonRecord {
                    t,
                    device: "tool".into(),
                    pressed,
                }));
            }
        }
    }
    Recording {
        header: Some(Header {
            version: 1,
            bench: "bench-a".into(),
            reference_frame: "bench".into(),
        }),
        records,
    }
}

#[test]
fn inspect_summarises_a_long_recording() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("long.jsonl");
    duet_edge::write_jsonl(&long_recording(), &path).unwrap();
    let out = duet(&["record", "inspect", path.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("duration: 239.983 s"), "{text}");
    assert!(text.contains("pose: 14400 samples (60.0 Hz)"), "{text}");
    assert!(text.contains("speech: 8 utterances"), "{text}");
    assert!(text.contains("button: 16 events (8 presses)"), "{text}");
    assert!(text.contains("workpiece in bench"), "{text}");
    assert_eq!(text.matches("glue a point here").count(), 8, "{text}");
    assert_eq!(text.matches("held 0.50 s").count(), 8, "{text}");
}

#[test]
fn a_bad_line_is_named_with_exit_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.jsonl");
    let mut text = String::new();
    let mut buf = Vec::new();
    duet_edge::recording::write_jsonl_to(&long_recording(), &mut buf).unwrap();
    for (i, line) in String::from_utf8(buf).unwrap().lines().enumerate() {
        if i == 1234 {
            text.push_str(r#"{"type":"pose","t":20.5,"device":"tool","parent":"bench","pose":{"p":[0.6,0.07],"q":[0,0,0,1]}}"#);
        } else {
            text.push_str(line);
        }
        text.push('\n');
    }
    std::fs::write(&path, text).unwrap();
    let out = duet(&["record", "inspect", path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("bad.jsonl:1235: pose record, field `pose.p`"),
        "{err}"
    );
    assert!(out.stdout.is_empty());
}

fn convert(a: &Path, b: &Path) -> std::process::Output {
    duet(&[
        "record",
        "convert",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
    ])
}

#[test]
fn convert_is_lossless_and_writes_nothing_on_error() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.jsonl");
    let m = dir.path().join("a.mcap");
    let b = dir.path().join("b.jsonl");
    duet_edge::write_jsonl(&long_recording(), &a).unwrap();
    assert!(convert(&a, &m).status.success());
    assert!(convert(&m, &b).status.success());
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());

    let bad = dir.path().join("bad.jsonl");
    std::fs::write(&bad, "{\"type\":\"header\",\"version\":1,\"bench\":\"b\",\"reference_frame\":\"bench\"}\n{oops\n").unwrap();
    let out_path = dir.path().join("never.mcap");
    let out = convert(&bad, &out_path);
    assert_eq!(out.status.code(), Some(2));
    assert!(!out_path.exists());
    let out = convert(&a, &dir.path().join("x.txt"));
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown recording format"));
}

#[test]
fn version_is_printed() {
    let out = duet(&["--version"]);
    assert!(String::from_utf8(out.stdout).unwrap().starts_with("duet "));
}

/// `duet plan` rejects a bad problem file and an unknown workcell file with exit code 2, a
/// message naming the file, and no `--out` file.
#[test]
fn plan_rejects_bad_inputs_with_exit_code_2_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let bench = root.join("workcells/bench.toml");
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, "{\"version\": 1, \"ovcs\": [oops\n").unwrap();
    let out_path = dir.path().join("plan.json");
    let plan = |problem: &Path, cell: &Path| {
        duet(&[
            "plan",
            problem.to_str().unwrap(),
            "--workcell",
            cell.to_str().unwrap(),
            "--time-limit",
            "0.5",
            "--out",
            out_path.to_str().unwrap(),
        ])
    };
    let out = plan(&bad, &bench);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.json:1:"), "{err}");
    assert!(!out_path.exists());
    assert!(out.stdout.is_empty());

    let missing = dir.path().join("no-such-cell.toml");
    let out = plan(&root.join("recordings/showcase1.jsonl"), &missing);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no-such-cell.toml"), "{err}");
    assert!(!out_path.exists());
    assert!(out.stdout.is_empty());
}

/// `duet plan --moves N --nodes M` ignores the clock: a 0.05 s and a 5 s time limit give the
/// same plan (all but the measured solve time); `--moves 0` is refused, and so is a
/// `--table-memory` beyond what can be addressed.
#[test]
fn plan_with_work_limits_is_reproducible_whatever_the_time_limit() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let full = dir.path().join("full.json");
    let out = duet(&[
        "compile",
        root.join("recordings/showcase1.jsonl").to_str().unwrap(),
        "--format",
        "json",
        "--out",
        full.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // the first five glue points only, to keep a debug build quick
    let mut p: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&full).unwrap()).unwrap();
    p["ovcs"].as_array_mut().unwrap().truncate(5);
    let small = dir.path().join("small.json");
    std::fs::write(&small, serde_json::to_string(&p).unwrap()).unwrap();
    let bench = root.join("workcells/bench.toml");
    let plan = |limit: &str, moves: &str| {
        let out = duet(&[
            "plan",
            small.to_str().unwrap(),
            "--workcell",
            bench.to_str().unwrap(),
            "--time-limit",
            limit,
            "--moves",
            moves,
            "--nodes",
            "2000",
        ]);
        let plan = serde_json::from_slice::<serde_json::Value>(&out.stdout).ok();
        (out, plan)
    };
    let (out, a) = plan("0.05", "400");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (_, b) = plan("5", "400");
    let (mut a, mut b) = (a.unwrap(), b.unwrap());
    for p in [&mut a, &mut b] {
        p.as_object_mut().unwrap().remove("solve_time");
    }
    assert_eq!(a, b);
    let (out, _) = plan("1", "0");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--moves 0"));
    let out = duet(&[
        "plan",
        small.to_str().unwrap(),
        "--workcell",
        bench.to_str().unwrap(),
        "--table-memory",
        "99999999999999999",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--table-memory 99999999999999999 MB"), "{err}");
    assert!(out.stdout.is_empty());
}
