//! Arm-vs-arm collision checks per second (bench workcell, capsule models).
//!
//! `cargo bench -p duet-robots --bench collision`: `arm_vs_arm_posed` is the check the
//! collision table runs (both arms already placed: broad-phase spheres + capsule narrow phase);
//! `arm_vs_arm_with_fk` includes forward kinematics and placement of both arms. Checks/s =
//! 1 / time per iteration. Pairs are random in-limit configurations of the two arms.
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use duet_robots::Workcell;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../workcells/bench.toml");
    let cell = Workcell::load(path).expect("bench.toml");
    let (a, b) = (&cell.arms()[0], &cell.arms()[1]);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut sample = |arm: &duet_robots::Arm| -> Vec<f64> {
        arm.limits()
            .iter()
            .map(|l| rng.random_range(l.lower..=l.upper))
            .collect()
    };
    let pairs: Vec<(Vec<f64>, Vec<f64>)> = (0..4096).map(|_| (sample(a), sample(b))).collect();
    let posed: Vec<_> = pairs
        .iter()
        .map(|(qa, qb)| (a.posed(qa), b.posed(qb)))
        .collect();
    let clashes = posed
        .iter()
        .filter(|(pa, pb)| pa.clashes_with(&[], pb, &[]))
        .count();
    eprintln!("{clashes}/{} random pairs collide", posed.len());
    let mut i = 0;
    c.bench_function("arm_vs_arm_posed", |bch| {
        bch.iter(|| {
            i = (i + 1) % posed.len();
            let (pa, pb) = &posed[i];
            black_box(pa.clashes_with(&[], pb, &[]))
        })
    });
    let mut j = 0;
    c.bench_function("arm_vs_arm_with_fk", |bch| {
        bch.iter(|| {
            j = (j + 1) % pairs.len();
            let (qa, qb) = &pairs[j];
            black_box(cell.arms_collide(0, qa, 1, qb))
        })
    });
    let mut k = 0;
    c.bench_function("self_and_environment_with_fk", |bch| {
        bch.iter(|| {
            k = (k + 1) % pairs.len();
            black_box(cell.config_free(0, &pairs[k].0))
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
