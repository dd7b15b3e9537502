//! Scale table for the STAAMS solver on generated boards.
//!
//! `cargo run --release -p duet-planner --example staams_scale -- [SECONDS] [N...]`
//! prints, per size, the time to the first feasible plan, makespan, lower bound and gap
//! after SECONDS (default 10). `--export DIR` also writes each instance as JSON for the
//! CP-SAT peer in `bench/cpsat/`.

use std::time::Duration;

use duet_planner::staams::{GeneratorConfig, SolveOptions, generate, solve, validate};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut export: Option<String> = None;
    if let Some(i) = args.iter().position(|a| a == "--export") {
        export = args.get(i + 1).cloned();
        args.drain(i..(i + 2).min(args.len()));
    }
    let secs: f64 = args.first().map_or(Ok(10.0), |s| s.parse())?;
    let sizes: Vec<usize> = if args.len() > 1 {
        args[1..]
            .iter()
            .map(|s| s.parse())
            .collect::<Result<_, _>>()?
    } else {
        vec![10, 25, 50, 100, 200]
    };
    println!(
        "| N | first feasible (s) | makespan (s) | lower bound (s) | gap | optimal | time (s) |"
    );
    println!("|---|---|---|---|---|---|---|");
    for n in sizes {
        let g = generate(&GeneratorConfig {
            tasks: n,
            seed: 1,
            ..GeneratorConfig::default()
        })?;
        if let Some(dir) = &export {
            std::fs::create_dir_all(dir)?;
            let json = duet_planner::staams::export_json(&g)?;
            std::fs::write(format!("{dir}/board_{n}.json"), json)?;
        }
        let opts = SolveOptions {
            time_limit: Duration::from_secs_f64(secs),
            ..SolveOptions::default()
        };
        let out = solve(&g.instance, &opts, &mut |_| {})?;
        validate(&g.instance, &out.schedule)?;
        println!(
            "| {n} | {:.4} | {:.2} | {:.2} | {:.1} % | {} | {:.2} |",
            out.time_to_first,
            out.makespan,
            out.lower_bound,
            100.0 * out.gap(),
            out.optimal,
            out.solve_time
        );
    }
    Ok(())
}
