//! IK on 10,000 random reachable iiwa poses (FK of random in-limit configurations).
//!
//! `cargo bench -p duet-robots --bench ik` prints the success rate (some returned solution
//! within 1e-5 in position (m) and rotation (rad), seeded from the home configuration, not the
//! generating one) and criterion's time per IK call.
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use duet_robots::Workcell;
use duet_robots::kinematics::pose_error;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../workcells/bench.toml");
    let cell = Workcell::load(path).expect("bench.toml");
    let arm = &cell.arms()[0];
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let limits = arm.limits();
    let targets: Vec<_> = (0..10_000)
        .map(|_| {
            let q: Vec<f64> = limits
                .iter()
                .map(|l| rng.random_range(l.lower..=l.upper))
                .collect();
            arm.fk(&q)
        })
        .collect();
    let start = std::time::Instant::now();
    let mut ok = 0usize;
    let mut total_solutions = 0usize;
    for t in &targets {
        let sols = arm.ik(t, arm.home());
        total_solutions += sols.len();
        if sols.iter().any(|s| {
            let e = pose_error(&arm.fk(s), t);
            e.fixed_rows::<3>(0).norm() <= 1e-5 && e.fixed_rows::<3>(3).norm() <= 1e-5
        }) {
            ok += 1;
        }
    }
    let mean = start.elapsed().as_secs_f64() / targets.len() as f64;
    eprintln!(
        "iiwa IK: {ok}/{} solved at 1e-5 ({:.2} %), mean {:.1} µs per call over one pass, {:.1} solutions per pose",
        targets.len(),
        100.0 * ok as f64 / targets.len() as f64,
        mean * 1e6,
        total_solutions as f64 / targets.len() as f64
    );
    let mut i = 0;
    c.bench_function("iiwa_ik_random_reachable_pose", |b| {
        b.iter(|| {
            i = (i + 1) % targets.len();
            black_box(arm.ik(&targets[i], arm.home()))
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
