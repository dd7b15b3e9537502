#![allow(clippy::unwrap_used)]
//! The incremental session API the planner service uses: fleet templates in, taught
//! templates out, a user-extended lexicon, live demonstration streams.

use std::collections::BTreeMap;
use std::sync::Arc;

use duet_planner::language::{
    BUILTIN_GRAMMAR, BUILTIN_LEXICON, Language, LanguageError, Session, SessionOptions, speech,
};
use duet_protocol::recording::{ButtonRecord, FrameRecord, PoseRecord};
use duet_protocol::{Action, LocationDef, Ovc, Pose, TemplateDef};

fn p(x: f64) -> Pose {
    Pose::from_translation([x, 0.1, 0.0])
}

#[test]
fn fleet_templates_seed_a_session_and_taught_ones_come_out() {
    let mut teacher = Session::new("bench");
    teacher
        .utterance_with_locations(
            "glue a point here then glue a point here",
            &[p(0.1), p(0.2)],
        )
        .unwrap();
    teacher
        .utterance_with_locations("this task is called glue a pair", &[])
        .unwrap();
    let taught = teacher.taught_templates();
    assert_eq!(taught.len(), 1);
    assert_eq!(taught[0].template.parameters.len(), 2);
    assert_eq!(taught[0].locations.len(), 2);

    let mut s = Session::new("bench");
    s.utterance_with_locations("glue a point here", &[p(0.5)])
        .unwrap(); // takes loc_1 here too
    s.add_template(&taught[0].name, &taught[0].template, &taught[0].locations)
        .unwrap();
    let e = s.utterance_with_locations("glue a pair here and here", &[p(0.6), p(0.7)]);
    // "glue a pair here and here": the template has two parameters
    let e = e.unwrap();
    assert_eq!(e.ovcs.len(), 2);
    assert_eq!(e.constraints.len(), 1);
    assert!(
        s.taught_templates().is_empty(),
        "seeded templates are not taught here"
    );
    let err = s
        .utterance_with_locations("glue a pair here", &[p(0.8)])
        .unwrap_err();
    assert!(matches!(err, LanguageError::Template { .. }), "{err}");
}

#[test]
fn a_fleet_template_with_a_missing_location_is_rejected() {
    let mut s = Session::new("bench");
    let t = TemplateDef {
        ovcs: vec![Ovc {
            name: "t1".into(),
            arms: None,
            actions: vec![Action {
                kind: "glue".into(),
                object: "point".into(),
                locations: vec!["nowhere".into()],
                duration: None,
            }],
        }],
        constraints: vec![],
        parameters: vec![],
    };
    let before = s.problem();
    assert!(
        s.add_template("x", &t, &BTreeMap::<String, LocationDef>::new())
            .is_err()
    );
    assert_eq!(s.problem(), before);
}

#[test]
fn the_lexicon_is_extended_without_recompiling() {
    let lexicon = format!("{BUILTIN_LEXICON}\n[extra]\n");
    assert!(
        Language::from_texts(&lexicon, "mine.toml", BUILTIN_GRAMMAR).is_err(),
        "unknown tables are rejected"
    );
    let lexicon = BUILTIN_LEXICON.replace(
        "[verbs]\n",
        "[verbs]\nscrew = \"screw\"\ntighten = \"screw\"\n",
    );
    let lang = Language::from_texts(&lexicon, "mine.toml", BUILTIN_GRAMMAR).unwrap();
    let mut s = Session::with_language("bench", Arc::new(lang), SessionOptions::default());
    s.utterance_with_locations("tighten a bolt here", &[p(0.1)])
        .unwrap();
    assert_eq!(s.problem().ovcs[0].actions[0].kind, "screw");
    assert!(
        Session::new("bench")
            .utterance_with_locations("tighten a bolt here", &[p(0.1)])
            .is_err()
    );
}

