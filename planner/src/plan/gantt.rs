//! Gantt charts of a finished [`Plan`]: one row per arm, its actions as bars, its motion
//! (from the trajectory's velocities) between them, idle time blank. [`svg`] is the file
//! beside a plan; [`text`] is the same chart for a terminal.
//!
//! Both read only the CONTRACTS §3 plan (schedule + trajectories), so they draw any plan,
//! including one received over the network.

use std::fmt::Write as _;

use duet_protocol::{Plan, Trajectory};

/// Joint speed (rad/s) above which an arm counts as moving.
const MOVING: f64 = 1e-3;

/// Intervals `[t0, t1]` in which `traj` moves (some joint faster than [`MOVING`]).
fn moving_intervals(traj: &Trajectory) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    let mut open: Option<f64> = None;
    let mut last_t = 0.0;
    for p in &traj.points {
        let moving = p.qd.iter().any(|v| v.abs() > MOVING);
        match (moving, open) {
            (true, None) => open = Some(last_t),
            (false, Some(t0)) => {
                out.push((t0, p.t));
                open = None;
            }
            _ => {}
        }
        last_t = p.t;
    }
    if let Some(t0) = open {
        out.push((t0, last_t));
    }
    out
}

/// Fill colour of an action kind (stable, so charts of different plans compare).
fn colour(kind: &str) -> &'static str {
    match kind {
        "glue" => "#e0a030",
        "pick" => "#4a90d9",
        "place" => "#50a860",
        _ => {
            const PALETTE: [&str; 4] = ["#a070c0", "#c05050", "#40a0a0", "#808080"];
            let h = kind
                .bytes()
                .fold(0usize, |h, b| h.wrapping_mul(31) + b as usize);
            PALETTE[h % PALETTE.len()]
        }
    }
}

fn xml(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A round tick step (1, 2 or 5 × 10^k s) giving at most about `ticks` ticks over `span`.
fn nice_step(span: f64, ticks: usize) -> f64 {
    let raw = span / ticks.max(1) as f64;
    let mag = 10f64.powf(raw.max(1e-9).log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag)
}

/// The arms of a plan: those with a trajectory, then any that only appear in the schedule.
fn arms(plan: &Plan) -> Vec<String> {
    let mut arms: Vec<String> = plan.trajectories.keys().cloned().collect();
    for a in &plan.schedule {
        if !arms.contains(&a.arm) {
            arms.push(a.arm.clone());
        }
    }
    arms
}

/// An SVG Gantt chart: a time axis in seconds, per arm a thin grey band where it moves and
/// a coloured bar per action (hover: OVC, action, location, times).
pub fn svg(plan: &Plan) -> String {
    let arms = arms(plan);
    let (left, width, row) = (90.0, 900.0, 44.0);
    let span = plan.makespan.max(1e-9);
    let x = |t: f64| left + width * (t / span).clamp(0.0, 1.0);
    let height = 60.0 + row * arms.len() as f64;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{:.0}\" height=\"{height:.0}\" \
         font-family=\"sans-serif\" font-size=\"12\">",
        left + width + 20.0
    );
    let _ = writeln!(
        s,
        "<text x=\"{left}\" y=\"14\">{} · {} · makespan {:.2} s · lower bound {:.2} s{}</text>",
        xml(&plan.workcell),
        xml(&plan.strategy),
        plan.makespan,
        plan.lower_bound,
        if plan.optimal { " (optimal)" } else { "" }
    );
    // axis: about ten ticks at a round step
    let step = nice_step(span, 10);
    let axis_y = 30.0 + row * arms.len() as f64;
    let mut t = 0.0;
    while t <= span + 1e-9 {
        let _ = writeln!(
            s,
            "<line x1=\"{0:.1}\" y1=\"22\" x2=\"{0:.1}\" y2=\"{axis_y:.0}\" stroke=\"#ddd\"/>\
             <text x=\"{0:.1}\" y=\"{1:.0}\" text-anchor=\"middle\">{t:.0} s</text>",
            x(t),
            axis_y + 14.0
        );
        t += step;
    }
    for (i, arm) in arms.iter().enumerate() {
        let y = 28.0 + row * i as f64;
        let _ = writeln!(s, "<text x=\"5\" y=\"{:.0}\">{}</text>", y + 20.0, xml(arm));
        if let Some(traj) = plan.trajectories.get(arm) {
            for (t0, t1) in moving_intervals(traj) {
                let _ = writeln!(
                    s,
                    "<rect x=\"{:.1}\" y=\"{:.0}\" width=\"{:.1}\" height=\"6\" fill=\"#bbb\">\
                     <title>{arm} moving {t0:.2}–{t1:.2} s</title></rect>",
                    x(t0),
                    y + 12.0,
                    (x(t1) - x(t0)).max(0.5)
                );
            }
        }
        for e in plan.schedule.iter().filter(|e| &e.arm == arm) {
            let _ = writeln!(
                s,
                "<rect x=\"{:.1}\" y=\"{y:.0}\" width=\"{:.1}\" height=\"30\" fill=\"{}\" \
                 stroke=\"#333\" stroke-width=\"0.5\"><title>{} {} at {} {:.2}–{:.2} s</title></rect>",
                x(e.start),
                (x(e.end) - x(e.start)).max(1.0),
                colour(&e.kind),
                xml(&e.ovc),
                xml(&e.kind),
                xml(&e.location),
                e.start,
                e.end
            );
        }
    }
    s + "</svg>\n"
}

