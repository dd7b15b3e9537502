//! FK against hand-computed poses, Jacobian against finite differences, IK round trips.
mod common;

use duet_robots::{Arm, Workcell};
use nalgebra::{Isometry3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::FRAC_PI_2;

fn solo(urdf: &str, home: &str) -> Workcell {
    Workcell::from_toml_str(
        &common::single_arm_toml(urdf, home),
        "solo",
        &common::fs_resolver,
    )
    .expect("loads")
}

fn iiwa() -> Workcell {
    solo("robots/urdf/iiwa14.urdf", "[0, 0, 0, 0, 0, 0, 0]")
}

fn close(a: Vector3<f64>, b: Vector3<f64>) {
    assert!((a - b).norm() < 1e-9, "{a:?} != {b:?}");
}

#[test]
fn iiwa_zero_pose_matches_the_published_distances() {
    let cell = iiwa();
    let arm = &cell.arms()[0];
    assert_eq!(arm.dof(), 7);
    // Upright: 0.360 + 0.420 + 0.400 + 0.126 = 1.306 m.
    close(
        arm.fk(&[0.0; 7]).translation.vector,
        Vector3::new(0.0, 0.0, 1.306),
    );
    let bodies = arm.world_from_bodies(&[0.0; 7]);
    close(bodies[2].translation.vector, Vector3::new(0.0, 0.0, 0.360)); // A2
    close(bodies[4].translation.vector, Vector3::new(0.0, 0.0, 0.780)); // A4
    close(bodies[6].translation.vector, Vector3::new(0.0, 0.0, 1.180)); // A6
    // A2 = +90°: the arm lies along +x from the shoulder.
    close(
        arm.fk(&[0.0, FRAC_PI_2, 0.0, 0.0, 0.0, 0.0, 0.0])
            .translation
            .vector,
        Vector3::new(0.946, 0.0, 0.36),
    );
    // A4 = +90° (axis −y): the forearm points along −x from the elbow.
    close(
        arm.fk(&[0.0, 0.0, 0.0, FRAC_PI_2, 0.0, 0.0, 0.0])
            .translation
            .vector,
        Vector3::new(-0.526, 0.0, 0.78),
    );
    let limits = arm.limits();
    assert!((limits[6].upper.to_degrees() - 175.0).abs() < 1e-4);
    assert!((limits[3].velocity.to_degrees() - 75.0).abs() < 1e-4);
    assert!(limits.iter().all(|l| l.acceleration > 0.0));
    assert!(arm.has_closed_form_ik());
}

#[test]
fn bench_arm_tcp_includes_base_and_tool() {
    let cell = common::bench();
    let left = &cell.arms()[0];
    close(
        left.fk(&[0.0; 7]).translation.vector,
        Vector3::new(0.0, 0.4, 1.306 + 0.15),
    );
}

#[test]
fn ur5e_matches_its_dh_parameters() {
    let cell = solo("robots/urdf/ur5e.urdf", "[0, -1.2, 1.2, 0, 1.5, 0]");
    let arm = &cell.arms()[0];
    assert_eq!(arm.dof(), 6);
    assert!(!arm.has_closed_form_ik());
    // Zero pose of a UR: x = a2 + a3 = -0.8172, y = -(d4 + d6) = -0.2329, z = d1 - d5 = 0.0628.
    close(
        arm.fk(&[0.0; 6]).translation.vector,
        Vector3::new(-0.8172, -0.2329, 0.0628),
    );
}

fn jacobian_matches_finite_differences(arm: &Arm, q: &[f64]) {
    let j = arm.jacobian(q);
    let h = 1e-6;
    for c in 0..arm.dof() {
        let mut qp = q.to_vec();
        qp[c] += h;
        let a = arm.fk(q);
        let b = arm.fk(&qp);
        let lin = (b.translation.vector - a.translation.vector) / h;
        let ang = (b.rotation * a.rotation.inverse()).scaled_axis() / h;
        assert!(
            (lin - j.fixed_view::<3, 1>(0, c)).norm() < 1e-5,
            "linear column {c}"
        );
        assert!(
            (ang - j.fixed_view::<3, 1>(3, c)).norm() < 1e-5,
            "angular column {c}"
        );
    }
}

#[test]
fn jacobians_match_finite_differences() {
    let cell = common::cell_b();
    jacobian_matches_finite_differences(&cell.arms()[1], &[0.3, -0.5, 0.7, -1.1, 0.4, 0.9, -0.2]);
    let ur = solo("robots/urdf/ur5e.urdf", "[0, -1.2, 1.2, 0, 1.5, 0]");
    jacobian_matches_finite_differences(&ur.arms()[0], &[0.3, -0.5, 0.7, -1.1, 0.4, 0.9]);
}

fn random_q(arm: &Arm, rng: &mut ChaCha8Rng) -> Vec<f64> {
    arm.limits()
        .iter()
        .map(|l| rng.random_range(l.lower..=l.upper))
        .collect()
}

fn pose_err(a: &Isometry3<f64>, b: &Isometry3<f64>) -> f64 {
    let e = duet_robots::kinematics::pose_error(a, b);
    e.fixed_rows::<3>(0).norm().max(e.fixed_rows::<3>(3).norm())
}

#[test]
fn iiwa_ik_round_trips_with_several_in_limit_solutions() {
    let cell = common::bench();
    let arm = &cell.arms()[0];
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut ok = 0;
    let n = 300;
    for _ in 0..n {
        let q = random_q(arm, &mut rng);
        let target = arm.fk(&q);
        let sols = arm.ik(&target, arm.home());
        if sols.is_empty() {
            continue;
        }
        ok += 1;
        for s in &sols {
            assert!(pose_err(&arm.fk(s), &target) < 1e-9);
            assert!(arm.check_joints(s).is_ok());
        }
        // Ranked by distance from the seed.
        let d = |s: &Vec<f64>| {
            s.iter()
                .zip(arm.home())
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
        };
        assert!(sols.windows(2).all(|w| d(&w[0]) <= d(&w[1]) + 1e-12));
    }
    assert!(ok as f64 >= 0.99 * n as f64, "{ok}/{n}");
    // A well-inside pose has many distinct solutions spanning the arm angle.
    let q = [0.2, 0.6, -0.3, -1.2, 0.4, 0.8, 0.1];
    let sols = arm.ik(&arm.fk(&q), &q);
    assert!(sols.len() >= 8, "{} solutions", sols.len());
    // The seed's own configuration is among them (its arm angle is always tried).
    assert!(
        sols[0].iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-6),
        "{:?}",
        sols[0]
    );
}

#[test]
fn ur5e_numeric_ik_round_trips() {
    let cell = solo("robots/urdf/ur5e.urdf", "[0, -1.2, 1.2, 0, 1.5, 0]");
    let arm = &cell.arms()[0];
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let mut ok = 0;
    for _ in 0..40 {
        let q = random_q(arm, &mut rng);
        let target = arm.fk(&q);
        let sols = arm.ik(&target, arm.home());
        if let Some(s) = sols.first() {
            assert!(pose_err(&arm.fk(s), &target) < 1e-8);
            ok += 1;
        }
    }
    assert!(ok >= 36, "{ok}/40");
}

#[test]
fn unreachable_pose_has_no_solution() {
    let cell = iiwa();
    let arm = &cell.arms()[0];
    let far = Isometry3::translation(2.0, 0.0, 0.5);
    assert!(arm.ik(&far, &[0.0; 7]).is_empty());
}
