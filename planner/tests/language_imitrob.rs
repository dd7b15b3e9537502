#![allow(clippy::unwrap_used)]
//! The paper's authors' own 66 test sentences (`tests/data/imitrob_test_sentences.txt`):
//! every in-domain one compiles to the right tasks; every other one is rejected with an
//! error naming the word (or name) it does not know.

use duet_planner::language::{LanguageError, Session};
use duet_protocol::Pose;

const SENTENCES: &str = include_str!("data/imitrob_test_sentences.txt");

fn heres(text: &str) -> usize {
    text.split_whitespace()
        .filter(|w| w.eq_ignore_ascii_case("here"))
        .count()
}

fn session() -> Session {
    let mut s = Session::new("bench");
    for (name, y) in [("small cube storage", -0.3), ("small bolt storage", 0.3)] {
        let text = format!("showing {name} corner here corner here location here location here");
        let poses: Vec<Pose> = (0..4)
            .map(|i| Pose::from_translation([0.2 + 0.05 * i as f64, y, 0.0]))
            .collect();
        s.utterance_with_locations(&text, &poses).unwrap();
    }
    s
}

/// Expected (OVCs, constraints) for in-domain sentences, by 1-based line.
fn expected(line: usize) -> Option<(usize, usize)> {
    Some(match line {
        1 => (2, 1),
        3 => (1, 0),
        4..=6 => (2, 1),
        27 => (2, 0),
        28 => (3, 0),
        29 => (3, 1),
        30 => (3, 1),
        31 | 32 => (3, 1),
        33 => (0, 0), // "This action is called glue a cube": a template, no new task
        60 => (3, 2),
        62 => (1, 0),
        63 | 64 => (3, 1),
        _ => return None,
    })
}

#[test]
fn imitrob_sentences() {
    let mut s = session();
    let (mut ok, mut rejected) = (0, 0);
    let mut report = Vec::new();
    for (i, text) in SENTENCES.lines().enumerate() {
        let line = i + 1;
        let poses: Vec<Pose> = (0..heres(text))
            .map(|k| Pose::from_translation([0.5 + 0.02 * k as f64, 0.0, 0.0]))
            .collect();
        let result = s.utterance_with_locations(text, &poses);
        match (expected(line), result) {
            (Some((ovcs, constraints)), Ok(e)) => {
                assert_eq!(
                    (e.ovcs.len(), e.constraints.len()),
                    (ovcs, constraints),
                    "line {line} {text:?}: {e:?}"
                );
                ok += 1;
            }
            (None, Err(e)) => {
                match &e {
                    LanguageError::UnknownWord { word, .. } => assert!(
                        text.to_lowercase().contains(word.as_str()),
                        "line {line}: {e}"
                    ),
                    LanguageError::UnknownLocation { name, .. } => {
                        assert_eq!(name, "corner", "line {line}: {e}")
                    }
                    other => panic!("line {line} {text:?}: expected an unknown word, got {other}"),
                }
                report.push(format!("{line}: {e}"));
                rejected += 1;
            }
            (Some(_), Err(e)) => panic!("line {line} {text:?} should compile: {e}"),
            (None, Ok(e)) => panic!("line {line} {text:?} should be rejected, got {e:?}"),
        }
    }
    println!("{}", report.join("\n"));
    println!("imitrob: {ok} compiled, {rejected} rejected");
    assert_eq!(ok + rejected, 66);
    assert_eq!(ok, 16);
    let t = &s.problem_ref().templates["glue a cube"];
    assert_eq!(t.ovcs.len(), 3, "the tasks of line 32");
}
