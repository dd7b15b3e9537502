//! Development probe: how a showcase's plan uses the workpiece (the serial bound's board
//! region): per arm the time travelling from or to a board station and dwelling at one,
//! the union of both arms' board time and the time both are on it, and each arm's timeline
//! (`H` home, `B` board station, `S` storage slot). Travel times are the roadmap's
//! estimates (no time-scaling).
//!
//! `cargo run --release -p duet-planner --example region_probe -- SHOWCASE WORKCELL.toml`
#![allow(missing_docs)]
use duet_planner::language::{compile, showcases::showcase};
use duet_planner::plan::PlanOptions;
use duet_planner::staams::{Occupancy, SolveOptions, ground_on_workcell, solve};
use duet_robots::Workcell;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let cell = Workcell::load(&a[1])?;
    let problem = compile(&showcase(a[0].parse()?))?;
    let g = ground_on_workcell(&problem, &cell, &PlanOptions::default().roadmap)?;
    let inst = &g.instance;
    let opts = SolveOptions {
        time_limit: std::time::Duration::from_secs(3),
        ..SolveOptions::default()
    };
    let out = solve(inst, &opts, &mut |_| {})?;
    println!("makespan {:.2} lb {:.2}", out.makespan, out.lower_bound);
    let inr = |arm: usize, s: usize| {
        s != 0
            && inst
                .location_of(arm, s)
                .is_some_and(|l| inst.locations[l].storage.is_none())
    };
    let mut ivs: Vec<Vec<(f64, f64)>> = vec![vec![], vec![]];
    for (arm, tl) in out.schedule.timelines.iter().enumerate() {
        let (mut rt, mut rd, mut ot) = (0.0, 0.0, 0.0);
        for s in tl {
            let d = s.end - s.start;
            let inside = match s.occupancy {
                Occupancy::Travel(f, t) => inr(arm, f) || inr(arm, t),
                Occupancy::Dwell(q) => inr(arm, q),
            };
            if inside {
                ivs[arm].push((s.start, s.end));
                if matches!(s.occupancy, Occupancy::Travel(..)) {
                    rt += d
                } else {
                    rd += d
                }
            } else {
                ot += d
            }
        }
        let work: f64 = out
            .schedule
            .entries
            .iter()
            .filter(|e| e.arm == arm && inr(arm, e.station))
            .map(|e| e.end - e.start)
            .sum();
        println!(
            "arm {arm}: region travel {rt:.1} region dwell {rd:.1} (work {work:.1}) outside {ot:.1}"
        );
    }
    for (arm, tl) in out.schedule.timelines.iter().enumerate() {
        let lab = |s: usize| {
            if s == 0 {
                "H".to_string()
            } else if inr(arm, s) {
                format!("B{s}")
            } else {
                format!("S{s}")
            }
        };
        let mut line = String::new();
        for seg in tl {
            match seg.occupancy {
                Occupancy::Travel(f, t) => {
                    line += &format!(" {}>{} {:.1}", lab(f), lab(t), seg.end - seg.start)
                }
                Occupancy::Dwell(q) => line += &format!(" [{} {:.1}]", lab(q), seg.end - seg.start),
            }
        }
        println!("arm {arm}:{line}");
    }
    // union and intersection of region time
    let mut ev: Vec<(f64, i32)> = Vec::new();
    for v in &ivs {
        for &(s, e) in v {
            if e > s {
                ev.push((s, 1));
                ev.push((e, -1));
            }
        }
    }
    ev.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let (mut c, mut last, mut uni, mut both) = (0, 0.0, 0.0, 0.0);
    for (t, d) in ev {
        if c >= 1 {
            uni += t - last;
        }
        if c >= 2 {
            both += t - last;
        }
        c += d;
        last = t;
    }
    println!("region union {uni:.1}, both in region {both:.1}");
    Ok(())
}