#[test]
fn live_streams_align_presses_with_heres() {
    let mut s = Session::new("bench");
    s.add_frame(&FrameRecord {
        t: 0.0,
        name: "workpiece".into(),
        parent: "bench".into(),
        pose: Pose::from_translation([0.5, 0.0, 0.0]),
    })
    .unwrap();
    for k in 0..300 {
        let t = k as f64 / 60.0;
        let pose = Pose::from_translation([0.5 + 0.01 * t, 0.0, 0.0]);
        s.add_pose(&PoseRecord {
            t,
            device: "tool".into(),
            parent: "bench".into(),
            pose,
        })
        .unwrap();
    }
    for t in [1.0, 2.0] {
        s.add_button(&ButtonRecord {
            t,
            device: "tool".into(),
            pressed: true,
        });
        s.add_button(&ButtonRecord {
            t: t + 0.1,
            device: "tool".into(),
            pressed: false,
        });
    }
    let e = s
        .utterance(&speech(0.5, "glue a point here and here", 0.3))
        .unwrap();
    assert_eq!(e.locations.len(), 2);
    let l = &s.problem_ref().locations[&e.locations[1]];
    assert_eq!(l.frame, "workpiece");
    assert!((l.pose.p[0] - 0.0205).abs() < 0.001, "{:?}", l.pose);
    // a press after the window belongs to the next utterance
    s.add_button(&ButtonRecord {
        t: 4.5,
        device: "tool".into(),
        pressed: true,
    });
    let err = s
        .utterance(&speech(3.0, "glue a point here and here", 0.3))
        .unwrap_err();
    assert!(
        matches!(
            err,
            LanguageError::CountMismatch {
                heres: 2,
                demonstrations: 1,
                ..
            }
        ),
        "{err}"
    );
    let bad = PoseRecord {
        t: 6.0,
        device: "tool".into(),
        parent: "nowhere".into(),
        pose: Pose::IDENTITY,
    };
    assert!(s.add_pose(&bad).is_err());
}

#[test]
fn a_live_stream_compiles_like_the_whole_recording() {
    use duet_planner::language::{compile, showcases::showcase};
    use duet_protocol::Record;
    for n in [2, 4] {
        let rec = showcase(n);
        let mut s = Session::new("bench");
        let mut queue: Vec<duet_protocol::recording::SpeechRecord> = Vec::new();
        for r in &rec.records {
            while let Some(u) = queue.first() {
                if s.ready_at(u) > r.t() {
                    break;
                }
                let u = queue.remove(0);
                s.utterance(&u).unwrap();
            }
            match r {
                Record::Frame(f) => s.add_frame(f).unwrap(),
                Record::Pose(p) => s.add_pose(p).unwrap(),
                Record::Button(b) => s.add_button(b),
                Record::Speech(u) => queue.push(u.clone()),
                Record::Header(_) => {}
            }
        }
        for u in queue {
            s.utterance(&u).unwrap();
        }
        assert_eq!(s.problem(), compile(&rec).unwrap(), "showcase {n}");
        assert_eq!(s.taught_templates().len(), if n == 4 { 2 } else { 0 });
    }
}

#[test]
fn the_committed_data_files_load_from_disk() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("lexicon");
    let lang = Language::load(&dir).unwrap();
    assert!(
        lang.parse_text("first glue a point here then glue a point here")
            .unwrap()
            .starts_with("(S (SPEC (CHAIN")
    );
    let missing = Language::load(std::path::Path::new("/nonexistent")).unwrap_err();
    assert!(
        missing.to_string().contains("/nonexistent/lexicon.toml"),
        "{missing}"
    );
}

#[test]
fn a_time_between_pick_and_place_of_one_object_is_refused() {
    let mut s = Session::new("bench");
    let err = s
        .utterance_with_locations(
            "pick a bolt from here then within 5 seconds place it here",
            &[p(0.1), p(0.2)],
        )
        .unwrap_err();
    assert!(err.to_string().contains("one task"), "{err}");
    assert!(s.problem().ovcs.is_empty());
}
