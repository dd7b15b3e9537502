//! Time-scaling benchmarks on 7-DoF iiwa 14 paths.
//!
//! Run: `cargo bench -p duet-planner --bench timescale`. Before timing, prints each path's
//! durations from `time_optimal` (envelope, clarabel on windows) and from the independent
//! reachability pass (their relative difference must stay below 1 %) and from the cheap
//! estimate.

// criterion_group! generates an undocumented pub fn.
#![allow(missing_docs)]

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use duet_planner::timescale::{
    JointPath, Limits, Options, estimate_duration, time_optimal, time_optimal_reachability,
};
use std::hint::black_box;
use std::time::Duration;

#[path = "iiwa_paths.rs"]
mod iiwa_paths;

const GRIDS: [usize; 3] = [100, 500, 1000];

fn bench(c: &mut Criterion) {
    let limits = Limits::iiwa14("");
    for (name, waypoints) in iiwa_paths::paths() {
        let Ok(path) = JointPath::new(waypoints, iiwa_paths::TOLERANCE) else {
            continue;
        };
        for n in GRIDS {
            let o = Options { grid_points: n };
            if let (Ok(a), Ok(b)) = (
                time_optimal(&path, &limits, &o),
                time_optimal_reachability(&path, &limits, &o),
            ) {
                let rel = (a.duration() - b.duration()) / b.duration();
                eprintln!(
                    "{name} grid {n} ({} points): time_optimal {:.6} s, reachability {:.6} s, rel diff {rel:+.2e}",
                    a.grid_len(),
                    a.duration(),
                    b.duration()
                );
            }
        }
        if let Ok(e) = estimate_duration(&path, &limits) {
            eprintln!("{name} estimate_duration {e:.6} s");
        }
        let mut g = c.benchmark_group(format!("timescale/{name}"));
        g.sample_size(20)
            .warm_up_time(Duration::from_secs(1))
            .measurement_time(Duration::from_secs(3));
        for n in GRIDS {
            let o = Options { grid_points: n };
            g.bench_with_input(BenchmarkId::new("time_optimal", n), &o, |bch, o| {
                bch.iter(|| time_optimal(black_box(&path), &limits, o).map(|s| s.duration()))
            });
            g.bench_with_input(BenchmarkId::new("reachability", n), &o, |bch, o| {
                bch.iter(|| {
                    time_optimal_reachability(black_box(&path), &limits, o).map(|s| s.duration())
                })
            });
        }
        g.bench_function("estimate_duration", |bch| {
            bch.iter(|| estimate_duration(black_box(&path), &limits))
        });
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
