#![allow(clippy::unwrap_used)]
//! Every example sentence quoted in the paper (Sections IV and VI) compiles to the tasks and
//! constraints it describes.

use duet_planner::language::{LanguageError, Session};
use duet_protocol::recording::FrameRecord;
use duet_protocol::{Pose, Problem};

fn at(x: f64, y: f64) -> Pose {
    Pose::from_translation([x, y, 0.05])
}

fn demos(n: usize, base: f64) -> Vec<Pose> {
    (0..n).map(|i| at(base + 0.03 * i as f64, 0.1)).collect()
}

fn heres(text: &str) -> usize {
    text.split_whitespace()
        .filter(|w| {
            w.trim_matches(|c: char| !c.is_alphanumeric())
                .eq_ignore_ascii_case("here")
        })
        .count()
}

/// A session with a workpiece frame and both bolt storages shown.
fn session() -> Session {
    let mut s = Session::new("bench");
    s.add_frame(&FrameRecord {
        t: 0.0,
        name: "workpiece".into(),
        parent: "bench".into(),
        pose: Pose::from_xyz_yaw([0.5, 0.0, 0.02], 0.1),
    })
    .unwrap();
    for (name, y) in [("small bolt storage", -0.3), ("big bolt storage", 0.3)] {
        let text = format!(
            "Showing {name} corner here corner here corner here corner here location here location here location here"
        );
        let mut poses = vec![at(0.2, y), at(0.3, y), at(0.3, y + 0.1), at(0.2, y + 0.1)];
        poses.extend((0..3).map(|i| at(0.22 + 0.03 * i as f64, y + 0.05)));
        s.utterance_with_locations(&text, &poses).unwrap();
    }
    s
}

fn say(s: &mut Session, text: &str) -> duet_planner::UtteranceEffect {
    let n = heres(text);
    s.utterance_with_locations(text, &demos(n, 0.4))
        .unwrap_or_else(|e| panic!("{text}: {e}"))
}

fn kinds(p: &Problem, ovc: &str) -> Vec<String> {
    p.ovc(ovc)
        .unwrap()
        .actions
        .iter()
        .map(|a| format!("{} {}", a.kind, a.object))
        .collect()
}

#[test]
fn glue_a_point_here() {
    let mut s = session();
    let e = say(&mut s, "Glue a point [here]");
    let p = s.problem();
    assert_eq!(e.ovcs, vec!["o1"]);
    assert_eq!(kinds(&p, "o1"), vec!["glue point"]);
    let loc = &p.ovcs[0].actions[0].locations[0];
    assert_eq!(
        p.locations[loc].frame, "workpiece",
        "implicit poses are stored relative to the workpiece"
    );
}

#[test]
fn storages_are_framed_at_the_mean_of_their_corners() {
    let s = session();
    let p = s.problem();
    let st = &p.storages["small bolt storage"];
    assert_eq!((st.corners.len(), st.locations.len()), (4, 3));
    assert_eq!(st.corners, vec!["loc_1", "loc_2", "loc_3", "loc_4"]);
    let f = &p.frames["small bolt storage"];
    assert_eq!(f.parent, "bench");
    assert!(
        (f.pose.p[0] - 0.25).abs() < 1e-9 && (f.pose.p[1] + 0.25).abs() < 1e-9,
        "{:?}",
        f.pose
    );
    // a slot is stored in the storage frame: 0.22 - 0.25 = -0.03
    let slot = &p.locations[&st.locations[0]];
    assert_eq!(slot.frame, "small bolt storage");
    assert!((slot.pose.p[0] + 0.03).abs() < 1e-9);
}

#[test]
fn the_same_location_is_the_last_location() {
    let mut s = session();
    say(
        &mut s,
        "First glue a point [here] and then place a bolt to [the same location]",
    );
    let p = s.problem();
    assert_eq!(p.ovcs.len(), 2);
    assert_eq!(kinds(&p, "o2"), vec!["place bolt"]);
    assert_eq!(
        p.ovcs[0].actions[0].locations,
        p.ovcs[1].actions[0].locations
    );
    assert_eq!(p.constraints.len(), 1);
    assert_eq!(
        (
            p.constraints[0].first.as_str(),
            p.constraints[0].then.as_str()
        ),
        ("o1", "o2")
    );
}

