//! The README's results table: showcases 1–4 on `workcells/bench.toml` and
//! `workcells/cell-b.toml`, end to end (ground, solve, time-scale; every STAAMS plan through
//! the independent validator), with the paper's Fig. 6 baselines timed on the same certified
//! travel times (`duet plan --compare`).
//!
//! `cargo run --release -p duet-planner --example plan_showcases [SECONDS] [whole]`
//! (`whole`: travels block their whole path, `duet plan --whole-travels`)

use std::time::{Duration, Instant};

use duet_planner::language::{compile, showcases::showcase};
use duet_planner::plan::{PlanOptions, plan, raise_travel_times, validate_plan};
use duet_planner::staams::{SolveOptions, compare, ground_on_workcell};
use duet_robots::Workcell;

fn secs(x: Option<f64>) -> String {
    x.map_or("infeasible".into(), |m| format!("{m:.2}"))
}

fn reduction(x: Option<f64>, demo: Option<f64>) -> String {
    match (x, demo) {
        (Some(a), Some(b)) if b > 0.0 => format!("{:+.1} %", 100.0 * (a - b) / b),
        _ => "–".into(),
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let limit: f64 = std::env::args().nth(1).map_or(Ok(2.0), |s| s.parse())?;
    let whole = std::env::args().nth(2).is_some_and(|s| s == "whole");
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    println!(
        "| cell | showcase | STAAMS (s) | demonstrated | single arm | single arm demonstrated | STAAMS vs demonstrated | single arm vs demonstrated | lower bound | gap | solve time (s) | valid |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for cell_name in ["bench", "cell-b"] {
        let cell = Workcell::load(format!("{root}/workcells/{cell_name}.toml"))?;
        for n in 1..=4 {
            let problem = compile(&showcase(n))?;
            let opts = PlanOptions {
                solve: SolveOptions {
                    time_limit: Duration::from_secs_f64(limit),
                    ..SolveOptions::default()
                },
                split_travels: !whole,
                ..PlanOptions::default()
            };
            let t0 = Instant::now();
            let p = match plan(&problem, &cell, &opts, &mut |_| {}) {
                Ok(p) => p,
                Err(e) => {
                    println!("| {cell_name} | {n} | error: {e} | | | | | | | | | |");
                    continue;
                }
            };
            let dt = t0.elapsed().as_secs_f64();
            let valid =
                validate_plan(&p, &problem, &cell).map_or_else(|e| e.to_string(), |_| "yes".into());
            let mut g = ground_on_workcell(&problem, &cell, &opts.roadmap)?;
            raise_travel_times(&mut g, &cell, &opts);
            let c = compare(&g.instance, &opts.solve)?;
            let m = |i: usize| c.strategies.get(i).and_then(|s| s.makespan());
            let demo = m(1);
            let gap = if p.makespan > 0.0 {
                100.0 * (p.makespan - p.lower_bound) / p.makespan
            } else {
                0.0
            };
            println!(
                "| {cell_name} | {n} | {:.2} | {} | {} | {} | {} | {} | {:.2} | {gap:.1} % | {dt:.1} | {valid} |",
                p.makespan,
                secs(demo),
                secs(m(2)),
                secs(m(3)),
                reduction(Some(p.makespan), demo),
                reduction(m(2), demo),
                p.lower_bound,
            );
        }
    }
    Ok(())
}
