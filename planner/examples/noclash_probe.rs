//! Development probe: a showcase solved with and without the arms' clashes (what they cost).
//!
//! `cargo run --release -p duet-planner --example noclash_probe -- SHOWCASE WORKCELL.toml SECONDS`
#![allow(missing_docs)]
use std::sync::Arc;

use duet_planner::language::{compile, showcases::showcase};
use duet_planner::plan::PlanOptions;
use duet_planner::staams::{NoClash, SolveOptions, ground_on_workcell, solve};
use duet_robots::Workcell;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let cell = Workcell::load(&a[1])?;
    let problem = compile(&showcase(a[0].parse()?))?;
    let secs: f64 = a.get(2).map_or(Ok(3.0), |s| s.parse())?;
    let g = ground_on_workcell(&problem, &cell, &PlanOptions::default().roadmap)?;
    let opts = SolveOptions {
        time_limit: std::time::Duration::from_secs_f64(secs),
        ..SolveOptions::default()
    };
    for (name, inst) in [
        ("clashes", g.instance.clone()),
        ("no clash", g.instance.with_clash(Arc::new(NoClash))),
    ] {
        let out = solve(&inst, &opts, &mut |_| {})?;
        println!(
            "{name}: makespan {:.2} lb {:.2} optimal {}",
            out.makespan, out.lower_bound, out.optimal
        );
    }
    Ok(())
}
