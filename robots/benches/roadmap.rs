//! Roadmaps (500 vertices per arm) + collision table for the bench workcell, no cache:
//! 18 targets (a 4 x 3 grid on the workpiece board and 3 slots in each storage), and the
//! 36 locations of showcase 4 (more target vertices than the chain budget covers, so the
//! connection phase runs).
//!
//! `cargo bench -p duet-robots --bench roadmap`.
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use duet_robots::{RoadmapOptions, Roadmaps, Target, Workcell};
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use std::hint::black_box;

/// Tool pointing down (TCP z along world −z) at `p` in frame `world_from_frame`.
fn down(world_from_frame: &Isometry3<f64>, p: [f64; 3]) -> Isometry3<f64> {
    world_from_frame
        * Isometry3::from_parts(
            Vector3::new(p[0], p[1], p[2]).into(),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
        )
}

pub fn bench_targets(cell: &Workcell) -> Vec<Target> {
    let mut out = Vec::new();
    let wp = cell.frames()["workpiece"];
    for i in 0..4 {
        for j in 0..3 {
            let p = [-0.09 + 0.06 * i as f64, -0.08 + 0.08 * j as f64, 0.0];
            out.push(Target {
                name: format!("hole_{i}_{j}"),
                world_from_tcp: down(&wp, p),
            });
        }
    }
    for s in ["small bolt storage", "big bolt storage"] {
        let f = cell.frames()[s];
        for k in 0..3 {
            out.push(Target {
                name: format!("{s} {k}"),
                world_from_tcp: down(&f, [-0.03 + 0.03 * k as f64, 0.0, 0.0]),
            });
        }
    }
    out
}

fn bench(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../workcells/bench.toml");
    let cell = Workcell::load(path).expect("bench.toml");
    let targets = bench_targets(&cell);
    let options = RoadmapOptions::default();
    let r = Roadmaps::build(&cell, &targets, &options);
    for m in &r.roadmaps {
        let comps = m.components();
        let home_comp = comps[0];
        let in_home = comps.iter().filter(|&&c| c == home_comp).count();
        let reached: usize = (0..targets.len())
            .filter(|&t| m.target_vertices(t).iter().any(|&v| comps[v] == home_comp))
            .count();
        let with_ik = m.target_ik.iter().filter(|c| c.free > 0).count();
        eprintln!(
            "arm {}: {} vertices, {} edges, {} in home's component, {}/{} targets connected to home ({} have a free IK solution)",
            m.arm,
            m.vertices.len(),
            m.edges.len(),
            in_home,
            reached,
            targets.len(),
            with_ik
        );
    }
    if let Some(t) = &r.table {
        eprintln!(
            "collision table {} x {}: {:.1} % of vertex pairs clash",
            t.rows(),
            t.cols(),
            100.0 * t.density()
        );
    }
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/showcase4-problem.json"
    ))
    .expect("showcase 4 problem");
    let problem: duet_protocol::Problem = serde_json::from_str(&text).expect("problem JSON");
    let showcase4: Vec<Target> = problem
        .locations
        .keys()
        .map(|name| Target {
            name: name.clone(),
            world_from_tcp: cell.ground_location(&problem, name).expect("grounds"),
        })
        .collect();
    let r4 = Roadmaps::build(&cell, &showcase4, &options);
    for m in &r4.roadmaps {
        eprintln!(
            "showcase 4, arm {}: {} vertices ({} beyond the budget), {} unconnected targets",
            m.arm,
            m.vertices.len(),
            m.vertices.len().saturating_sub(options.vertices_per_arm),
            m.unconnected.len()
        );
    }
    let mut group = c.benchmark_group("roadmap");
    group.sample_size(10);
    group.bench_function("bench_500_vertices_per_arm_with_table", |b| {
        b.iter(|| black_box(Roadmaps::build(&cell, &targets, &options)))
    });
    group.bench_function("bench_showcase4_36_targets_with_table", |b| {
        b.iter(|| black_box(Roadmaps::build(&cell, &showcase4, &options)))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