/// A terminal Gantt chart `width` columns wide (plus labels): per arm, `█` where an action
/// runs, `─` where the arm moves, blank where it waits; a time axis below. A column shows
/// what covers most of its time.
pub fn text(plan: &Plan, width: usize) -> String {
    let width = width.max(10);
    let arms = arms(plan);
    let label = arms
        .iter()
        .map(|a| a.chars().count())
        .max()
        .unwrap_or(0)
        .max(4);
    let span = plan.makespan.max(1e-9);
    let dt = span / width as f64;
    let mut out = String::new();
    for arm in &arms {
        let moving = plan
            .trajectories
            .get(arm)
            .map(moving_intervals)
            .unwrap_or_default();
        let actions: Vec<(f64, f64)> = plan
            .schedule
            .iter()
            .filter(|e| &e.arm == arm)
            .map(|e| (e.start, e.end))
            .collect();
        let cover = |iv: &[(f64, f64)], a: f64, b: f64| -> f64 {
            iv.iter()
                .map(|&(s, e)| (e.min(b) - s.max(a)).max(0.0))
                .sum()
        };
        let row: String = (0..width)
            .map(|c| {
                let (a, b) = (c as f64 * dt, (c + 1) as f64 * dt);
                let act = cover(&actions, a, b);
                let mov = cover(&moving, a, b);
                if act >= 0.5 * dt || (act > 0.0 && act >= mov) {
                    '█'
                } else if mov >= 0.5 * dt || mov > 0.0 {
                    '─'
                } else {
                    ' '
                }
            })
            .collect();
        let _ = writeln!(out, "{arm:>label$} │{row}│");
    }
    // axis: ticks at a round step of seconds, about one per ten columns
    let step = nice_step(span, (width / 10).max(1));
    let mut axis = vec!['─'; width];
    let mut labels = vec![' '; width + 8];
    let mut k = 0usize;
    loop {
        let t = k as f64 * step;
        if t > span + 1e-9 {
            break;
        }
        let c = ((t / dt).round() as usize).min(width - 1);
        axis[c] = '┴';
        let txt = format!("{t:.0}s");
        for (i, ch) in txt.chars().enumerate() {
            if let Some(slot) = labels.get_mut(c + i) {
                *slot = ch;
            }
        }
        k += 1;
    }
    let pad = " ".repeat(label + 1);
    let labels: String = labels.iter().collect();
    let labels = format!(" {labels}");
    let _ = writeln!(out, "{pad}└{}┘", axis.iter().collect::<String>());
    let _ = writeln!(out, "{pad}{}", labels.trim_end());
    let _ = writeln!(out, "{pad}█ action   ─ moving   (blank) waiting");
    out
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use duet_protocol::plan::PLAN_VERSION;
    use duet_protocol::{ScheduledAction, TrajectoryPoint};

    use super::*;

    fn plan() -> Plan {
        let traj = |moves: &[(f64, f64)]| Trajectory {
            joint_names: vec!["j1".into()],
            points: (0..=100)
                .map(|i| {
                    let t = i as f64 * 0.1;
                    let v = if moves.iter().any(|&(a, b)| t > a && t < b) {
                        0.5
                    } else {
                        0.0
                    };
                    TrajectoryPoint {
                        t,
                        q: vec![0.0],
                        qd: vec![v],
                        qdd: vec![0.0],
                    }
                })
                .collect(),
        };
        let act = |arm: &str, ovc: &str, kind: &str, s: f64, e: f64| ScheduledAction {
            ovc: ovc.into(),
            action: 0,
            kind: kind.into(),
            arm: arm.into(),
            location: "loc_1".into(),
            start: s,
            end: e,
        };
        Plan {
            version: PLAN_VERSION,
            workcell: "cell-b".into(),
            makespan: 10.0,
            lower_bound: 8.0,
            optimal: false,
            grounded_locations: BTreeMap::new(),
            schedule: vec![
                act("left", "o1", "glue", 2.0, 4.0),
                act("right", "o2", "pick", 5.0, 6.0),
            ],
            trajectories: BTreeMap::from([
                ("left".to_string(), traj(&[(0.0, 2.0), (4.0, 6.0)])),
                ("right".to_string(), traj(&[(0.0, 5.0)])),
            ]),
            strategy: "staams".into(),
            solve_time: 0.1,
        }
    }

    #[test]
    fn the_terminal_chart_shows_actions_motion_and_waiting_where_they_happen() {
        let t = text(&plan(), 20);
        let rows: Vec<&str> = t.lines().collect();
        let left: Vec<char> = rows[0].split('│').nth(1).unwrap().chars().collect();
        let right: Vec<char> = rows[1].split('│').nth(1).unwrap().chars().collect();
        assert_eq!(left.len(), 20);
        // 0.5 s per column: left moves 0–2 s, glues 2–4 s, moves 4–6 s, then waits
        assert_eq!(left[1], '─');
        assert_eq!(left[5], '█');
        assert_eq!(left[9], '─');
        assert_eq!(left[15], ' ');
        assert_eq!(right[10], '█');
        assert!(rows[0].trim_start().starts_with("left"));
        assert!(t.contains("0s") && t.contains("10s"), "{t}");
        assert_eq!(nice_step(69.55, 7), 10.0);
        assert_eq!(nice_step(10.0, 2), 5.0);
        assert_eq!(nice_step(0.3, 3), 0.1);
    }

    #[test]
    fn the_svg_has_a_bar_per_action_and_escapes_names() {
        let mut p = plan();
        p.schedule[0].location = "a<b>".into();
        let s = svg(&p);
        assert_eq!(s.matches("stroke=\"#333\"").count(), 2);
        assert!(s.contains("a&lt;b&gt;"));
        assert!(s.starts_with("<svg") && s.ends_with("</svg>\n"));
        assert!(s.contains("makespan 10.00 s"));
    }
}