#[test]
fn pick_from_a_storage_may_use_any_slot() {
    let mut s = session();
    say(&mut s, "Pick a bolt from the small bolt storage");
    say(&mut s, "Pick up a big bolt from the big bolt storage.");
    let p = s.problem();
    assert_eq!(
        p.ovcs[0].actions[0].locations,
        p.storages["small bolt storage"].locations
    );
    assert_eq!(p.ovcs[1].actions[0].object, "big bolt");
    assert_eq!(
        p.ovcs[1].actions[0].locations,
        p.storages["big bolt storage"].locations
    );
}

#[test]
fn a_task_with_a_time_constraint() {
    let mut s = session();
    // "Glue a small bolt here within 5 seconds" with no template of that name: glue the object.
    say(&mut s, "Glue a small bolt here within 5 seconds");
    let p = s.problem();
    assert_eq!(kinds(&p, "o1"), vec!["glue small bolt"]);
    assert_eq!(p.ovcs[0].actions[0].duration, Some([0.0, 5.0]));
    say(&mut s, "Glue a point [here] for 2 seconds.");
    assert_eq!(s.problem().ovcs[1].actions[0].duration, Some([1.7, 2.3]));
}

#[test]
fn template_teaching_and_use() {
    let mut s = session();
    let e = say(
        &mut s,
        "Glue a point here then pick up a small bolt from a small bolt storage and place it to the same location.",
    );
    assert_eq!(e.ovcs.len(), 2, "glue, and one pick-and-place OVC");
    let p = s.problem();
    assert_eq!(kinds(&p, "o2"), vec!["pick small bolt", "place small bolt"]);
    assert_eq!(
        p.ovcs[1].actions[1].locations,
        p.ovcs[0].actions[0].locations
    );
    let e = say(&mut s, "This task is called [glue a small bolt]");
    assert_eq!(e.taught.as_deref(), Some("glue a small bolt"));
    let p = s.problem();
    let t = &p.templates["glue a small bolt"];
    assert_eq!(t.ovcs.len(), 2);
    assert_eq!(t.constraints.len(), 1);
    assert_eq!(t.parameters.len(), 1);
    assert_eq!(
        p.ovcs.len(),
        2,
        "the demonstrated tasks stay in the problem"
    );

    // "First [glue a small bolt] then glue a point here."  (no here for the template: its
    // taught location is kept)
    let e = say(&mut s, "First glue a small bolt then glue a point here.");
    assert_eq!(e.ovcs.len(), 3);
    let p = s.problem();
    assert_eq!(
        p.ovcs[2].actions[0].locations,
        p.ovcs[0].actions[0].locations
    );
    let last = e.constraints.last().unwrap();
    let g = &p.groups[&last.first];
    assert_eq!(g, &vec!["o3".to_string(), "o4".to_string()]);
    assert_eq!(last.then, "o5");
    assert_eq!(s.taught_templates().len(), 1);
}

#[test]
fn nested_relations() {
    let mut s = session();
    let e = say(
        &mut s,
        "First glue a point [here] then within 5 seconds first glue a point [here] then pick a small bolt and place it to the same location.",
    );
    let p = s.problem();
    assert_eq!(e.ovcs.len(), 3);
    assert_eq!(kinds(&p, "o3"), vec!["pick small bolt", "place small bolt"]);
    assert_eq!(
        p.ovcs[2].actions[1].locations,
        p.ovcs[1].actions[0].locations
    );
    let cs: Vec<(String, String, Option<f64>)> = p
        .constraints
        .iter()
        .map(|c| (c.first.clone(), c.then.clone(), c.max_gap))
        .collect();
    assert!(cs.contains(&("o2".into(), "o3".into(), None)), "{cs:?}");
    assert!(
        cs.contains(&("o1".into(), "o2".into(), Some(5.0))),
        "{cs:?}"
    );
    assert_eq!(cs.len(), 2);
}

