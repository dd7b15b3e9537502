//! Development probe: how often the clash oracle of a grounded showcase forbids the arms'
//! simultaneous occupancies (dwell-dwell, dwell-travel, travel-travel).
//!
//! `cargo run --release -p duet-planner --example clash_probe -- SHOWCASE WORKCELL.toml`
#![allow(missing_docs)]

use duet_planner::language::{compile, showcases::showcase};
use duet_planner::plan::PlanOptions;
use duet_planner::staams::{Occupancy, ground_on_workcell};
use duet_robots::Workcell;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let cell = Workcell::load(&a[1])?;
    let problem = compile(&showcase(a[0].parse()?))?;
    let g = ground_on_workcell(&problem, &cell, &PlanOptions::default().roadmap)?;
    let inst = &g.instance;
    let (n0, n1) = (inst.arms[0].stations.len(), inst.arms[1].stations.len());
    let occ = |n: usize| -> Vec<Occupancy> {
        let mut v: Vec<Occupancy> = (1..n).map(Occupancy::Dwell).collect();
        for f in 0..n {
            for t in 0..n {
                if f != t {
                    v.push(Occupancy::Travel(f, t));
                }
            }
        }
        v
    };
    let (o0, o1) = (occ(n0), occ(n1));
    let mut counts = [[0usize; 2]; 3];
    for &x in &o0 {
        for &y in &o1 {
            let k = match (x, y) {
                (Occupancy::Dwell(_), Occupancy::Dwell(_)) => 0,
                (Occupancy::Travel(..), Occupancy::Travel(..)) => 2,
                _ => 1,
            };
            counts[k][0] += 1;
            if inst.clash_oracle().clash(x, y) {
                counts[k][1] += 1;
            }
        }
    }
    for (name, c) in ["dwell-dwell", "dwell-travel", "travel-travel"]
        .iter()
        .zip(counts)
    {
        println!(
            "{name}: {:.1} % of {} pairs clash",
            100.0 * c[1] as f64 / c[0] as f64,
            c[0]
        );
    }
    let (r0, r1) = (&g.roadmaps.roadmaps[0], &g.roadmaps.roadmaps[1]);
    let q0 = |s: usize| &r0.vertices[g.station_vertex[0][s]];
    let q1 = |s: usize| &r1.vertices[g.station_vertex[1][s]];
    println!(
        "home-home clearance {:.3} m, collide {}",
        cell.arm_clearance(0, q0(0), 1, q1(0)),
        cell.arms_collide(0, q0(0), 1, q1(0))
    );
    let mut d: Vec<f64> = Vec::new();
    for s0 in 1..n0 {
        for s1 in 1..n1 {
            d.push(cell.arm_clearance(0, q0(s0), 1, q1(s1)));
        }
    }
    d.sort_by(f64::total_cmp);
    println!(
        "station-station clearance: min {:.3} median {:.3} max {:.3}, zero {}",
        d[0],
        d[d.len() / 2],
        d[d.len() - 1],
        d.iter().filter(|&&x| x <= 0.0).count()
    );
    if let Some(t) = &g.roadmaps.table {
        println!("vertex table density {:.1} %", 100.0 * t.density());
    }
    Ok(())
}
