//! Collision: known overlapping and separated configurations, motion checks, clearance.
mod common;

use duet_robots::collision::segment_distance_squared;
use nalgebra::Point3;
use std::f64::consts::FRAC_PI_2;

#[test]
fn segment_distance_cases() {
    let p = |x: f64, y: f64, z: f64| Point3::new(x, y, z);
    // Crossing at a right angle, 1 apart in z.
    let d = segment_distance_squared(
        &p(-1.0, 0.0, 0.0),
        &p(1.0, 0.0, 0.0),
        &p(0.0, -1.0, 1.0),
        &p(0.0, 1.0, 1.0),
    );
    assert!((d - 1.0).abs() < 1e-12);
    // Parallel, offset along their length: end to end.
    let d = segment_distance_squared(
        &p(0.0, 0.0, 0.0),
        &p(1.0, 0.0, 0.0),
        &p(2.0, 1.0, 0.0),
        &p(3.0, 1.0, 0.0),
    );
    assert!((d - 2.0).abs() < 1e-12);
    // Degenerate (points).
    let d = segment_distance_squared(
        &p(0.0, 0.0, 0.0),
        &p(0.0, 0.0, 0.0),
        &p(0.0, 3.0, 4.0),
        &p(0.0, 3.0, 4.0),
    );
    assert!((d - 25.0).abs() < 1e-12);
}

#[test]
fn iiwa_has_no_built_in_contacts_and_filters_only_adjacent_links() {
    let cell = common::bench();
    let arm = &cell.arms()[0];
    // 8 bodies: all pairs (i, j) with j >= i + 2 are checked: 21 pairs.
    assert_eq!(arm.self_collision_pairs().len(), 21);
    assert!(!cell.self_collides(0, &[0.0; 7]));
    assert!(cell.config_free(0, arm.home()));
}

#[test]
fn folded_arm_collides_with_itself() {
    let cell = common::bench();
    // A2 and A4 folded hard the same way, A6 folding back: the wrist hits the upper arm/base.
    let q = [0.0, 1.2, 0.0, 2.09, 0.0, 2.09, 0.0];
    assert!(cell.self_collides(0, &q));
}

#[test]
fn arm_reaching_down_hits_the_table() {
    let cell = common::bench();
    // A2 = 110°: the upper arm points below the horizontal into the table.
    let q = [0.0, 110f64.to_radians(), 0.0, 0.0, 0.0, 0.0, 0.0];
    assert!(cell.environment_collides(0, &q));
    assert!(!cell.self_collides(0, &q));
    assert_eq!(cell.clearance(0, &q), 0.0);
    assert!(cell.clearance(0, cell.arms()[0].home()) > 0.05);
}

#[test]
fn arms_reaching_towards_each_other_collide_and_apart_do_not() {
    let cell = common::bench();
    // Left arm at y = +0.4 turns A1 to −90° (points to −y) and lays the arm horizontal; the right
    // arm at y = −0.4 does the mirror: they overlap between the bases.
    let towards_left = [-FRAC_PI_2, FRAC_PI_2, 0.0, 0.0, 0.0, 0.0, 0.0];
    let towards_right = [FRAC_PI_2, FRAC_PI_2, 0.0, 0.0, 0.0, 0.0, 0.0];
    assert!(cell.arms_collide(0, &towards_left, 1, &towards_right));
    assert_eq!(cell.arm_clearance(0, &towards_left, 1, &towards_right), 0.0);
    // Both upright: 0.8 m apart minus the radii.
    let up = [0.0; 7];
    assert!(!cell.arms_collide(0, &up, 1, &up));
    let d = cell.arm_clearance(0, &up, 1, &up);
    // Base cylinders (r 0.10) are the closest: 0.8 − 0.2 = 0.6.
    assert!((d - 0.6).abs() < 1e-6, "{d}");
}

#[test]
fn motion_through_the_table_is_rejected_and_resolution_is_bounded() {
    let cell = common::bench();
    let arm = &cell.arms()[0];
    // A swing of A1 high above the table is free.
    let a = [-1.0, 0.5, 0.0, -1.0, 0.0, 0.5, 0.0];
    let b = [1.0, 0.5, 0.0, -1.0, 0.0, 0.5, 0.0];
    assert!(cell.config_free(0, &a) && cell.config_free(0, &b));
    assert!(cell.motion_free(0, &a, &b));
    // Ends free, midpoint in collision: the motion check must notice (found with a fixed seed).
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    let mut found = 0;
    for _ in 0..20_000 {
        let q0: Vec<f64> = arm
            .limits()
            .iter()
            .map(|l| rng.random_range(l.lower..=l.upper))
            .collect();
        let q1: Vec<f64> = arm
            .limits()
            .iter()
            .map(|l| rng.random_range(l.lower..=l.upper))
            .collect();
        let mid: Vec<f64> = q0.iter().zip(&q1).map(|(x, y)| (x + y) / 2.0).collect();
        if cell.config_free(0, &q0) && cell.config_free(0, &q1) && !cell.config_free(0, &mid) {
            assert!(!cell.motion_free(0, &q0, &q1));
            found += 1;
            if found == 5 {
                break;
            }
        }
    }
    assert_eq!(found, 5);
    // Resolution: every step is ≤ 1° per joint and ≤ 1 cm of point travel by the bound.
    let n = cell.motion_steps(0, &a, &b);
    let dq: Vec<f64> = a.iter().zip(&b).map(|(x, y)| (y - x) / n as f64).collect();
    assert!(dq.iter().all(|v| v.abs() <= 1f64.to_radians() + 1e-12));
    assert!(arm.displacement_bound(&dq) <= 0.01 + 1e-12);
}

#[test]
fn displacement_bound_holds_for_random_moves() {
    use rand::{Rng, SeedableRng};
    let cell = common::bench();
    let arm = &cell.arms()[0];
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    for _ in 0..200 {
        let q0: Vec<f64> = arm
            .limits()
            .iter()
            .map(|l| rng.random_range(l.lower..=l.upper))
            .collect();
        let dq: Vec<f64> = (0..7).map(|_| rng.random_range(-0.2..0.2)).collect();
        let q1: Vec<f64> = q0.iter().zip(&dq).map(|(a, b)| a + b).collect();
        let bound = arm.displacement_bound(&dq);
        // The TCP and every body origin move less than the bound.
        let moved = (arm.fk(&q1).translation.vector - arm.fk(&q0).translation.vector).norm();
        assert!(moved <= bound + 1e-12, "{moved} > {bound}");
        let b0 = arm.world_from_bodies(&q0);
        let b1 = arm.world_from_bodies(&q1);
        for (x, y) in b0.iter().zip(&b1) {
            assert!((x.translation.vector - y.translation.vector).norm() <= bound + 1e-12);
        }
    }
}
