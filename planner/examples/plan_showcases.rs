//! Plans showcases 1–4 on `workcells/bench.toml` and `workcells/cell-b.toml` end to end
//! (ground, solve, time-scale) and checks every plan with the independent validator.
//!
//! `cargo run --release -p duet-planner --example plan_showcases [SECONDS]`

use std::time::{Duration, Instant};

use duet_planner::language::{compile, showcases::showcase};
use duet_planner::plan::{PlanOptions, plan, validate_plan};
use duet_planner::staams::SolveOptions;
use duet_robots::Workcell;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let secs: f64 = std::env::args().nth(1).map_or(Ok(2.0), |s| s.parse())?;
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    println!("| cell | showcase | makespan (s) | lower bound | samples | plan time (s) | valid |");
    println!("|---|---|---|---|---|---|---|");
    for cell_name in ["bench", "cell-b"] {
        let cell = Workcell::load(format!("{root}/workcells/{cell_name}.toml"))?;
        for n in 1..=4 {
            let problem = compile(&showcase(n))?;
            let opts = PlanOptions {
                solve: SolveOptions {
                    time_limit: Duration::from_secs_f64(secs),
                    ..SolveOptions::default()
                },
                ..PlanOptions::default()
            };
            let t0 = Instant::now();
            match plan(&problem, &cell, &opts, &mut |_| {}) {
                Ok(p) => {
                    let dt = t0.elapsed().as_secs_f64();
                    let v = validate_plan(&p, &problem, &cell);
                    let samples: usize = p.trajectories.values().map(|t| t.points.len()).sum();
                    println!(
                        "| {cell_name} | {n} | {:.2} | {:.2} | {samples} | {dt:.1} | {} |",
                        p.makespan,
                        p.lower_bound,
                        v.map_or_else(|e| e.to_string(), |_| "yes".into())
                    );
                }
                Err(e) => println!("| {cell_name} | {n} | error: {e} |"),
            }
        }
    }
    Ok(())
}
