//! Writes the time-scaling benchmark paths (exact pieces), limits and this crate's
//! durations and solve times to JSON for the toppra comparison in `bench/toppra/`.
//!
//! Run: `cargo run --release -p duet-planner --example export_timescale_paths -- OUT.json`

use duet_planner::timescale::{
    JointPath, Limits, Options, Span, time_optimal, time_optimal_reachability,
};
use std::time::Instant;

#[path = "../benches/iiwa_paths.rs"]
mod iiwa_paths;

#[derive(serde::Serialize)]
struct Solve {
    grid_points: usize,
    actual_points: usize,
    duration: f64,
    median_solve_ms: f64,
    reachability_duration: f64,
    median_reachability_ms: f64,
}

#[derive(serde::Serialize)]
struct Export {
    name: String,
    length: f64,
    spans: Vec<Span>,
    vmax: Vec<f64>,
    amax: Vec<f64>,
    duet: Vec<Solve>,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .ok_or("usage: export_timescale_paths OUT.json")?;
    let limits = Limits::iiwa14("");
    let mut all = Vec::new();
    for (name, waypoints) in iiwa_paths::paths() {
        let path = JointPath::new(waypoints, iiwa_paths::TOLERANCE)?;
        let mut duet = Vec::new();
        for n in [100, 500, 1000] {
            let o = Options { grid_points: n };
            let mut times = Vec::new();
            let mut last = None;
            for _ in 0..21 {
                let t0 = Instant::now();
                let s = time_optimal(&path, &limits, &o)?;
                times.push(t0.elapsed().as_secs_f64() * 1e3);
                last = Some(s);
            }
            times.sort_by(f64::total_cmp);
            let s = last.ok_or("no solve")?;
            let mut rtimes = Vec::new();
            let mut rdur = 0.0;
            for _ in 0..21 {
                let t0 = Instant::now();
                rdur = time_optimal_reachability(&path, &limits, &o)?.duration();
                rtimes.push(t0.elapsed().as_secs_f64() * 1e3);
            }
            rtimes.sort_by(f64::total_cmp);
            duet.push(Solve {
                grid_points: n,
                actual_points: s.grid_len(),
                duration: s.duration(),
                median_solve_ms: times[times.len() / 2],
                reachability_duration: rdur,
                median_reachability_ms: rtimes[rtimes.len() / 2],
            });
        }
        all.push(Export {
            name: name.to_string(),
            length: path.length(),
            spans: path.spans().to_vec(),
            vmax: limits.vmax.clone(),
            amax: limits.amax.clone(),
            duet,
        });
    }
    let text = serde_json::to_string_pretty(&all)?;
    let tmp = format!("{out}.tmp");
    std::fs::write(&tmp, text)?;
    std::fs::rename(&tmp, &out)?;
    eprintln!("wrote {out}");
    Ok(())
}
