//! The paper's Fig. 6 on the four showcases (compiled from the language module's
//! recordings), on a *synthetic* two-arm cell until the robots crate grounds them for real:
//! the locations' bench-frame (x, y), arm bases 0.45 m left and right of the locations'
//! centroid and 0.35 m in front, 1.0 m reach, one IK solution per location, travel
//! 0.2 s + distance / 0.5 m/s, planar clashes at 0.06 m clearance.
//!
//! `cargo run --release -p duet-planner --example staams_showcases -- [SECONDS]`

use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::Duration;

use duet_planner::language::{compile, showcases::showcase};
use duet_planner::staams::{NoClash, PlanarClash, SolveOptions, StationLayout, compare};
use duet_protocol::{Pose, Problem};

fn bench_from(problem: &Problem, frame: &str, depth: usize) -> Pose {
    match problem.frames.get(frame) {
        Some(f) if depth < 32 => bench_from(problem, &f.parent, depth + 1).compose(&f.pose),
        _ => Pose::from_translation([0.0, 0.0, 0.0]),
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let secs: f64 = std::env::args().nth(1).map_or(Ok(2.0), |s| s.parse())?;
    println!(
        "| showcase | OVCs | staams | demonstrated | reduction | single arm | single arm demonstrated | reduction | lower bound | optimal |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for n in 1..=4 {
        let problem = compile(&showcase(n))?;
        let xy: BTreeMap<String, [f64; 2]> = problem
            .locations
            .iter()
            .map(|(name, l)| {
                let p = bench_from(&problem, &l.frame, 0).compose(&l.pose).p;
                (name.clone(), [p[0], p[1]])
            })
            .collect();
        let k = xy.len().max(1) as f64;
        let c = xy
            .values()
            .fold([0.0, 0.0], |a, p| [a[0] + p[0] / k, a[1] + p[1] / k]);
        let bases = [[c[0] - 0.45, c[1] - 0.35], [c[0] + 0.45, c[1] - 0.35]];
        let homes = [
            [bases[0][0], bases[0][1] + 0.15],
            [bases[1][0], bases[1][1] + 0.15],
        ];
        let reach = |a: usize, l: &str| {
            xy.get(l).map_or(0, |p| {
                usize::from(
                    ((p[0] - bases[a][0]).powi(2) + (p[1] - bases[a][1]).powi(2)).sqrt() <= 1.0,
                )
            })
        };
        let layout = StationLayout::new(&problem, &["left", "right"], reach);
        let points: Vec<Vec<[f64; 2]>> = (0..2)
            .map(|a| {
                layout.stations[a]
                    .iter()
                    .map(|s| s.as_ref().map_or(homes[a], |(l, _)| xy[l]))
                    .collect()
            })
            .collect();
        let pts = points.clone();
        let travel = move |a: usize, f: usize, t: usize| {
            let (p, q) = (pts[a][f], pts[a][t]);
            0.2 + ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt() / 0.5
        };
        let clash = PlanarClash {
            bases,
            points: [points[0].clone(), points[1].clone()],
            threshold: 0.06,
        };
        let _ = NoClash;
        let inst = layout.build(&problem, |_, _, _| true, travel, Arc::new(clash))?;
        let opts = SolveOptions {
            time_limit: Duration::from_secs_f64(secs),
            ..SolveOptions::default()
        };
        let cmp = compare(&inst, &opts)?;
        let m: Vec<Option<f64>> = cmp.strategies.iter().map(|s| s.makespan()).collect();
        let f = |x: Option<f64>| x.map_or("–".to_string(), |x| format!("{x:.2}"));
        let red = |a: Option<f64>, b: Option<f64>| match (a, b) {
            (Some(a), Some(b)) => format!("{:.0} %", 100.0 * (a - b) / b),
            _ => "–".into(),
        };
        let main = cmp.strategies[0].outcome.as_ref();
        println!(
            "| {n} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            inst.tasks.len(),
            f(m[0]),
            f(m[1]),
            red(m[0], m[1]),
            f(m[2]),
            f(m[3]),
            red(m[2], m[3]),
            f(main.map(|o| o.lower_bound)),
            main.is_some_and(|o| o.optimal)
        );
    }
    Ok(())
}
