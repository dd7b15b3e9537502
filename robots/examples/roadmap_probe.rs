//! Development probe: build the roadmaps of a problem's locations on a workcell and print,
//! per arm and location, the IK solutions, target vertices and whether they connect to home.
//!
//! `cargo run --release -p duet-robots --example roadmap_probe -- PROBLEM.json WORKCELL.toml`
#![allow(missing_docs)]

use std::time::Instant;

use duet_robots::{RoadmapOptions, Roadmaps, Target, Workcell};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let problem: duet_protocol::Problem = serde_json::from_str(&std::fs::read_to_string(&a[0])?)?;
    let cell = Workcell::load(&a[1])?;
    let mut targets = Vec::new();
    for name in problem.locations.keys() {
        targets.push(Target {
            name: name.clone(),
            world_from_tcp: cell.ground_location(&problem, name)?,
        });
    }
    let t0 = Instant::now();
    let r = Roadmaps::build(&cell, &targets, &RoadmapOptions::default());
    eprintln!("built in {:.2} s", t0.elapsed().as_secs_f64());
    for (ai, m) in r.roadmaps.iter().enumerate() {
        let arm = &cell.arms()[ai];
        let comps = m.components();
        let in_home = comps.iter().filter(|&&c| c == comps[0]).count();
        println!(
            "arm {}: {} vertices, {} edges, {} in home's component",
            m.arm,
            m.vertices.len(),
            m.edges.len(),
            in_home
        );
        for (ti, t) in targets.iter().enumerate() {
            let ik = arm.ik(&t.world_from_tcp, arm.home());
            let free = ik.iter().filter(|q| cell.config_free(ai, q)).count();
            let tv = m.target_vertices(ti);
            let conn = tv.iter().filter(|&&v| comps[v] == comps[0]).count();
            if conn < tv.len() || free > 0 && conn == 0 {
                println!(
                    "  {}: ik {} free {} vertices {} connected {}",
                    t.name,
                    ik.len(),
                    free,
                    tv.len(),
                    conn
                );
            }
        }
    }
    if let Some(t) = &r.table {
        println!("table density {:.3}", t.density());
    }
    Ok(())
}
