//! Development probe: a showcase's static bounds on a workcell, with its travels split into
//! timed parts as `duet plan` splits them (or whole), and how long they take.
//!
//! `cargo run --release -p duet-planner --example serial_probe -- SHOWCASE WORKCELL.toml [whole|split] [PAIRS]`
//! (`PAIRS`: how many pairs of occupancies the serial bound's search may reach, 2 million
//! by default; a solve allows a million per second of its time limit, up to 8 million)
#![allow(missing_docs)]
use std::time::Instant;

use duet_planner::language::{compile, showcases::showcase};
use duet_planner::plan::{PlanOptions, raise_travel_times};
use duet_planner::staams::{Bounds, ground_on_workcell};
use duet_robots::Workcell;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let n: u32 = a.first().map_or(Ok(1), |s| s.parse())?;
    let cell = Workcell::load(a.get(1).map_or("workcells/bench.toml", |s| s.as_str()))?;
    let whole = a.get(2).is_some_and(|s| s == "whole");
    let opts = PlanOptions {
        split_travels: !whole,
        ..PlanOptions::default()
    };
    let problem = compile(&showcase(n))?;
    let mut g = ground_on_workcell(&problem, &cell, &opts.roadmap)?;
    raise_travel_times(&mut g, &cell, &opts);
    let pairs: usize = a.get(3).map_or(Ok(2_000_000), |s| s.parse())?;
    let t0 = Instant::now();
    let closed = g.instance.metric_closure();
    let b = Bounds::with_closure_within(&g.instance, &closed, None, pairs);
    println!(
        "showcase {n}: lower bound {:.2} in {:.3} s (serial, both arms working: {}; one arm alone: {:.2})",
        b.lower_bound,
        t0.elapsed().as_secs_f64(),
        b.serial.map_or("none".into(), |v| format!("{v:.2}")),
        b.single_arm,
    );
    Ok(())
}