#[test]
fn a_join_chain_gives_two_constraints() {
    let mut s = session();
    say(
        &mut s,
        "First glue a big bolt [here] then glue a small bolt [here] then make a point [here].",
    );
    let p = s.problem();
    let cs: Vec<(&str, &str)> = p
        .constraints
        .iter()
        .map(|c| (c.first.as_str(), c.then.as_str()))
        .collect();
    assert_eq!(cs, vec![("o1", "o2"), ("o2", "o3")]);
    assert_eq!(kinds(&p, "o3"), vec!["glue point"]);
}

#[test]
fn pick_then_place_is_one_ovc() {
    let mut s = session();
    let e = say(
        &mut s,
        "First pick a bolt from here and then place it to here.",
    );
    assert_eq!(e.ovcs.len(), 1);
    assert_eq!(kinds(&s.problem(), "o1"), vec!["pick bolt", "place bolt"]);
    assert!(s.problem().constraints.is_empty());
}

#[test]
fn a_time_on_a_relation_is_a_max_gap() {
    let mut s = session();
    say(
        &mut s,
        "First pick a small bolt then within 5 seconds place a big bolt here.",
    );
    let p = s.problem();
    assert_eq!(p.ovcs.len(), 2, "different objects: two OVCs");
    assert_eq!(p.constraints[0].max_gap, Some(5.0));
}

#[test]
fn fillers_and_synonyms_give_the_same_interpretation() {
    let mut a = session();
    say(
        &mut a,
        "Pick a big bolt from the big bolt storage and then place it here",
    );
    let mut b = session();
    say(
        &mut b,
        "Just take that big bolt from hmm the big bolt storage and afterwards place it directly here.",
    );
    assert_eq!(a.problem(), b.problem());
    assert_eq!(a.problem().ovcs.len(), 1);
}

#[test]
fn homophones_are_corrected() {
    let mut s = session();
    say(&mut s, "glue a point here them glue a point here");
    assert_eq!(s.problem().constraints.len(), 1);
}

#[test]
fn showcase_four_sentence_and_figure_eight() {
    let mut s = session();
    say(
        &mut s,
        "First glue a point here then pick a bolt from the small bolt storage then place it to the same location",
    );
    say(&mut s, "this task is called glue a small bolt");
    let before = s.problem().ovcs.len();
    let e = say(
        &mut s,
        "First glue a small bolt here and then within 20 seconds make a point here and then make a point here in 2 seconds",
    );
    let p = s.problem();
    assert_eq!(e.ovcs.len(), 4);
    let o: Vec<&str> = e.ovcs.iter().map(String::as_str).collect();
    assert_eq!(kinds(&p, o[0]), vec!["glue point"]);
    assert_eq!(kinds(&p, o[1]), vec!["pick bolt", "place bolt"]);
    assert_eq!(
        p.ovcs[before + 1].actions[0].locations,
        p.storages["small bolt storage"].locations
    );
    assert_eq!(p.ovcs[before + 3].actions[0].duration, Some([1.7, 2.3]));
    // StartsAfterEnd(O1, O2); StartsAfterEnd([O1, O2], O3, 20); StartsAfterEnd(O3, O4)
    assert_eq!(e.constraints.len(), 3);
    assert_eq!(
        (
            e.constraints[0].first.as_str(),
            e.constraints[0].then.as_str()
        ),
        (o[0], o[1])
    );
    assert_eq!(
        p.groups[&e.constraints[1].first],
        vec![o[0].to_string(), o[1].to_string()]
    );
    assert_eq!(
        (e.constraints[1].then.as_str(), e.constraints[1].max_gap),
        (o[2], Some(20.0))
    );
    assert_eq!(
        (
            e.constraints[2].first.as_str(),
            e.constraints[2].then.as_str()
        ),
        (o[2], o[3])
    );
    assert_eq!(
        e.constraint_texts()[1],
        format!(
            "{} starts after {} ends (within 20 s)",
            o[2], e.constraints[1].first
        )
    );

    let e = say(
        &mut s,
        "First glue a small bolt here then within 5 seconds make a point here for 2 seconds.",
    );
    assert_eq!(e.ovcs.len(), 3);
    assert!(e.tree.starts_with("(S (SPEC"), "{}", e.tree);
}

