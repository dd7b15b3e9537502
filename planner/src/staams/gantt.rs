//! A Gantt chart of a schedule as a standalone SVG: one row per arm, actions as coloured
//! bars labelled with their OVC (glue amber, pick blue, place green, others grey), travels
//! as thin grey bars, a time axis in seconds.

use std::fmt::Write;

use super::clash::Occupancy;
use super::instance::Instance;
use super::schedule::Schedule;

const WIDTH: f64 = 1000.0;
const LEFT: f64 = 70.0;
const ROW: f64 = 50.0;

fn colour(kind: &str) -> &'static str {
    match kind {
        "glue" => "#e8a33d",
        "pick" => "#3d7fe8",
        "place" => "#3db36b",
        _ => "#999999",
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The chart.
pub fn gantt_svg(inst: &Instance, s: &Schedule) -> String {
    let span = s.makespan.max(1e-9);
    let x = |t: f64| LEFT + (WIDTH - LEFT - 20.0) * t / span;
    let height = 40.0 + ROW * inst.arms.len() as f64 + 30.0;
    let mut out = String::new();
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{height}" font-family="sans-serif" font-size="11">"#
    );
    let _ = writeln!(
        out,
        r#"<text x="{LEFT}" y="16">makespan {:.2} s</text>"#,
        s.makespan
    );
    for (a, arm) in inst.arms.iter().enumerate() {
        let y = 30.0 + ROW * a as f64;
        let _ = writeln!(
            out,
            r#"<text x="4" y="{:.1}">{}</text>"#,
            y + ROW / 2.0,
            escape(&arm.name)
        );
        for g in s.timelines.get(a).into_iter().flatten() {
            if let Occupancy::Travel(..) = g.occupancy {
                let _ = writeln!(
                    out,
                    r##"<rect class="travel" x="{:.2}" y="{:.1}" width="{:.2}" height="6" fill="#cccccc"/>"##,
                    x(g.start),
                    y + ROW / 2.0 - 3.0,
                    (x(g.end) - x(g.start)).max(0.5)
                );
            }
        }
        for e in s.entries.iter().filter(|e| e.arm == a) {
            let kind = &inst.tasks[e.task].actions[e.action].kind;
            let (x0, x1) = (x(e.start), x(e.end));
            let _ = writeln!(
                out,
                r#"<rect class="action" x="{x0:.2}" y="{:.1}" width="{:.2}" height="{:.1}" fill="{}"><title>{} {} at {} [{:.2}, {:.2}]</title></rect>"#,
                y + 8.0,
                (x1 - x0).max(0.5),
                ROW - 16.0,
                colour(kind),
                escape(&inst.tasks[e.task].name),
                escape(kind),
                escape(&inst.locations[e.location].name),
                e.start,
                e.end
            );
            let _ = writeln!(
                out,
                r#"<text x="{:.2}" y="{:.1}" font-size="9">{}</text>"#,
                x0 + 1.0,
                y + ROW / 2.0 + 3.0,
                escape(&inst.tasks[e.task].name)
            );
        }
    }
    let axis = 30.0 + ROW * inst.arms.len() as f64 + 5.0;
    let step = [0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0]
        .into_iter()
        .find(|st| span / st <= 12.0)
        .unwrap_or(200.0);
    let mut t = 0.0;
    while t <= span + 1e-9 {
        let _ = writeln!(
            out,
            r#"<text x="{:.2}" y="{:.1}">{t}</text>"#,
            x(t),
            axis + 12.0
        );
        t += step;
    }
    out.push_str("</svg>\n");
    out
}
