//! Behaviour tests of the time-scaling area (validated by the shared trajectory check).

use super::*;
use duet_protocol::Trajectory;
use duet_robots::trajectory_check::{MAX_SAMPLE_SPACING, TrajectoryLimits, check_trajectory};

/// A seeded random 7-joint path (2 to 7 waypoints in [-1.5, 1.5]) with case `case`'s
/// blend tolerance (0, 0.02, 0.1, 0.3) and grid size (40, 100, 250), on iiwa 14 limits: the
/// cases on which the reduced and windowed cone programs are checked against the full one.
pub(super) fn random_case(
    rng: &mut rand_chacha::ChaCha8Rng,
    case: usize,
) -> (JointPath, Limits, grid::Grid) {
    use rand::Rng;
    let limits = Limits::iiwa14("");
    let n = rng.random_range(2..=7);
    let w: Vec<Vec<f64>> = (0..n)
        .map(|_| (0..7).map(|_| rng.random_range(-1.5..1.5)).collect())
        .collect();
    let tol = [0.0, 0.02, 0.1, 0.3][case % 4];
    let path = JointPath::new(w, tol).unwrap();
    let grid = grid::Grid::new(&path, &limits, [40, 100, 250][case % 3]).unwrap();
    (path, limits, grid)
}

fn iiwa_path() -> JointPath {
    let w = vec![
        vec![0.0, 0.3, 0.0, -1.2, 0.0, 0.8, 0.0],
        vec![0.6, 0.5, -0.3, -1.0, 0.4, 0.6, 0.5],
        vec![1.2, 0.2, -0.1, -1.5, 0.2, 1.0, 1.2],
        vec![0.9, -0.2, 0.4, -1.1, -0.5, 0.7, 0.3],
    ];
    JointPath::new(w, 0.05).unwrap()
}

fn check_limits(l: &Limits) -> TrajectoryLimits {
    TrajectoryLimits {
        names: l.joint_names.clone(),
        lower: vec![-3.0; l.len()],
        upper: vec![3.0; l.len()],
        vmax: l.vmax.clone(),
        amax: l.amax.clone(),
    }
}

fn one_joint(vmax: f64, amax: f64) -> Limits {
    Limits::new(vec!["j".into()], vec![vmax], vec![amax]).unwrap()
}

fn validate(t: &Trajectory, l: &Limits) {
    check_trajectory(t, &check_limits(l)).unwrap();
}

#[test]
fn clarabel_and_reachability_agree_and_trajectory_is_valid() {
    let path = iiwa_path();
    let limits = Limits::iiwa14("");
    for grid_points in [50, 100, 300] {
        let opts = Options { grid_points };
        let opt = time_optimal(&path, &limits, &opts).unwrap();
        let chk = time_optimal_reachability(&path, &limits, &opts).unwrap();
        let rel = (opt.duration() - chk.duration()).abs() / chk.duration();
        // Requirement: within 1 %; on this path they agree to ~1e-4.
        assert!(
            rel < 2e-3,
            "grid {grid_points}: {} vs {}",
            opt.duration(),
            chk.duration()
        );
        let traj = opt.trajectory(0.0, 0.05).unwrap();
        validate(&traj, &limits);
        validate(&chk.trajectory(0.0, 0.05).unwrap(), &limits);
    }
}

#[test]
fn starts_and_ends_at_rest_on_the_waypoints() {
    let path = iiwa_path();
    let limits = Limits::iiwa14("");
    let s = time_optimal(&path, &limits, &Options::default()).unwrap();
    let pts = s.sample(0.05).unwrap();
    let (first, last) = (&pts[0], &pts[pts.len() - 1]);
    assert_eq!(first.t, 0.0);
    assert!((last.t - s.duration()).abs() < 1e-12);
    assert!(first.qd.iter().chain(&last.qd).all(|v| v.abs() < 1e-12));
    let end = [0.9, -0.2, 0.4, -1.1, -0.5, 0.7, 0.3];
    assert!(last.q.iter().zip(end).all(|(a, b)| (a - b).abs() < 1e-9));
    assert!(
        pts.windows(2)
            .all(|w| w[1].t - w[0].t <= MAX_SAMPLE_SPACING + 1e-12)
    );
    let offset = s.trajectory(10.0, 0.05).unwrap();
    assert_eq!(offset.points[0].t, 10.0);
    assert_eq!(offset.joint_names, limits.joint_names);
}

#[test]
fn straight_segment_reaches_the_velocity_limit() {
    // 3 rad at vmax 1, amax 2: trapezoid of 3/1 + 1/2 = 3.5 s.
    let path = JointPath::new(vec![vec![0.0], vec![3.0]], 0.1).unwrap();
    let limits = one_joint(1.0, 2.0);
    let s = time_optimal(&path, &limits, &Options { grid_points: 200 }).unwrap();
    assert!((s.duration() - 3.5).abs() < 3.5 * 2e-3, "{}", s.duration());
    assert!(
        s.duration() >= 3.5 - 1e-9,
        "faster than physically possible"
    );
    let pts = s.sample(0.01).unwrap();
    let vpeak = pts.iter().map(|p| p.qd[0].abs()).fold(0.0, f64::max);
    assert!(
        (vpeak - 1.0).abs() < 1e-6,
        "peak {vpeak} stretch {}",
        s.stretch()
    );
    validate(&s.trajectory(0.0, 0.05).unwrap(), &limits);
}

