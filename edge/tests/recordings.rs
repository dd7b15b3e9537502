//! Recording readers and writers: lossless JSONL ↔ MCAP, and errors that name where.
#![allow(missing_docs, clippy::unwrap_used)]

use duet_edge::recording::{
    mcap_bytes, parse_jsonl, parse_mcap, read_recording, write_jsonl_to, write_recording,
};
use duet_protocol::Pose;
use duet_protocol::recording::{
    ButtonRecord, FrameRecord, Header, PoseRecord, Record, Recording, SpeechRecord, Word,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A seeded recording: `seconds` of 60 Hz poses, presses and utterances every ~10 s.
fn synthetic(seconds: f64, seed: u64) -> Recording {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut records = vec![Record::Frame(FrameRecord {
        t: 0.0,
        name: "workpiece".into(),
        parent: "bench".into(),
        pose: Pose::from_xyz_yaw([0.55, 0.02, 0.03], 0.174),
    })];
    let n = (seconds * 60.0) as usize;
    for i in 0..n {
        let t = i as f64 / 60.0;
        records.push(Record::Pose(PoseRecord {
            t,
            device: "tool".into(),
            parent: "bench".into(),
            pose: Pose::from_xyz_yaw(
                [
                    0.5 + rng.random_range(-0.2..0.2),
                    rng.random_range(-0.3..0.3),
                    0.05,
                ],
                rng.random_range(-3.0..3.0),
            ),
        }));
        if i % 600 == 300 {
            records.push(Record::Speech(SpeechRecord {
                t,
                text: "glue a point here".into(),
                words: ["glue", "a", "point", "here"]
                    .iter()
                    .enumerate()
                    .map(|(k, w)| Word {
                        w: w.to_string(),
                        t0: t + k as f64 * 0.3,
                        t1: t + (k + 1) as f64 * 0.3,
                    })
                    .collect(),
            }));
        }
        if i % 600 == 372 {
            records.push(Record::Button(ButtonRecord {
                t,
                device: "tool".into(),
                pressed: true,
            }));
        }
        if i % 600 == 390 {
            records.push(Record::Button(ButtonRecord {
                t,
                device: "tool".into(),
                pressed: false,
            }));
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

/// Compares two recordings, naming the first record that differs (not dumping both).
fn same(a: &Recording, b: &Recording) {
    assert_eq!(a.header, b.header);
    assert_eq!(a.records.len(), b.records.len(), "record counts differ");
    if let Some(i) = (0..a.records.len()).find(|&i| a.records[i] != b.records[i]) {
        panic!(
            "record {i} differs: {:?} vs {:?}",
            a.records[i], b.records[i]
        );
    }
}

fn jsonl(rec: &Recording) -> String {
    let mut buf = Vec::new();
    write_jsonl_to(rec, &mut buf).unwrap();
    String::from_utf8(buf).unwrap()
}

#[test]
fn jsonl_to_mcap_to_jsonl_is_lossless() {
    let rec = synthetic(200.0, 7);
    let text = jsonl(&rec);
    let parsed = parse_jsonl(&text, "a.jsonl".as_ref()).unwrap();
    same(&parsed, &rec);
    let bytes = mcap_bytes(&parsed).unwrap();
    let back = parse_mcap(&bytes, "a.mcap".as_ref()).unwrap();
    same(&back, &rec);
    assert!(
        jsonl(&back) == text,
        "JSONL → MCAP → JSONL must give the same bytes"
    );
}

#[test]
fn files_round_trip_through_both_formats() {
    let dir = tempfile::tempdir().unwrap();
    let rec = synthetic(20.0, 1);
    let j = dir.path().join("r.jsonl");
    let m = dir.path().join("r.mcap");
    write_recording(&rec, &j).unwrap();
    let from_j = read_recording(&j).unwrap();
    write_recording(&from_j, &m).unwrap();
    same(&read_recording(&m).unwrap(), &rec);
    // No temporary files are left beside the outputs.
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
}

const HEADER: &str = r#"{"type":"header","version":1,"bench":"bench-a","reference_frame":"bench"}"#;

fn err_of(body: &str) -> String {
    let text = format!("{HEADER}\n{body}\n");
    parse_jsonl(&text, "x.jsonl".as_ref())
        .unwrap_err()
        .to_string()
}

#[test]
fn errors_name_file_line_and_field() {
    let e = err_of(
        r#"{"type":"pose","t":1.0,"device":"tool","parent":"bench","pose":{"p":[0.6,0.07],"q":[0,0,0,1]}}"#,
    );
    assert!(
        e.starts_with("x.jsonl:2: pose record, field `pose.p`"),
        "{e}"
    );
    assert!(e.contains("length 2"), "{e}");

    let e = err_of(r#"{"type":"button","t":1.0,"pressed":true}"#);
    assert!(e.starts_with("x.jsonl:2: button record"), "{e}");
    assert!(e.contains("device"), "{e}");

    let e = err_of(r#"{"type":"button","t":"soon","device":"tool","pressed":true}"#);
    assert!(e.contains("field `t`"), "{e}");

    let e = err_of(r#"{"type":"gesture","t":1.0}"#);
    assert!(
        e.contains("x.jsonl:2: unknown record type `gesture`"),
        "{e}"
    );

    let e = err_of(r#"{"t":1.0}"#);
    assert!(e.contains("missing field `type`"), "{e}");

    let e = err_of(
        r#"{"type":"pose","t":1.0,"device":"tool","parent":"bench","pose":{"p":[NaN,0,0],"q":[0,0,0,1]}}"#,
    );
    assert!(e.starts_with("x.jsonl:2: bad JSON"), "{e}");

    let e = err_of(
        r#"{"type":"pose","t":1.0,"device":"tool","parent":"bench","pose":{"p":[0,0,0],"q":[0,0,0,3]}}"#,
    );
    assert!(e.contains("field `pose`") && e.contains("norm"), "{e}");

    let e = err_of(
        "{\"type\":\"button\",\"t\":2.0,\"device\":\"tool\",\"pressed\":true}\n{\"type\":\"button\",\"t\":1.5,\"device\":\"tool\",\"pressed\":false}",
    );
    assert!(
        e.starts_with("x.jsonl:3: time goes backwards: t = 1.5 after t = 2"),
        "{e}"
    );

    let e = err_of("{not json");
    assert!(e.starts_with("x.jsonl:2: bad JSON"), "{e}");

    let e = parse_jsonl(
        r#"{"type":"button","t":2.0,"device":"tool","pressed":true}"#,
        "y.jsonl".as_ref(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("y.jsonl:1: the first line must be the header"),
        "{e}"
    );
}

#[test]
fn added_fields_are_accepted() {
    let text = format!(
        "{HEADER}\n{}\n",
        r#"{"type":"button","t":1.0,"device":"tool","pressed":true,"confidence":0.9}"#
    );
    let rec = parse_jsonl(&text, "x.jsonl".as_ref()).unwrap();
    assert_eq!(rec.records.len(), 1);
}

#[test]
fn a_failed_read_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.jsonl");
    std::fs::write(&bad, format!("{HEADER}\n{{oops\n")).unwrap();
    let out = dir.path().join("out.mcap");
    assert!(read_recording(&bad).is_err());
    assert!(!out.exists());
    let corrupt = dir.path().join("c.mcap");
    std::fs::write(&corrupt, b"not an mcap file at all").unwrap();
    let e = read_recording(&corrupt).unwrap_err().to_string();
    assert!(e.contains("c.mcap: not a readable MCAP file"), "{e}");
}
