//! Sampling a time-stamped trajectory at any time: positions by cubic Hermite between
//! samples (positions and velocities match at every sample), velocities linear between
//! samples (so a commanded velocity never exceeds the larger of its two neighbours, which
//! the planner validated against the limits; a Hermite derivative can overshoot them), held
//! at the ends.

use duet_protocol::{Trajectory, TrajectoryPoint};

/// Where `t` falls: before the first sample, after the last, or inside the interval
/// between samples `a` and `b` at fraction `s` of its length `h`.
enum At<'a> {
    Before,
    After,
    Inside {
        a: &'a TrajectoryPoint,
        b: &'a TrajectoryPoint,
        h: f64,
        s: f64,
    },
}

fn locate(traj: &Trajectory, t: f64) -> Option<At<'_>> {
    let pts = &traj.points;
    let (first, last) = (pts.first()?, pts.last()?);
    if t <= first.t {
        return Some(At::Before);
    }
    if t >= last.t {
        return Some(At::After);
    }
    // first index whose time is > t; t is strictly inside (first.t, last.t)
    let k = pts.partition_point(|p| p.t <= t).clamp(1, pts.len() - 1);
    let (a, b) = (&pts[k - 1], &pts[k]);
    let h = b.t - a.t;
    Some(At::Inside {
        a,
        b,
        h,
        s: (t - a.t) / h,
    })
}

/// Position and velocity of `traj` at time `t` (seconds from the plan's start). Before the
/// first sample: the first position at rest; after the last: the last position at rest.
/// `traj` must have at least one sample.
pub fn sample(traj: &Trajectory, t: f64) -> (Vec<f64>, Vec<f64>) {
    let n = traj.points.first().map(|p| p.q.len()).unwrap_or(0);
    match locate(traj, t) {
        None => (Vec::new(), Vec::new()),
        Some(At::Before) => (traj.points[0].q.clone(), vec![0.0; n]),
        Some(At::After) => (traj.points[traj.points.len() - 1].q.clone(), vec![0.0; n]),
        Some(At::Inside { a, b, h, s }) => {
            let (s2, s3) = (s * s, s * s * s);
            let (h00, h10, h01, h11) = (
                2.0 * s3 - 3.0 * s2 + 1.0,
                s3 - 2.0 * s2 + s,
                -2.0 * s3 + 3.0 * s2,
                s3 - s2,
            );
            (0..n)
                .map(|j| {
                    let q = h00 * a.q[j] + h10 * h * a.qd[j] + h01 * b.q[j] + h11 * h * b.qd[j];
                    (q, (1.0 - s) * a.qd[j] + s * b.qd[j])
                })
                .unzip()
        }
    }
}

/// The rate of change of [`sample`]'s positions at `t`: the derivative of the Hermite
/// cubic between the neighbouring samples (zero outside the trajectory). This is how fast
/// the streamed set-points move, so the verifier checks it against the speed limits; it
/// can exceed both neighbouring samples' velocities when they are inconsistent with the
/// positions.
pub fn position_rate(traj: &Trajectory, t: f64) -> Vec<f64> {
    let n = traj.points.first().map(|p| p.q.len()).unwrap_or(0);
    let Some(At::Inside { a, b, h, s }) = locate(traj, t) else {
        return vec![0.0; n];
    };
    let s2 = s * s;
    let (d00, d10, d01, d11) = (
        6.0 * s2 - 6.0 * s,
        3.0 * s2 - 4.0 * s + 1.0,
        -6.0 * s2 + 6.0 * s,
        3.0 * s2 - 2.0 * s,
    );
    (0..n)
        .map(|j| (d00 * a.q[j] + d10 * h * a.qd[j] + d01 * b.q[j] + d11 * h * b.qd[j]) / h)
        .collect()
}

/// Time of the last sample.
pub fn end_time(traj: &Trajectory) -> f64 {
    traj.points.last().map(|p| p.t).unwrap_or(0.0)
}

#[cfg(test)]
mod tests {
    use duet_protocol::TrajectoryPoint;

    use super::*;

    fn line() -> Trajectory {
        // q = t on [0, 1], sampled every 0.25 s
        Trajectory {
            joint_names: vec!["j".into()],
            points: (0..=4)
                .map(|i| TrajectoryPoint {
                    t: i as f64 * 0.25,
                    q: vec![i as f64 * 0.25],
                    qd: vec![1.0],
                    qdd: vec![],
                })
                .collect(),
        }
    }

    #[test]
    fn the_commanded_velocity_stays_between_the_neighbouring_samples() {
        // two samples at the 1 rad/s limit whose positions are 0.4 % further apart than the
        // velocities imply (rounding in a time-scaled trajectory): the Hermite derivative
        // would command 1.006 rad/s mid-way, beyond the limit (seen in `duet demo`)
        let tr = Trajectory {
            joint_names: vec!["j".into()],
            points: vec![
                TrajectoryPoint {
                    t: 0.0,
                    q: vec![0.0],
                    qd: vec![1.0],
                    qdd: vec![],
                },
                TrajectoryPoint {
                    t: 0.05,
                    q: vec![0.0502],
                    qd: vec![1.0],
                    qdd: vec![],
                },
            ],
        };
        for i in 1..50 {
            let (q, qd) = sample(&tr, i as f64 * 0.001);
            assert!(qd[0] <= 1.0 + 1e-12, "qd {} at step {i}", qd[0]);
            assert!(q[0] > 0.0 && q[0] < 0.0502);
        }
    }

    #[test]
    fn hermite_reproduces_a_line_and_holds_at_the_ends() {
        let tr = line();
        for t in [0.1, 0.3, 0.5, 0.77, 0.99] {
            let (q, qd) = sample(&tr, t);
            assert!((q[0] - t).abs() < 1e-12, "t={t} q={q:?}");
            assert!((qd[0] - 1.0).abs() < 1e-12);
        }
        assert_eq!(sample(&tr, -1.0), (vec![0.0], vec![0.0]));
        assert_eq!(sample(&tr, 5.0), (vec![1.0], vec![0.0]));
        assert_eq!(end_time(&tr), 1.0);
    }
}
