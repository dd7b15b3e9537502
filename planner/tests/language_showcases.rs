#![allow(clippy::unwrap_used)]
//! The paper's four showcases compile to the right tasks and constraints; the `.ovc` text
//! and the JSON round-trip; a bench without a trigger (dwells) gives the same problem.

use duet_planner::language::{check::check, compile, ovc_text, showcases::showcase};
use duet_protocol::{Problem, Record};

fn compiled(n: u32) -> Problem {
    compile(&showcase(n)).unwrap_or_else(|e| panic!("showcase {n}: {e}"))
}

fn actions(p: &Problem, kind: &str) -> usize {
    p.ovcs
        .iter()
        .flat_map(|o| &o.actions)
        .filter(|a| a.kind == kind)
        .count()
}

#[test]
fn showcase_1_is_23_unconstrained_points() {
    let p = compiled(1);
    assert_eq!(p.ovcs.len(), 23);
    assert_eq!(actions(&p, "glue"), 23);
    assert!(p.constraints.is_empty());
    assert_eq!(p.locations.len(), 23);
    assert!(p.locations.values().all(|l| l.frame == "workpiece"));
}

#[test]
fn showcase_2_orders_some_points() {
    let p = compiled(2);
    assert_eq!(p.ovcs.len(), 20);
    assert_eq!(p.constraints.len(), 8);
    assert_eq!(
        p.constraints
            .iter()
            .filter(|c| c.max_gap == Some(5.0))
            .count(),
        1
    );
    assert_eq!(
        p.groups.len(),
        2,
        "`here and here then … here and here` orders two groups"
    );
}

#[test]
fn showcase_3_teaches_and_uses_templates() {
    let p = compiled(3);
    assert_eq!(p.storages["small bolt storage"].locations.len(), 6);
    assert_eq!(p.storages["big bolt storage"].locations.len(), 4);
    assert_eq!(
        p.storages["small bolt storage"].corners,
        vec!["loc_1", "loc_2", "loc_3", "loc_4"]
    );
    assert_eq!(p.storages["small bolt storage"].locations[0], "loc_5");
    assert_eq!(p.templates.len(), 2);
    for t in p.templates.values() {
        assert_eq!(
            (t.ovcs.len(), t.constraints.len(), t.parameters.len()),
            (2, 1, 1)
        );
        assert_eq!(t.constraints[0].max_gap, Some(10.0));
    }
    // 2 teachings + 8 template uses, 2 OVCs each, + 7 points
    assert_eq!(p.ovcs.len(), 2 * 2 + 8 * 2 + 7);
    assert_eq!(actions(&p, "pick"), 2 + 8);
    assert_eq!(actions(&p, "place"), 2 + 8);
    // each template use keeps its internal order; `then` between two uses orders groups
    let gap10 = p
        .constraints
        .iter()
        .filter(|c| c.max_gap == Some(10.0))
        .count();
    assert_eq!(gap10, 10);
    assert!(
        p.constraints
            .iter()
            .any(|c| p.groups.contains_key(&c.first) && p.groups.contains_key(&c.then))
    );
    assert!((150.0..200.0).contains(&showcase(3).duration()));
}

#[test]
fn showcase_4_has_the_papers_sentence() {
    let rec = showcase(4);
    let sentence = "First glue a small bolt here and then within 20 seconds make a point here and then make a point here in 2 seconds";
    assert!(
        rec.records
            .iter()
            .any(|r| matches!(r, Record::Speech(s) if s.text == sentence))
    );
    let p = compiled(4);
    let g20: Vec<_> = p
        .constraints
        .iter()
        .filter(|c| c.max_gap == Some(20.0))
        .collect();
    assert_eq!(g20.len(), 1);
    let members = &p.groups[&g20[0].first];
    assert_eq!(members.len(), 2, "StartsAfterEnd([O1, O2], O3, 20)");
    let o1 = p.ovc(&members[0]).unwrap();
    let o2 = p.ovc(&members[1]).unwrap();
    assert_eq!(o1.actions[0].kind, "glue");
    assert_eq!(
        (o2.actions[0].kind.as_str(), o2.actions[1].kind.as_str()),
        ("pick", "place")
    );
    assert_eq!(
        o2.actions[0].locations,
        p.storages["small bolt storage"].locations
    );
    assert_eq!(
        o2.actions[1].locations, o1.actions[0].locations,
        "placed where the glue went"
    );
    let o4 = p
        .ovc(
            &p.constraints
                .iter()
                .find(|c| c.first == g20[0].then)
                .unwrap()
                .then,
        )
        .unwrap();
    assert_eq!(o4.actions[0].duration, Some([1.7, 2.3]));
    assert_eq!(p.templates.len(), 2);
    assert!(p.ovcs.len() >= 25, "{}", p.ovcs.len());
}

#[test]
fn every_showcase_checks_and_round_trips() {
    for n in 1..=4 {
        let p = compiled(n);
        assert_eq!(check(&p), vec![], "showcase {n}");
        let text = ovc_text::to_text(&p);
        let (back, _) = ovc_text::parse(&text, "x.ovc").unwrap();
        assert_eq!(back, p, "showcase {n} .ovc round trip");
        let json = serde_json::to_string_pretty(&p).unwrap();
        assert_eq!(ovc_text::read_checked(&json, "x.json").unwrap(), p);
        assert_eq!(ovc_text::read_checked(&text, "x.ovc").unwrap(), p);
    }
}

#[test]
fn a_bench_without_trigger_uses_dwells() {
    let mut rec = showcase(2);
    let with = compile(&rec).unwrap();
    rec.records.retain(|r| !matches!(r, Record::Button(_)));
    let without = compile(&rec).unwrap();
    assert_eq!(without.ovcs, with.ovcs);
    assert_eq!(without.constraints, with.constraints);
    for (name, l) in &with.locations {
        let d = without.locations[name].pose.distance(&l.pose);
        assert!(d < 0.002, "{name} differs by {d} m");
    }
}

#[test]
fn a_missing_press_is_a_count_mismatch_naming_the_utterance() {
    let mut rec = showcase(1);
    let first_press = rec
        .records
        .iter()
        .position(|r| matches!(r, Record::Button(b) if b.pressed))
        .unwrap();
    rec.records.remove(first_press);
    let e = compile(&rec).unwrap_err();
    assert!(
        e.to_string().contains(
            "\"Glue a point here and here and here and here\" has 4 location denominator(s)"
        ),
        "{e}"
    );
}
