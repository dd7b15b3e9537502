//! The search's plans on generated boards, under work limits (so the same on any machine).

#![allow(clippy::unwrap_used)]

use duet_planner::staams::{GeneratorConfig, Outcome, SolveOptions, generate, solve, validate};

/// The generated board of `tasks` tasks and seed `seed`, solved under `moves` moves and
/// `nodes` nodes (reproducible), its plan validated.
fn solved(tasks: usize, seed: u64, moves: u64, nodes: u64) -> Outcome {
    let g = generate(&GeneratorConfig {
        tasks,
        seed,
        ..GeneratorConfig::default()
    })
    .unwrap();
    let limits = SolveOptions {
        move_limit: Some(moves),
        node_limit: Some(nodes),
        ..SolveOptions::default()
    };
    let out = solve(&g.instance, &limits, &mut |_| {}).unwrap();
    validate(&g.instance, &out.schedule).unwrap();
    out
}

/// The solve's two local-search workers anneal at two temperatures (`HOT_HEAT`). At one
/// temperature, the cold one, 14-task board 1 stayed at 23.933 s whatever the seed or the
/// time (28 million moves), and so did the solve under these limits; a 22.2 s plan exists.
/// With the second worker hotter, and the local search again after the search without
/// clashes, these limits gave 22.457 s (22.531 s since the hot worker's second start,
/// `the_hot_worker_from_the_plan_without_clashes_finds_board_2s_optimum`).
#[test]
fn a_hotter_worker_leaves_the_basin_of_a_cold_one() {
    let out = solved(14, 1, 20_000, 2_000);
    assert!(
        out.makespan < 23.0,
        "14-task board 1: {:.3} s (the cold basin is 23.933 s)",
        out.makespan
    );
    assert!(out.lower_bound <= out.makespan + 1e-9);
}

/// After the search without clashes, the local search's hot worker starts from that
/// search's best plan (timed with the clashes), another basin than the incumbent's. On
/// 12-task board 2 under these limits that finds the optimum, 19.723 s, and the branch
/// and bound proves it; with every worker from the incumbent the solve ended at 21.726 s.
#[test]
fn the_hot_worker_from_the_plan_without_clashes_finds_board_2s_optimum() {
    let out = solved(12, 2, 20_000, 20_000);
    assert!(
        out.optimal && out.makespan < 19.73,
        "12-task board 2: {:.3} s, bound {:.3} s (the optimum is 19.723 s)",
        out.makespan,
        out.lower_bound
    );
}
