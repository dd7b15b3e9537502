//! The paper's Fig. 6 on the four showcases grounded on the real workcells
//! (`workcells/bench.toml`, `workcells/cell-b.toml`): IK, roadmaps and the collision table
//! from duet-robots, then the four strategies.
//!
//! `cargo run --release -p duet-planner --example staams_cells -- [SECONDS]`

use std::time::{Duration, Instant};

use duet_planner::language::{compile, showcases::showcase};
use duet_planner::staams::{SolveOptions, compare, ground_on_workcell, validate};
use duet_robots::{RoadmapOptions, Workcell};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let secs: f64 = std::env::args().nth(1).map_or(Ok(2.0), |s| s.parse())?;
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    println!(
        "| cell | showcase | OVCs | staams | demonstrated | reduction | single arm | single arm demonstrated | reduction | lower bound | gap | grounding (s) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for cell_name in ["bench", "cell-b"] {
        let cell = Workcell::load(format!("{root}/workcells/{cell_name}.toml"))?;
        for n in 1..=4 {
            let problem = compile(&showcase(n))?;
            let t0 = Instant::now();
            let g = match ground_on_workcell(&problem, &cell, &RoadmapOptions::default()) {
                Ok(g) => g,
                Err(e) => {
                    println!("| {cell_name} | {n} | grounding failed: {e} |");
                    continue;
                }
            };
            let tg = t0.elapsed().as_secs_f64();
            let opts = SolveOptions {
                time_limit: Duration::from_secs_f64(secs),
                ..SolveOptions::default()
            };
            let c = match compare(&g.instance, &opts) {
                Ok(c) => c,
                Err(e) => {
                    println!("| {cell_name} | {n} | {} | {e} |", g.instance.tasks.len());
                    continue;
                }
            };
            if let Some(s) = &c.strategies[0].schedule {
                validate(&g.instance, s)?;
            }
            let m: Vec<Option<f64>> = c.strategies.iter().map(|s| s.makespan()).collect();
            let f = |x: Option<f64>| x.map_or("–".to_string(), |x| format!("{x:.2}"));
            let red = |a: Option<f64>, b: Option<f64>| match (a, b) {
                (Some(a), Some(b)) => format!("{:.0} %", 100.0 * (a - b) / b),
                _ => "–".into(),
            };
            let o = c.strategies[0].outcome.as_ref();
            println!(
                "| {cell_name} | {n} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {tg:.1} |",
                g.instance.tasks.len(),
                f(m[0]),
                f(m[1]),
                red(m[0], m[1]),
                f(m[2]),
                f(m[3]),
                red(m[2], m[3]),
                f(o.map(|o| o.lower_bound)),
                o.map_or("–".into(), |o| format!("{:.1} %", 100.0 * o.gap())),
            );
        }
    }
    Ok(())
}
