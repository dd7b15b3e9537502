//! Development probe: solve one generated board and print the solver's statistics.
//!
//! `cargo run --release -p duet-planner --example staams_probe -- N SEED SECONDS CLEARANCE BOLT_SHARE IK MAX_GAP [MOVES|-] [EXACT_UP_TO]`
//!
//! `STAAMS_SEED=K` sets the local search's seed; `STAAMS_NOCLASH=1` solves the same board
//! without arm-vs-arm clashes (what they cost); `STAAMS_WORKERS=K` runs K searches at once
//! instead of the default 2; `STAAMS_NODES=K` stops the branch and bound after K nodes.

use std::time::Duration;

use duet_planner::staams::{GeneratorConfig, SolveOptions, generate, solve, validate};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let n: usize = a.first().map_or(Ok(10), |s| s.parse())?;
    let seed: u64 = a.get(1).map_or(Ok(1), |s| s.parse())?;
    let secs: f64 = a.get(2).map_or(Ok(1.0), |s| s.parse())?;
    let clearance: f64 = a.get(3).map_or(Ok(0.06), |s| s.parse())?;
    let bolt_share: f64 = a.get(4).map_or(Ok(0.4), |s| s.parse())?;
    let ik_solutions: usize = a.get(5).map_or(Ok(2), |s| s.parse())?;
    let max_gap: f64 = a.get(6).map_or(Ok(10.0), |s| s.parse())?;
    let moves: Option<u64> = a.get(7).and_then(|s| s.parse().ok());
    let exact_up_to: usize = a.get(8).map_or(Ok(24), |s| s.parse())?;
    let mut g = generate(&GeneratorConfig {
        tasks: n,
        seed,
        clearance,
        bolt_share,
        ik_solutions,
        max_gap,
        ..GeneratorConfig::default()
    })?;
    // STAAMS_NOCLASH=1: the same board without arm-vs-arm clashes (what they cost).
    if std::env::var_os("STAAMS_NOCLASH").is_some() {
        g.instance = g
            .instance
            .with_clash(std::sync::Arc::new(duet_planner::staams::NoClash));
    }
    let opts = SolveOptions {
        time_limit: Duration::from_secs_f64(secs),
        move_limit: moves,
        exact_up_to,
        seed: std::env::var("STAAMS_SEED")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(0),
        ..SolveOptions::default()
    };
    // STAAMS_WORKERS=K: K searches at once instead of the default; STAAMS_NODES=K: the
    // branch and bound stops after K nodes, on one thread (with a move limit, the run is
    // the same on any machine, and its time says how fast its parts are); STAAMS_TABLE_MB=M:
    // at most M MB of tour tables.
    let opts = SolveOptions {
        table_memory: std::env::var("STAAMS_TABLE_MB")
            .ok()
            .and_then(|s| s.parse::<u64>().ok())
            .map_or(opts.table_memory, |mb| mb.saturating_mul(1_000_000)),
        node_limit: std::env::var("STAAMS_NODES")
            .ok()
            .and_then(|s| s.parse().ok()),
        workers: std::env::var("STAAMS_WORKERS")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(opts.workers),
        ..opts
    };
    let out = solve(&g.instance, &opts, &mut |p| {
        eprintln!(
            "{:8.4}s incumbent {:?} bound {:.3}",
            p.elapsed, p.incumbent, p.lower_bound
        )
    })?;
    validate(&g.instance, &out.schedule)?;
    println!(
        "n={n} makespan {:.3} lb {:.3} gap {:.1}% optimal {} method {:?} nodes {} moves {} complete {} time {:.3} prefix-cuts {}",
        out.makespan,
        out.lower_bound,
        100.0 * out.gap(),
        out.optimal,
        out.method,
        out.nodes,
        out.moves,
        out.exact_complete,
        out.solve_time,
        out.prefix_cuts
    );
    if std::env::var("STAAMS_DUMP").is_ok() {
        for (a, tl) in out.schedule.timelines.iter().enumerate() {
            for seg in tl {
                let pt = |s: usize| g.station_points[a][s];
                let what = match seg.occupancy {
                    duet_planner::staams::Occupancy::Travel(f, t) => {
                        format!("travel {:?} -> {:?}", pt(f), pt(t))
                    }
                    duet_planner::staams::Occupancy::Dwell(s) => format!("dwell {:?}", pt(s)),
                };
                println!("arm {a} {:7.3}-{:7.3} {what}", seg.start, seg.end);
            }
        }
        for e in &out.schedule.entries {
            println!(
                "entry task {} act {} arm {} {:.3}-{:.3}",
                e.task, e.action, e.arm, e.start, e.end
            );
        }
        for p in &g.instance.precedences {
            println!("prec {:?} -> {:?} gap {:?}", p.first, p.then, p.max_gap);
        }
    }
    for (a, tl) in out.schedule.timelines.iter().enumerate() {
        let work: f64 = out
            .schedule
            .entries
            .iter()
            .filter(|e| e.arm == a)
            .map(|e| e.end - e.start)
            .sum();
        let travel: f64 = tl
            .iter()
            .filter(|s| matches!(s.occupancy, duet_planner::staams::Occupancy::Travel(..)))
            .map(|s| s.end - s.start)
            .sum();
        let tasks = out.schedule.sequences.arms[a].len();
        let end = tl
            .iter()
            .rev()
            .find(|s| matches!(s.occupancy, duet_planner::staams::Occupancy::Travel(..)))
            .map_or(0.0, |s| s.end);
        println!(
            "arm {a}: tasks {tasks} work {work:.2} travel {travel:.2} home at {end:.2} idle {:.2}",
            end - work - travel
        );
    }
    Ok(())
}
