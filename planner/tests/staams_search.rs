//! The search's plans on generated boards, under work limits (so the same on any machine).

#![allow(clippy::unwrap_used)]

use duet_planner::staams::{GeneratorConfig, SolveOptions, generate, solve, validate};

/// The solve's two local-search workers anneal at two temperatures (`HOT_HEAT`). At one
/// temperature, the cold one, 14-task board 1 stayed at 23.933 s whatever the seed or the
/// time (28 million moves), and so did the solve under these limits; a 22.2 s plan exists.
/// With the second worker hotter, and the local search again after the search without
/// clashes, these limits give 22.457 s.
#[test]
fn a_hotter_worker_leaves_the_basin_of_a_cold_one() {
    let g = generate(&GeneratorConfig {
        tasks: 14,
        seed: 1,
        ..GeneratorConfig::default()
    })
    .unwrap();
    let limits = SolveOptions {
        move_limit: Some(20_000),
        node_limit: Some(2_000),
        ..SolveOptions::default()
    };
    let out = solve(&g.instance, &limits, &mut |_| {}).unwrap();
    validate(&g.instance, &out.schedule).unwrap();
    assert!(
        out.makespan < 23.0,
        "14-task board 1: {:.3} s (the cold basin is 23.933 s)",
        out.makespan
    );
    assert!(out.lower_bound <= out.makespan + 1e-9);
}