#[test]
fn zero_length_segments_change_nothing() {
    let limits = Limits::iiwa14("");
    let a = vec![0.0; 7];
    let b = vec![0.4, 0.2, 0.0, -0.3, 0.1, 0.5, 0.0];
    let plain = JointPath::new(vec![a.clone(), b.clone()], 0.05).unwrap();
    let dup = JointPath::new(vec![a.clone(), a.clone(), b.clone(), b.clone()], 0.05).unwrap();
    let o = Options::default();
    let d1 = time_optimal(&plain, &limits, &o).unwrap().duration();
    let d2 = time_optimal(&dup, &limits, &o).unwrap().duration();
    assert!((d1 - d2).abs() < 1e-9 * d1);
}

#[test]
fn single_waypoint_is_a_rest_that_can_fill_a_slot() {
    let limits = Limits::iiwa14("");
    let path = JointPath::new(vec![vec![0.1; 7]], 0.05).unwrap();
    let s = time_optimal(&path, &limits, &Options::default()).unwrap();
    assert_eq!(s.duration(), 0.0);
    assert_eq!(s.sample(0.05).unwrap().len(), 1);
    let hold = fit_to_duration(&path, &limits, 0.5, FitMode::Exact, &Options::default()).unwrap();
    let t = hold.trajectory(0.0, 0.05).unwrap();
    assert_eq!(t.points.len(), 11);
    assert!((t.points[10].t - 0.5).abs() < 1e-12);
    assert!(
        t.points
            .iter()
            .all(|p| p.q == vec![0.1; 7] && p.qd == vec![0.0; 7])
    );
    validate(&t, &limits);
}

#[test]
fn sharp_corner_comes_to_rest() {
    let path = JointPath::new(vec![vec![0.0, 0.0], vec![1.0, 0.0], vec![1.0, 1.0]], 0.0).unwrap();
    let limits = Limits::new(vec!["a".into(), "b".into()], vec![1.0; 2], vec![2.0; 2]).unwrap();
    let s = time_optimal(&path, &limits, &Options::default()).unwrap();
    // Two rest-to-rest moves of 1 rad: each 1/1 + 1/2 = 1.5 s.
    assert!((s.duration() - 3.0).abs() < 3.0 * 5e-3, "{}", s.duration());
    let mid = s.state(s.duration() / 2.0);
    assert!(mid.qd.iter().all(|v| v.abs() < 0.05), "{:?}", mid.qd);
    validate(&s.trajectory(0.0, 0.05).unwrap(), &limits);
}

#[test]
fn invalid_limits_are_rejected_with_the_joint_named() {
    let path = JointPath::new(vec![vec![0.0], vec![1.0]], 0.1).unwrap();
    let zero = Limits {
        joint_names: vec!["wrist".into()],
        vmax: vec![0.0],
        amax: vec![1.0],
    };
    let err = time_optimal(&path, &zero, &Options::default()).unwrap_err();
    assert!(matches!(err, TimescaleError::InvalidLimits { .. }));
    assert!(err.to_string().contains("wrist") && err.to_string().contains("vmax"));
    assert!(Limits::new(vec!["a".into()], vec![1.0], vec![f64::NAN]).is_err());
    let err = time_optimal(&path, &Limits::iiwa14(""), &Options::default()).unwrap_err();
    assert_eq!(err, TimescaleError::JointCount { path: 1, limits: 7 });
    let err = time_optimal(&path, &one_joint(1.0, 1.0), &Options { grid_points: 1 });
    assert!(matches!(err, Err(TimescaleError::InvalidOption { .. })));
}

#[test]
fn allotment_shorter_than_optimum_says_by_how_much() {
    let path = iiwa_path();
    let limits = Limits::iiwa14("");
    let o = Options::default();
    let t_opt = time_optimal(&path, &limits, &o).unwrap().duration();
    let err = fit_to_duration(&path, &limits, t_opt - 0.25, FitMode::Exact, &o).unwrap_err();
    match &err {
        TimescaleError::AllotmentTooShort { short_by, .. } => {
            assert!((short_by - 0.25).abs() < 1e-9)
        }
        other => panic!("unexpected {other:?}"),
    }
    assert!(err.to_string().contains("0.250000 s shorter"), "{err}");
}