#[test]
fn a_rejected_utterance_changes_nothing() {
    let mut s = session();
    say(&mut s, "glue a point here");
    let before = s.problem();
    let err = s
        .utterance_with_locations("glue a point here and weld a seam here", &demos(2, 0.4))
        .unwrap_err();
    assert!(
        matches!(&err, LanguageError::UnknownWord { word, .. } if word == "weld"),
        "{err}"
    );
    let err = s
        .utterance_with_locations(
            "glue a point here then place it to the same location",
            &demos(1, 0.4),
        )
        .unwrap_err();
    assert!(
        err.to_string().contains("`it` refers to no object"),
        "{err}"
    );
    let err = s
        .utterance_with_locations("glue a point here and here", &demos(1, 0.4))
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
    assert!(err.to_string().contains("glue a point here and here"));
    let err = s
        .utterance_with_locations("pick a bolt from the medium bolt storage", &[])
        .unwrap_err();
    assert!(err.to_string().contains("unknown word \"medium\""), "{err}");
    let err = s
        .utterance_with_locations("pick a bolt from the red bolt storage", &[])
        .unwrap_err();
    assert!(
        matches!(&err, LanguageError::UnknownStorage { name, .. } if name == "red bolt storage"),
        "{err}"
    );
    let err = s
        .utterance_with_locations("glue a point then here", &[])
        .unwrap_err();
    assert!(
        matches!(&err, LanguageError::NoParse { at, .. } if at == "word 5 \"here\""),
        "{err}"
    );
    let err = s
        .utterance_with_locations("glue a point then", &[])
        .unwrap_err();
    assert!(
        matches!(&err, LanguageError::NoParse { at, .. } if at == "the end"),
        "{err}"
    );
    assert_eq!(s.problem(), before);
    let e = say(&mut s, "glue a point here then glue a point here and here");
    assert_eq!(
        e.ovcs,
        vec!["o2", "o3", "o4"],
        "names continue as if the failures never happened"
    );
    assert_eq!(e.locations, vec!["loc_16", "loc_17", "loc_18"]);
    assert_eq!(
        s.problem_ref().groups.keys().collect::<Vec<_>>(),
        vec!["g1"]
    );
}

#[test]
fn unknown_words_name_the_closest_known_word() {
    let mut s = session();
    let err = s
        .utterance_with_locations("glu a point here", &demos(1, 0.4))
        .unwrap_err();
    match err {
        LanguageError::UnknownWord {
            word,
            closest,
            position,
            ..
        } => {
            assert_eq!(
                (word.as_str(), closest.as_deref(), position),
                ("glu", Some("glue"), 1)
            );
        }
        e => panic!("{e}"),
    }
}

#[test]
fn locations_can_be_named_and_used_by_name() {
    let mut s = session();
    say(&mut s, "glue a point here");
    let e = say(&mut s, "this location is called the hole");
    assert!(e.notes[0].contains("hole"));
    say(&mut s, "pick a small bolt and place it to the hole");
    let p = s.problem();
    assert_eq!(p.ovcs[0].actions[0].locations, vec!["hole"]);
    assert_eq!(p.ovcs[1].actions[1].locations, vec!["hole"]);
    let err = s
        .utterance_with_locations("place a bolt to the left corner", &[])
        .unwrap_err();
    assert!(
        matches!(&err, LanguageError::UnknownLocation { name, .. } if name == "left corner"),
        "{err}"
    );
}

#[test]
fn lines_have_two_locations() {
    let mut s = session();
    say(&mut s, "Make a line from here to here");
    let p = s.problem();
    assert_eq!(p.ovcs.len(), 1);
    assert_eq!(p.ovcs[0].actions[0].object, "line");
    assert_eq!(p.ovcs[0].actions[0].locations.len(), 2);
}

#[test]
fn before_and_after_order_both_ways() {
    let mut s = session();
    say(&mut s, "glue a point here before glue a point here");
    say(&mut s, "glue a point here after glue a point here");
    let c: Vec<(&str, &str)> = s
        .problem_ref()
        .constraints
        .iter()
        .map(|c| (c.first.as_str(), c.then.as_str()))
        .collect();
    assert_eq!(c, vec![("o1", "o2"), ("o4", "o3")]);
}
