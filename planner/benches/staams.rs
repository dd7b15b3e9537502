//! Criterion benches of the STAAMS solver on generated boards (small sizes):
//! `cargo bench -p duet-planner --bench staams`.
//!
//! - `first_feasible/N`: checks, bounds, constructive plan and its timing (no search);
//! - `decode/N`: timing one plan (the inner loop of the local search);
//! - `solve_exact/N`: the full solve of glue-only boards that the branch and bound closes;
//! - `prove_board/10-S`: the full solve of the default 10-task board of seed `S` (bolts,
//!   orderings, clashes) to a proof of optimality, under a move limit so every sample's
//!   local search is the same; the branch and bound runs on the default two workers (how
//!   the jobs fall to them varies a little from sample to sample).
//! - `prove_board_one_thread/10-S`: the same on one worker, the same search every sample.
//! - `tour_tables/N-S`: both arms' tour tables of every task of the default N-task board of
//!   seed S, and their root bound (`Bounds::tour_root`).
//! - `static_bounds/CELL-K`: every static bound of showcase K on a workcell, its travels
//!   split into timed parts as `duet plan` splits them (`Bounds::new`; mostly the serial
//!   bound's search of the arms' phases).

#![allow(missing_docs)] // criterion_group! generates an undocumented function

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use duet_planner::staams::{
    Bounds, GeneratorConfig, Rule, SolveOptions, check, construct, evaluate, generate, solve,
};

fn benches(c: &mut Criterion) {
    for n in [10, 25, 50] {
        let g = generate(&GeneratorConfig {
            tasks: n,
            seed: 1,
            ..GeneratorConfig::default()
        })
        .expect("generator");
        let inst = g.instance;
        c.bench_function(&format!("first_feasible/{n}"), |b| {
            b.iter(|| {
                check(&inst).expect("check");
                let bounds = Bounds::new(&inst);
                let s = construct(&inst, Rule::EarliestCompletion, None).expect("construct");
                black_box((
                    bounds.lower_bound,
                    evaluate(&inst, &s).expect("decode").cost(),
                ))
            })
        });
        let s = construct(&inst, Rule::EarliestCompletion, None).expect("construct");
        c.bench_function(&format!("decode/{n}"), |b| {
            b.iter(|| black_box(evaluate(&inst, &s).expect("decode").cost()))
        });
    }
    for n in [6, 8, 10] {
        let g = generate(&GeneratorConfig {
            tasks: n,
            seed: 1,
            bolt_share: 0.0,
            ik_solutions: 1,
            clearance: 0.0,
            ..GeneratorConfig::default()
        })
        .expect("generator");
        let opts = SolveOptions {
            time_limit: Duration::from_secs(5),
            move_limit: Some(500),
            ..SolveOptions::default()
        };
        c.bench_function(&format!("solve_exact/{n}"), |b| {
            b.iter(|| {
                black_box(
                    solve(&g.instance, &opts, &mut |_| {})
                        .expect("solve")
                        .makespan,
                )
            })
        });
    }
    for seed in [2, 3] {
        let g = generate(&GeneratorConfig {
            tasks: 10,
            seed,
            ..GeneratorConfig::default()
        })
        .expect("generator");
        for (name, workers) in [("prove_board", 2), ("prove_board_one_thread", 1)] {
            let opts = SolveOptions {
                time_limit: Duration::from_secs(30),
                move_limit: Some(300),
                workers,
                ..SolveOptions::default()
            };
            c.bench_function(&format!("{name}/10-{seed}"), |b| {
                b.iter(|| {
                    let out = solve(&g.instance, &opts, &mut |_| {}).expect("solve");
                    assert!(out.optimal, "seed {seed}: not proven");
                    black_box(out.makespan)
                })
            });
        }
    }
}

fn tour_tables(c: &mut Criterion) {
    for (n, seed) in [(18, 0), (20, 0), (20, 3)] {
        let g = generate(&GeneratorConfig {
            tasks: n,
            seed,
            ..GeneratorConfig::default()
        })
        .expect("generator");
        let closed = g.instance.metric_closure();
        c.bench_function(&format!("tour_tables/{n}-{seed}"), |b| {
            b.iter(|| black_box(Bounds::tour_root(&closed, n).expect("tables")))
        });
    }
}

fn static_bounds(c: &mut Criterion) {
    use duet_planner::language::{compile, showcases::showcase};
    use duet_planner::plan::{PlanOptions, raise_travel_times};
    use duet_planner::staams::ground_on_workcell;
    use duet_robots::Workcell;
    for (cell, k) in [("bench", 1), ("cell-b", 3)] {
        let path = format!("{}/../workcells/{cell}.toml", env!("CARGO_MANIFEST_DIR"));
        let wc = Workcell::load(&path).expect("workcell");
        let opts = PlanOptions::default();
        let problem = compile(&showcase(k)).expect("showcase");
        let mut g = ground_on_workcell(&problem, &wc, &opts.roadmap).expect("grounding");
        raise_travel_times(&mut g, &wc, &opts);
        c.bench_function(&format!("static_bounds/{cell}-{k}"), |b| {
            b.iter(|| black_box(Bounds::new(&g.instance).lower_bound))
        });
    }
}

criterion_group! {
    name = staams;
    config = Criterion::default().sample_size(10).measurement_time(Duration::from_secs(3));
    targets = benches, tour_tables, static_bounds
}
criterion_main!(staams);