#[test]
fn fitting_meets_the_slot_and_is_smoother_than_the_optimum() {
    let path = iiwa_path();
    let limits = Limits::iiwa14("");
    let o = Options::default();
    let opt = time_optimal(&path, &limits, &o).unwrap();
    let allotted = opt.duration() * 1.5;
    let exact = fit_to_duration(&path, &limits, allotted, FitMode::Exact, &o).unwrap();
    assert!((exact.duration() - allotted).abs() < 1e-9);
    let late = fit_to_duration(&path, &limits, allotted, FitMode::NoLaterThan, &o).unwrap();
    assert!(late.duration() <= allotted + 1e-12);
    assert!(late.duration() > opt.duration());
    let t = exact.trajectory(0.0, 0.05).unwrap();
    validate(&t, &limits);
    assert!((t.points[t.points.len() - 1].t - allotted).abs() < 1e-9);
    let energy = |s: &Scaling| -> f64 {
        let pts = s.sample(0.01).unwrap();
        pts.windows(2)
            .map(|w| {
                let dt = w[1].t - w[0].t;
                w[0].qdd
                    .iter()
                    .zip(&limits.amax)
                    .map(|(a, m)| (a / m).powi(2))
                    .sum::<f64>()
                    * dt
            })
            .sum()
    };
    let mut stretched = opt.clone();
    stretched.stretch_to(allotted);
    assert!(
        energy(&exact) < energy(&stretched),
        "fitted {} vs uniformly slowed optimum {}",
        energy(&exact),
        energy(&stretched)
    );
    // Exactly at the optimum also works.
    let tight = fit_to_duration(&path, &limits, opt.duration(), FitMode::Exact, &o).unwrap();
    validate(&tight.trajectory(0.0, 0.05).unwrap(), &limits);
}

#[test]
fn estimate_is_conservative_and_close() {
    let path = iiwa_path();
    let limits = Limits::iiwa14("");
    let fine = time_optimal(&path, &limits, &Options { grid_points: 1000 }).unwrap();
    let est = estimate_duration(&path, &limits).unwrap();
    assert!(
        est >= fine.duration() * (1.0 - 1e-3),
        "{est} vs {}",
        fine.duration()
    );
    assert!(est <= fine.duration() * 1.1, "{est} vs {}", fine.duration());
    let w = vec![vec![0.0; 7], vec![0.5; 7]];
    assert!(duration_lower_bound(&w, &limits) <= est);
}

#[test]
fn certified_scaling_respects_limits_between_grid_points() {
    // Dense sampling probes inside the blend-arc intervals, where the grid constraints alone
    // do not hold; certification must have slowed the motion enough.
    let path = iiwa_path();
    let limits = Limits::iiwa14("");
    for grid_points in [20, 100] {
        let o = Options { grid_points };
        for s in [
            time_optimal(&path, &limits, &o).unwrap(),
            time_optimal_reachability(&path, &limits, &o).unwrap(),
        ] {
            validate(&s.trajectory(0.0, 0.0007).unwrap(), &limits);
        }
    }
}

#[test]
fn random_paths_agree_validate_and_fit() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let limits = Limits::iiwa14("");
    let o = Options { grid_points: 60 };
    for case in 0..12 {
        let n = rng.random_range(2..=6);
        let mut w: Vec<Vec<f64>> = (0..n)
            .map(|_| (0..7).map(|_| rng.random_range(-1.5..1.5)).collect())
            .collect();
        if case % 4 == 0 {
            // Include a reversal and a repeated point.
            w.push(w[0].clone());
            w.push(w[0].clone());
        }
        let tol = [0.0, 0.02, 0.1][case % 3];
        let path = JointPath::new(w, tol).unwrap();
        let opt = time_optimal(&path, &limits, &o).unwrap();
        let chk = time_optimal_reachability(&path, &limits, &o).unwrap();
        let rel = (opt.duration() - chk.duration()).abs() / chk.duration();
        assert!(
            rel < 1e-2,
            "case {case}: {} vs {}",
            opt.duration(),
            chk.duration()
        );
        validate(&opt.trajectory(0.0, 0.01).unwrap(), &limits);
        let fit =
            fit_to_duration(&path, &limits, 1.3 * opt.duration(), FitMode::Exact, &o).unwrap();
        assert!((fit.duration() - 1.3 * opt.duration()).abs() < 1e-9);
        validate(&fit.trajectory(0.0, 0.01).unwrap(), &limits);
    }
}

/// A roadmap path (home, a collinear chain, blends meeting head to head) whose blends left
/// line spans of ~1e-17 rad between them; the scaling stalled there (infinite duration).
#[test]
fn blends_meeting_head_to_head_scale_to_a_finite_duration() {
    let w: Vec<Vec<f64>> =
        serde_json::from_str(include_str!("../../tests/data/chain_path.json")).unwrap();
    let path = JointPath::new(w, 0.01).unwrap();
    assert!(path.spans().iter().all(|s| s.len > 1e-12));
    let limits = Limits::iiwa14("");
    let d = estimate_duration(&path, &limits).unwrap();
    assert!(d.is_finite() && d > 0.0, "{d}");
}
