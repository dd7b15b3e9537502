#![allow(missing_docs)]
use duet_planner::language::{compile, showcases::showcase};
use duet_planner::plan::PlanOptions;
use duet_planner::staams::{NoClash, SolveOptions, ground_on_workcell, solve};
use duet_robots::Workcell;
use std::sync::Arc;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let cell = Workcell::load(&a[1])?;
    let problem = compile(&showcase(a[0].parse()?))?;
    let g = ground_on_workcell(&problem, &cell, &PlanOptions::default().roadmap)?;
    let opts = SolveOptions {
        time_limit: std::time::Duration::from_secs(3),
        ..SolveOptions::default()
    };
    for (name, inst) in [
        ("clash", g.instance.clone()),
        ("noclash", g.instance.with_clash(Arc::new(NoClash))),
    ] {
        let out = solve(&inst, &opts, &mut |_| {})?;
        println!(
            "{name}: makespan {:.2} lb {:.2}",
            out.makespan, out.lower_bound
        );
        for (arm, tl) in out.schedule.timelines.iter().enumerate() {
            let mut travel = 0.0;
            let mut dwell = 0.0;
            for s in tl {
                match s.occupancy {
                    duet_planner::staams::Occupancy::Travel(..) => travel += s.end - s.start,
                    _ => dwell += s.end - s.start,
                }
            }
            let work: f64 = out
                .schedule
                .entries
                .iter()
                .filter(|e| e.arm == arm)
                .map(|e| e.end - e.start)
                .sum();
            println!(
                "  arm {arm}: travel {travel:.1} work {work:.1} idle {:.1}",
                dwell - work
            );
        }
    }
    Ok(())
}
