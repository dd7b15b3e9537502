//! Travels split into timed parts ([`crate::staams::PartTiming`]): a travel's trajectory
//! is its reachability time-scaling ([`super::scaled_travel`]) slowed uniformly to its
//! slot, so where along its roadmap path the arm is at each share of the slot is known
//! beforehand. Each part is a share of the travel's duration and the roadmap vertices
//! whose segments the path runs along meanwhile; the schedule then lets the other arm
//! near a path's start once the arm is past it, and near its end only when it gets there.

use crate::staams::PartTiming;
use crate::timescale::{JointPath, Scaling};

/// Timed parts per travel.
pub const TRAVEL_PARTS: usize = 4;

/// How far (a share of the duration) each part's window reaches into its neighbours',
/// against the sampling and interpolation of the executed trajectory.
const OVERLAP: f64 = 0.02;

/// The parts of a travel scaled by `sc` along `path`, whose waypoints are the roadmap
/// vertices `ids`; none for a motionless or degenerate one.
pub(super) fn of(sc: &Scaling, path: &JointPath, ids: &[usize]) -> Vec<(PartTiming, Vec<usize>)> {
    let d = sc.duration();
    if !(d.is_finite() && d > 0.0) || ids.len() < 3 {
        return Vec::new();
    }
    let k = TRAVEL_PARTS as f64;
    (0..TRAVEL_PARTS)
        .map(|j| {
            let from = (j as f64 / k - OVERLAP).max(0.0);
            let to = ((j + 1) as f64 / k + OVERLAP).min(1.0);
            let (i0, i1) = path.waypoints_along(sc.arc_at(from * d), sc.arc_at(to * d));
            let (i0, i1) = (i0.min(ids.len() - 1), i1.min(ids.len() - 1));
            (PartTiming { from, to }, ids[i0..=i1].to_vec())
        })
        .collect()
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::timescale::{Limits, Options, time_optimal_reachability};

    /// Wherever the motion is, at every instant, a part whose window holds that instant
    /// runs along the waypoints there (and the windows cover the whole travel).
    #[test]
    fn every_instant_of_the_motion_is_in_a_part_of_its_window() {
        // a zig-zag through 9 waypoints in 2 joints, with repeated and straight ones
        let w: Vec<Vec<f64>> = [
            [0.0, 0.0],
            [0.3, 0.1],
            [0.3, 0.1],
            [0.6, 0.0],
            [0.9, -0.1],
            [1.0, 0.4],
            [1.4, 0.5],
            [1.4, 1.0],
            [1.5, 1.05],
        ]
        .iter()
        .map(|p| p.to_vec())
        .collect();
        let ids: Vec<usize> = (100..100 + w.len()).collect();
        let path = JointPath::new(w, 0.01).unwrap();
        let limits = Limits {
            joint_names: vec!["a".into(), "b".into()],
            vmax: vec![1.0, 0.7],
            amax: vec![2.0, 1.5],
        };
        let sc = time_optimal_reachability(&path, &limits, &Options { grid_points: 60 }).unwrap();
        let parts = of(&sc, &path, &ids);
        assert_eq!(parts.len(), TRAVEL_PARTS);
        assert_eq!(parts[0].0.from, 0.0);
        assert_eq!(parts[TRAVEL_PARTS - 1].0.to, 1.0);
        // the parts are runs along the path, not all of it
        assert!(!parts[0].1.contains(&ids[ids.len() - 1]), "{parts:?}");
        assert!(!parts[TRAVEL_PARTS - 1].1.contains(&ids[0]), "{parts:?}");
        let d = sc.duration();
        for i in 0..=2000 {
            let t = d * i as f64 / 2000.0;
            let s = sc.arc_at(t);
            let (i0, i1) = path.waypoints_along(s, s);
            let covered = parts.iter().any(|(p, run)| {
                p.from * d <= t + 1e-12
                    && t <= p.to * d + 1e-12
                    && run.contains(&ids[i0])
                    && run.contains(&ids[i1])
            });
            assert!(
                covered,
                "t = {t:.4} s (arc {s:.4}, waypoints {i0}..{i1}): {parts:?}"
            );
        }
    }

    #[test]
    fn a_motionless_or_direct_travel_stays_whole() {
        let path = JointPath::new(vec![vec![0.0], vec![1.0]], 0.01).unwrap();
        let limits = Limits {
            joint_names: vec!["a".into()],
            vmax: vec![1.0],
            amax: vec![1.0],
        };
        let sc = time_optimal_reachability(&path, &limits, &Options { grid_points: 20 }).unwrap();
        assert!(of(&sc, &path, &[1, 2]).is_empty());
    }
}
