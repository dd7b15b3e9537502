//! Demonstrated locations: the tool pose during each trigger press or, at benches without a
//! trigger, each dwell (the tool held still for a moment).

use duet_protocol::Pose;

/// A demonstrated location: when, and the tool pose in the session's reference frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Demo {
    /// Time of the press (or the dwell's start).
    pub t: f64,
    /// `reference_from_tool`.
    pub pose: Pose,
}

/// Dwell detection settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DwellParams {
    /// The tool counts as still while it stays within this distance (m) of where it stopped.
    pub radius: f64,
    /// Minimum time (s) still.
    pub min_duration: f64,
}

/// The pose sample nearest to `t` (poses sorted by time).
pub fn pose_at(poses: &[(f64, Pose)], t: f64) -> Option<Pose> {
    if poses.is_empty() {
        return None;
    }
    let i = poses.partition_point(|(pt, _)| *pt < t);
    let candidates = [i.checked_sub(1), (i < poses.len()).then_some(i)];
    candidates
        .into_iter()
        .flatten()
        .min_by(|&a, &b| (poses[a].0 - t).abs().total_cmp(&(poses[b].0 - t).abs()))
        .map(|k| poses[k].1)
}

/// Demonstrations from presses `(press, release)` whose press lies in `(after, until]`:
/// the pose at the middle of the press (at the press when not yet released).
pub fn from_presses(
    presses: &[(f64, Option<f64>)],
    poses: &[(f64, Pose)],
    after: f64,
    until: f64,
) -> Vec<Demo> {
    presses
        .iter()
        .filter(|(t, _)| *t > after && *t <= until)
        .filter_map(|&(t, release)| {
            let mid = release.map_or(t, |r| 0.5 * (t + r));
            pose_at(poses, mid).map(|pose| Demo { t, pose })
        })
        .collect()
}

/// Dwells starting in `(after, until]`: the pose at the middle of each still stretch.
pub fn from_dwells(
    poses: &[(f64, Pose)],
    after: f64,
    until: f64,
    params: DwellParams,
) -> Vec<Demo> {
    let start = poses.partition_point(|(t, _)| *t <= after);
    let mut out = Vec::new();
    let mut i = start;
    while i < poses.len() && poses[i].0 <= until {
        let anchor = poses[i].1.p;
        let mut j = i;
        while j + 1 < poses.len() && dist(poses[j + 1].1.p, anchor) <= params.radius {
            j += 1;
        }
        if poses[j].0 - poses[i].0 >= params.min_duration {
            let mid = (i + j) / 2;
            out.push(Demo {
                t: poses[i].0,
                pose: poses[mid].1,
            });
            i = j + 1;
        } else {
            i += 1;
        }
    }
    out
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn track(points: &[(f64, f64)]) -> Vec<(f64, Pose)> {
        points
            .iter()
            .map(|&(t, x)| (t, Pose::from_translation([x, 0.0, 0.0])))
            .collect()
    }

    #[test]
    fn dwells_are_found_where_the_tool_stays_still() {
        let mut pts = Vec::new();
        for k in 0..600 {
            let t = k as f64 / 60.0;
            // moving at 5 cm/s, still between 3 s and 4 s
            let x = if t < 3.0 {
                0.05 * t
            } else if t < 4.0 {
                0.15
            } else {
                0.15 + 0.05 * (t - 4.0)
            };
            pts.push((t, x));
        }
        let poses = track(&pts);
        let d = from_dwells(
            &poses,
            -1.0,
            100.0,
            DwellParams {
                radius: 0.005,
                min_duration: 0.5,
            },
        );
        assert_eq!(d.len(), 1, "{d:?}");
        assert!((d[0].pose.p[0] - 0.15).abs() < 0.006);
    }

    #[test]
    fn presses_take_the_pose_mid_press() {
        let poses = track(&[(1.0, 0.1), (1.1, 0.2), (1.2, 0.3)]);
        let d = from_presses(&[(1.0, Some(1.2)), (5.0, None)], &poses, 0.0, 2.0);
        assert_eq!(d.len(), 1);
        assert_eq!(d[0].pose.p[0], 0.2);
    }
}
