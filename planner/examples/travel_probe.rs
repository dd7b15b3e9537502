//! Development probe: ground a showcase on a workcell and report every station-pair travel
//! whose path cannot be time-scaled, and the detour ratio (certified time / roadmap time).
//!
//! `cargo run --release -p duet-planner --example travel_probe -- SHOWCASE WORKCELL.toml`
#![allow(missing_docs)]

use duet_planner::language::{compile, showcases::showcase};
use duet_planner::plan::{PlanOptions, arm_limits, travel_path};
use duet_planner::staams::ground_on_workcell;
use duet_planner::timescale::{JointPath, estimate_duration};
use duet_robots::Workcell;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let n: u32 = a[0].parse()?;
    let cell = Workcell::load(&a[1])?;
    let problem = compile(&showcase(n))?;
    let opts = PlanOptions::default();
    let g = ground_on_workcell(&problem, &cell, &opts.roadmap)?;
    for (ai, arm) in cell.arms().iter().enumerate() {
        let lim = arm_limits(arm);
        let ns = g.instance.arms[ai].stations.len();
        let (mut fails, mut ratio_sum, mut count, mut worst) = (0, 0.0, 0, (0.0, 0, 0));
        for f in 0..ns {
            for t in 0..ns {
                if f == t {
                    continue;
                }
                let wp = travel_path(&g, ai, f, t);
                let est = JointPath::new(wp.clone(), opts.corner_tolerance)
                    .map_err(|e| e.to_string())
                    .and_then(|p| estimate_duration(&p, &lim).map_err(|e| e.to_string()));
                let rm_time = g.instance.arms[ai].travel(f, t);
                match est {
                    Ok(d) if !d.is_finite() => {
                        fails += 1;
                        if fails <= 3 {
                            let jp = JointPath::new(wp.clone(), opts.corner_tolerance)?;
                            println!(
                                "arm {} {f}->{t}: {} waypoints, roadmap {rm_time:.2} s, length {:.3}, stops {:?}: infinite",
                                arm.name(),
                                wp.len(),
                                jp.length(),
                                jp.stops()
                            );
                            for gp in [20, 40, 41, 80, 160, 240] {
                                let o = duet_planner::timescale::Options { grid_points: gp };
                                let r = duet_planner::timescale::time_optimal_reachability(
                                    &jp, &lim, &o,
                                )
                                .map(|s| s.duration());
                                println!("   grid {gp}: {r:?}");
                            }
                            println!(
                                "   spans {:?}",
                                jp.spans()
                                    .iter()
                                    .map(|s| (s.len, s.radius()))
                                    .collect::<Vec<_>>()
                            );
                            if std::env::var("DUMP").is_ok() {
                                println!("DUMP {}", serde_json::to_string(&wp).unwrap_or_default());
                            }
                            if std::env::var("STEPS").is_ok() {
                                for w in wp.windows(2) {
                                    let d: Vec<String> = w[0]
                                        .iter()
                                        .zip(&w[1])
                                        .map(|(x, y)| format!("{:.3}", y - x))
                                        .collect();
                                    println!("   step {}", d.join(" "));
                                }
                            }
                        }
                    }
                    Ok(d) => {
                        let r = d / rm_time.max(1e-9);
                        ratio_sum += r;
                        count += 1;
                        if r > worst.0 {
                            worst = (r, f, t);
                        }
                    }
                    Err(e) => {
                        fails += 1;
                        if fails <= 3 {
                            println!(
                                "arm {} {f}->{t}: {} waypoints, roadmap {rm_time:.2} s: {e}",
                                arm.name(),
                                wp.len()
                            );
                        }
                    }
                }
            }
        }
        println!(
            "arm {}: {ns} stations, {fails} unscalable, mean certified/roadmap {:.2}, worst {:.2} ({}->{})",
            arm.name(),
            ratio_sum / count.max(1) as f64,
            worst.0,
            worst.1,
            worst.2
        );
    }
    Ok(())
}
