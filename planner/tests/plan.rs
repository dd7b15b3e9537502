//! End-to-end planning on the real workcells, every plan through the independent validator.

#![allow(clippy::unwrap_used)]

use std::time::Duration;

use duet_planner::language::{compile, showcases::showcase};
use duet_planner::plan::{PlanOptions, plan, validate_plan};
use duet_planner::staams::SolveOptions;
use duet_protocol::Constraint;
use duet_robots::Workcell;

fn cell(name: &str) -> Workcell {
    Workcell::load(format!(
        "{}/../workcells/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

fn opts(secs: f64) -> PlanOptions {
    PlanOptions {
        solve: SolveOptions {
            time_limit: Duration::from_secs_f64(secs),
            ..SolveOptions::default()
        },
        ..PlanOptions::default()
    }
}

#[test]
fn showcase_1_plans_and_validates_on_both_cells() {
    let problem = compile(&showcase(1)).unwrap();
    for name in ["bench", "cell-b"] {
        let c = cell(name);
        let p = plan(&problem, &c, &opts(0.5), &mut |_| {}).unwrap();
        validate_plan(&p, &problem, &c).unwrap();
        assert_eq!(p.trajectories.len(), 2, "{name}");
        assert!(p.makespan >= p.lower_bound && p.lower_bound > 0.0, "{name}");
        // A tampered plan is caught: an action moved away from where the arm is.
        let mut bad = p.clone();
        bad.schedule[0].start += 0.5;
        bad.schedule[0].end += 0.5;
        assert!(validate_plan(&bad, &problem, &c).is_err(), "{name}");
    }
}

#[test]
fn max_gap_shorter_than_travel_is_explained() {
    let mut problem = compile(&showcase(1)).unwrap();
    for o in &mut problem.ovcs {
        o.arms = Some(vec!["left".into()]);
    }
    let (a, b) = (problem.ovcs[0].name.clone(), problem.ovcs[1].name.clone());
    problem.constraints.push(Constraint {
        kind: "starts_after_end".into(),
        first: a,
        then: b,
        max_gap: Some(0.001),
    });
    let e = plan(&problem, &cell("bench"), &opts(0.5), &mut |_| {}).unwrap_err();
    assert!(e.to_string().contains("max_gap"), "{e}");
}

/// Showcase 4 (25 OVCs, 36 locations): before the roadmap's connection phase, loc_32 and
/// loc_33 had IK solutions but no path from home on either arm, so no arm could do them.
/// Showcase 3: its `max_gap`s of 10 s were shorter than the roadmap's travel estimates
/// (sums of rest-to-rest edge times); the certified durations of the blended paths fit.
#[test]
fn showcases_3_and_4_plan_and_validate_on_both_cells() {
    for n in [3, 4] {
        let problem = compile(&showcase(n)).unwrap();
        for name in ["bench", "cell-b"] {
            let c = cell(name);
            let p = plan(&problem, &c, &opts(1.0), &mut |_| {})
                .unwrap_or_else(|e| panic!("showcase {n} on {name}: {e}"));
            validate_plan(&p, &problem, &c).unwrap();
            let ovcs: std::collections::BTreeSet<&String> =
                p.schedule.iter().map(|e| &e.ovc).collect();
            assert_eq!(ovcs.len(), problem.ovcs.len(), "{n} {name}");
            assert!(
                p.makespan >= p.lower_bound && p.lower_bound > 0.0,
                "{n} {name}"
            );
        }
    }
}

#[test]
fn a_location_without_a_path_from_home_is_explained_as_such() {
    let problem = compile(&showcase(4)).unwrap();
    let mut o = opts(0.5);
    o.roadmap.connect_samples = 0;
    let e = plan(&problem, &cell("bench"), &o, &mut |_| {})
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("IK solutions exist")
            && e.contains("no collision-free path from home found within 0 samples"),
        "{e}"
    );
}

/// The at-rest refinement of the clash oracle stays sound: whenever arm 0 dwelling at a
/// station and arm 1 travelling between two stations are allowed together, no configuration
/// along arm 1's roadmap path (edges interpolated finely) touches arm 0 — and likewise with
/// the roles swapped.
#[test]
fn dwell_versus_travel_clearances_are_sound() {
    use duet_planner::plan::travel_path;
    use duet_planner::staams::{Occupancy, ground_on_workcell};
    use rand::{Rng, SeedableRng};
    let problem = compile(&showcase(3)).unwrap();
    let c = cell("bench");
    let g = ground_on_workcell(&problem, &c, &PlanOptions::default().roadmap).unwrap();
    let inst = &g.instance;
    let n = [inst.arms[0].stations.len(), inst.arms[1].stations.len()];
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let mut checked = 0;
    for _ in 0..3000 {
        let rest_arm = rng.random_range(0..2usize);
        let moving = 1 - rest_arm;
        let s = rng.random_range(0..n[rest_arm]);
        let (f, t) = (
            rng.random_range(0..n[moving]),
            rng.random_range(0..n[moving]),
        );
        if f == t {
            continue;
        }
        let (a0, a1) = if rest_arm == 0 {
            (Occupancy::Dwell(s), Occupancy::Travel(f, t))
        } else {
            (Occupancy::Travel(f, t), Occupancy::Dwell(s))
        };
        if inst.clash_oracle().clash(a0, a1) {
            continue;
        }
        checked += 1;
        let q_rest = &g.roadmaps.roadmaps[rest_arm].vertices[g.station_vertex[rest_arm][s]];
        let path = travel_path(&g, moving, f, t);
        for w in path.windows(2) {
            for k in 0..=20 {
                let q: Vec<f64> = w[0]
                    .iter()
                    .zip(&w[1])
                    .map(|(x, y)| x + (y - x) * k as f64 / 20.0)
                    .collect();
                assert!(
                    !c.arms_collide(rest_arm, q_rest, moving, &q),
                    "arm {rest_arm} at station {s}, arm {moving} on {f} -> {t}"
                );
            }
        }
    }
    assert!(checked > 20, "{checked}");
}

/// What a factory's job with work limits gets from the service's planning function: the
/// same plan whatever its time limit (the service test checks that the limits cross
/// Zenoh to this function).
#[test]
fn a_job_budget_with_work_limits_gives_the_same_plan_whatever_the_clock() {
    use duet_planner::plan::StaamsPlanner;
    use duet_planner::planner_trait::{Budget, Planner};
    let problem = compile(&showcase(1)).unwrap();
    let c = cell("bench");
    let planner = StaamsPlanner::default();
    let run = |time_limit: f64| {
        let budget = Budget {
            time_limit,
            move_limit: Some(300),
            node_limit: Some(500),
        };
        let p = planner.plan(&problem, &c, &budget, &mut |_, _| {}).unwrap();
        validate_plan(&p, &problem, &c).unwrap();
        p
    };
    // (without the limits, 3 s of search finds a better plan than the least 50 ms)
    let (quick, slow) = (run(0.001), run(3.0));
    assert_eq!(quick.makespan, slow.makespan);
    assert_eq!(quick.lower_bound, slow.lower_bound);
    assert_eq!(quick.schedule, slow.schedule);
}

/// Showcase 3 at the bench: the arms take turns on the board, and an approach from a
/// storage blocked the board from its first second while only its last part comes near
/// the other arm. Timed parts of the travels (the default) give a shorter plan than whole
/// travels under the same work limits; both pass the independent validator, which checks
/// the arms' distance along the sampled trajectories.
#[test]
fn timed_travel_parts_shorten_turn_taking_on_the_board() {
    let problem = compile(&showcase(3)).unwrap();
    let c = cell("bench");
    let run = |split: bool| {
        let mut o = opts(60.0);
        o.solve.move_limit = Some(1500);
        o.solve.node_limit = Some(500);
        o.split_travels = split;
        let p = plan(&problem, &c, &o, &mut |_| {}).unwrap();
        validate_plan(&p, &problem, &c).unwrap();
        p.makespan
    };
    let (parts, whole) = (run(true), run(false));
    assert!(
        parts < 0.95 * whole,
        "parts {parts:.2} s, whole {whole:.2} s"
    );
}

/// The paper's showcase 2 (20 OVCs) at the bench, with whole travels: the arms' bodies
/// crowd the small board, so the serial bound rules out every plan with both arms working
/// (48.63 s against the 48.35 s one-arm plan), and what is left to prove is each arm alone.
/// The branch and bound on each arm's own instance searches that out in about 17 000
/// nodes; before, the search over both arms' branches could not, and the plan stopped
/// 0.4 % above the one-arm Held–Karp bound. Work limits make the run the same on any
/// machine; the plan passes the independent validator.
#[test]
fn the_paper_showcase_2_at_the_bench_is_proven_optimal_with_whole_travels() {
    let mut o = opts(600.0);
    o.solve.move_limit = Some(2_000);
    o.solve.node_limit = Some(50_000);
    showcase_2_at_the_bench_is_proven_with_whole_travels(o);
}

/// Plans showcase 2 at the bench with `o` and whole travels, and checks that the plan is
/// valid and the 48.35 s one-arm plan, proven optimal.
fn showcase_2_at_the_bench_is_proven_with_whole_travels(mut o: PlanOptions) {
    let c = cell("bench");
    let problem = compile(&showcase(2)).unwrap();
    o.split_travels = false;
    let p = plan(&problem, &c, &o, &mut |_| {}).unwrap();
    validate_plan(&p, &problem, &c).unwrap();
    assert!(
        p.optimal,
        "makespan {:.3} s, bound {:.3} s",
        p.makespan, p.lower_bound
    );
    assert!((p.makespan - 48.349).abs() < 1e-3, "{:.3} s", p.makespan);
}

/// The paper's showcase 1 (23 OVCs) at the bench, with timed travel parts: the arms take
/// turns on the small board (the serial bound, 54.38 s, within 10 % of one arm's), so a
/// second arm gains little and, beyond 16 tasks, the branch and bound over both arms
/// neither finishes nor lifts the bound. The local search gets its time instead (in 2 s
/// runs it then found the best plan known, one arm's 54.875 s, in ten of ten, against
/// five of ten with half of the time for that search). Under work limits, so the same
/// on any machine: no node is searched, the bound is the serial one, and the plan
/// validates.
#[test]
fn where_the_arms_take_turns_beyond_16_tasks_the_local_search_gets_the_time() {
    use duet_planner::plan::solve_scaled;
    use duet_planner::staams::ground_on_workcell;
    let c = cell("bench");
    let problem = compile(&showcase(1)).unwrap();
    let mut o = opts(600.0);
    o.solve.move_limit = Some(1_000);
    o.solve.node_limit = Some(2_000);
    let mut g = ground_on_workcell(&problem, &c, &o.roadmap).unwrap();
    let (out, _) = solve_scaled(&mut g, &c, &o, &mut |_| {}, std::time::Instant::now()).unwrap();
    assert_eq!(out.nodes, 0, "the two-arm branch and bound ran");
    assert!(out.moves > 0);
    assert!(
        !out.optimal && out.lower_bound > 54.0,
        "{:.3} s",
        out.lower_bound
    );
    let p = plan(&problem, &c, &o, &mut |_| {}).unwrap();
    validate_plan(&p, &problem, &c).unwrap();
    assert_eq!(p.makespan, out.makespan);
}

/// Showcase 2 at the bench with whole travels under a clock (no work limits): where the
/// arms take turns beyond 16 tasks the local search has the time the two-arm branch and
/// bound would have had, but once a plan reaches the serial bound (no plan with both arms
/// working beats it) the search stops, and each arm alone is searched exactly in the time
/// left. A first version let the local search go on to the deadline wherever the one-arm
/// plan turned up only after the first one-arm searches, and then lost the proof (at 2 s
/// through `plan_showcases 2 whole`, its bound stayed at one arm's 48.13 s).
#[test]
fn where_the_arms_take_turns_the_proof_of_each_arm_alone_keeps_its_time() {
    showcase_2_at_the_bench_is_proven_with_whole_travels(opts(6.0));
}
