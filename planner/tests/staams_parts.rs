//! Travels split into timed parts: the other arm may be near a path's start while the arm
//! is still at its end, and no sooner.

use std::sync::Arc;

use duet_planner::staams::{
    ActionSpec, ClashOracle, Instance, InstanceBuilder, Occupancy, PartTiming, Sequences, Stations,
    VertexClash, Visit, evaluate, validate,
};

/// Arm 0's roadmap is a line of five vertices, home (0) to the board (4); arm 1 has home
/// (0) and the board (1). Arm 0 near the board (vertices 3 and 4) clashes with arm 1 at
/// it. Split, arm 0's travels have four parts, one edge in each quarter of the travel.
fn oracle(split: bool) -> VertexClash {
    let path = |a: usize, f: usize, t: usize| -> Vec<usize> {
        let (f, t) = if a == 0 { (f * 4, t * 4) } else { (f, t) };
        if f <= t {
            (f..=t).collect()
        } else {
            (t..=f).rev().collect()
        }
    };
    let clashing = |v0: usize, v1: usize| v0 >= 3 && v1 == 1;
    let mut vc = VertexClash::new([5, 2], [&[0, 4], &[0, 1]], path, clashing);
    if split {
        for (f, t) in [(0, 1), (1, 0)] {
            let vs = path(0, f, t);
            let parts: Vec<(PartTiming, Vec<usize>)> = (0..4)
                .map(|j| {
                    let timing = PartTiming {
                        from: j as f64 / 4.0,
                        to: (j + 1) as f64 / 4.0,
                    };
                    (timing, vs[j..=j + 1].to_vec())
                })
                .collect();
            vc.split_travel(0, f, t, &parts);
        }
    }
    vc
}

/// Each arm glues the board once (2 s): the right arm's travels take 1 s, the left arm's
/// 5 s. The left arm's glue comes first in neither order: the decoder times the right arm
/// first (it can start sooner).
fn board(split: bool) -> (Instance, Sequences) {
    let mut b = InstanceBuilder::new();
    let arms = [b.arm("left"), b.arm("right")];
    let l = b.location("board", None);
    for a in arms {
        b.station(a, l);
    }
    let glue = || vec![ActionSpec::new("glue", Some([2.0, 2.0]), vec![l])];
    let left = b.task("o1", vec![arms[0]], glue());
    let right = b.task("o2", vec![arms[1]], glue());
    let travel = |a: usize, f: usize, t: usize| {
        if f == t {
            0.0
        } else if a == 0 {
            5.0
        } else {
            1.0
        }
    };
    let inst = b
        .build(travel, Arc::new(oracle(split)) as Arc<dyn ClashOracle>)
        .expect("instance");
    let visit = |task| Visit {
        task,
        stations: Stations::from_slice(&[1]),
    };
    let seqs = Sequences {
        arms: vec![vec![visit(left)], vec![visit(right)]],
    };
    (inst, seqs)
}

#[test]
fn a_split_travel_leaves_while_the_other_arm_is_still_at_the_board() {
    // The right arm is near the board during [0, 4] (in, glue, out). The left arm's last
    // two parts (vertices 2-3 and 3-4) are occupied from 2.5 s and 3.75 s after departure
    // on, so it may leave at 1.5 s and arrive at 6.5 s; the whole path clashing made it
    // wait until 4 s and arrive at 9 s.
    let start = |split| {
        let (inst, seqs) = board(split);
        let ev = evaluate(&inst, &seqs).expect("timed");
        validate(&inst, &ev.schedule).expect("valid");
        ev.schedule
            .entries
            .iter()
            .find(|e| e.arm == 0)
            .map(|e| e.start)
            .expect("left glue")
    };
    assert!((start(false) - 9.0).abs() < 1e-9, "{}", start(false));
    assert!((start(true) - 6.5).abs() < 1e-9, "{}", start(true));
}

#[test]
fn parts_are_shares_of_the_travel() {
    let (inst, _) = board(true);
    let w = inst.windows(0, Occupancy::Travel(0, 1), 10.0, 15.0);
    let got: Vec<(usize, f64, f64)> = w.to_vec();
    assert_eq!(
        got,
        vec![
            (0, 10.0, 11.25),
            (1, 11.25, 12.5),
            (2, 12.5, 13.75),
            (3, 13.75, 15.0)
        ]
    );
    // a dwell and an unsplit travel are one part over their interval
    assert_eq!(
        inst.windows(1, Occupancy::Travel(0, 1), 0.0, 1.0).to_vec(),
        vec![(0, 0.0, 1.0)]
    );
    let (go, at) = (Occupancy::Travel(0, 1), Occupancy::Dwell(1));
    assert!(inst.clashes(0, go, at));
    assert!(!inst.clashes_part(0, go, 1, at, 0));
    assert!(inst.clashes_part(0, go, 2, at, 0));
    // what the bounds may assume: the two can overlap in time
    assert!(!inst.clashes_surely(0, go, at));
    assert!(inst.clashes_surely(0, Occupancy::Dwell(1), at));
}

#[test]
fn the_schedule_validator_refuses_a_part_that_overlaps_a_clash() {
    // the split timing, with the left arm leaving 1.5 s early (at 0 s): its part over
    // vertices 2-3 (2.5-3.75 s) meets the right arm at the board (1-3 s) and leaving it
    let (inst, seqs) = board(true);
    let mut s = evaluate(&inst, &seqs).expect("timed").schedule;
    for seg in &mut s.timelines[0] {
        match seg.occupancy {
            Occupancy::Dwell(0) if seg.start == 0.0 => seg.end -= 1.5,
            Occupancy::Travel(0, 1) => {
                seg.start -= 1.5;
                seg.end -= 1.5;
            }
            Occupancy::Dwell(1) => seg.start -= 1.5,
            _ => {}
        }
    }
    for e in s.entries.iter_mut().filter(|e| e.arm == 0) {
        e.start -= 1.5;
        e.end -= 1.5;
    }
    let err = validate(&inst, &s).expect_err("a clash");
    assert!(err.to_string().contains("arms clash"), "{err}");
}
