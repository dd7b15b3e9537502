//! The paper's four showcases (Section VI) as seeded, deterministic recordings: a workpiece
//! on the bench, speech with word times, the glue-gun tip at 60 Hz moving between the
//! demonstrated places, and a trigger press at each `here`.
//!
//! 1. glue points without constraints; 2. ordering constraints between some of them;
//! 3. storages, task templates for bolt insertion with a temporal constraint between glue
//!    and insertion, and their uses; 4. the combination, with the paper's own sentence
//!    "First glue a small bolt here and then within 20 seconds make a point here and then
//!    make a point here in 2 seconds".

use duet_protocol::recording::{
    ButtonRecord, FrameRecord, Header, PoseRecord, RECORDING_VERSION, SpeechRecord, Word,
};
use duet_protocol::{Pose, Record, Recording};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Where the workpiece lies on the bench: `bench_from_workpiece`.
pub const WORKPIECE: Pose = Pose {
    p: [0.55, 0.02, 0.03],
    q: [0.0, 0.0, 0.087155743, 0.996194698],
};

/// A place the instructor points at.
#[derive(Debug, Clone, Copy)]
enum Spot {
    /// A point on the workpiece (workpiece frame, metres).
    Work(f64, f64),
    /// A point on the bench (bench frame).
    Bench(f64, f64),
}

struct Plan {
    text: String,
    spots: Vec<Spot>,
}

fn plan(text: &str, spots: Vec<Spot>) -> Plan {
    Plan {
        text: text.to_string(),
        spots,
    }
}

/// Workpiece spots on a 5 × 6 grid (4 cm pitch), numbered row by row.
fn w(i: usize) -> Spot {
    Spot::Work(
        -0.08 + 0.04 * (i % 5) as f64,
        -0.10 + 0.04 * (i / 5 % 6) as f64,
    )
}

fn storage(name: &str, centre: (f64, f64), yaw: f64, slots: usize) -> Plan {
    let (c, s) = (yaw.cos(), yaw.sin());
    let at = |x: f64, y: f64| Spot::Bench(centre.0 + c * x - s * y, centre.1 + s * x + c * y);
    let (hx, hy) = (0.06, 0.04);
    let mut spots = vec![at(-hx, -hy), at(hx, -hy), at(hx, hy), at(-hx, hy)];
    let mut text = format!("Showing {name} corner here corner here corner here corner here");
    for k in 0..slots {
        let cols = slots.div_ceil(2);
        let x = -hx + 2.0 * hx * (k % cols) as f64 / cols as f64 + hx / cols as f64;
        let y = if k < cols { -hy / 2.0 } else { hy / 2.0 };
        spots.push(at(x, y));
        text.push_str(" location here");
    }
    Plan { text, spots }
}

fn storages() -> Vec<Plan> {
    vec![
        storage("small bolt storage", (0.30, -0.32), 0.3, 6),
        storage("big bolt storage", (0.30, 0.34), -0.2, 4),
    ]
}

fn templates() -> Vec<Plan> {
    vec![
        plan(
            "First glue a point here then pick a bolt from the small bolt storage then place it to the same location",
            vec![w(0)],
        ),
        plan("this task is called glue a small bolt", vec![]),
        plan(
            "First glue a point here then within 10 seconds take a big bolt from the big bolt storage and put it to the same place",
            vec![w(4)],
        ),
        plan("this action is called glue a big bolt", vec![]),
    ]
}

fn script(n: u32) -> Vec<Plan> {
    match n {
        1 => vec![
            plan(
                "Glue a point here and here and here and here",
                (0..4).map(w).collect(),
            ),
            plan(
                "Glue a point here and here and here and here",
                (4..8).map(w).collect(),
            ),
            plan(
                "Make a point here and here and here and here",
                (8..12).map(w).collect(),
            ),
            plan(
                "Glue a point here and here and here and here",
                (12..16).map(w).collect(),
            ),
            plan(
                "Glue a point here and here and here and here",
                (16..20).map(w).collect(),
            ),
            plan(
                "Make a point here and here and here",
                (20..23).map(w).collect(),
            ),
        ],
        2 => vec![
            plan(
                "First glue a point here then glue a point here then glue a point here",
                (0..3).map(w).collect(),
            ),
            plan(
                "Glue a point here and here and here",
                (3..6).map(w).collect(),
            ),
            plan(
                "First make a point here and then within 5 seconds make a point here",
                (6..8).map(w).collect(),
            ),
            plan(
                "Glue a point here and here then glue a point here and here",
                (8..12).map(w).collect(),
            ),
            plan(
                "First glue a point here then glue a point here then glue a point here then glue a point here",
                (12..16).map(w).collect(),
            ),
            plan(
                "Glue a point here before glue a point here",
                (16..18).map(w).collect(),
            ),
            plan(
                "Just make a point here and hmm here",
                (18..20).map(w).collect(),
            ),
        ],
        3 => {
            let mut v = storages();
            v.extend([
                plan(
                    "First glue a point here then within 10 seconds pick a bolt from the small bolt storage and place it to the same location",
                    vec![w(0)],
                ),
                plan("this task is called glue a small bolt", vec![]),
                templates().remove(2),
                plan("this action is called glue a big bolt", vec![]),
                plan("Glue a small bolt here and glue a small bolt here", vec![w(6), w(8)]),
                plan("Glue a big bolt here and glue a big bolt here", vec![w(10), w(14)]),
                plan("Glue a small bolt here then glue a big bolt here", vec![w(16), w(18)]),
                plan("Glue a small bolt here and glue a small bolt here", vec![w(20), w(22)]),
                plan("Glue a point here and here and here and here", vec![w(1), w(3), w(11), w(13)]),
                plan("Glue a point here and here and here", vec![w(21), w(23), w(25)]),
            ]);
            v
        }
        _ => {
            let mut v = storages();
            v.extend(templates());
            v.extend([
                plan(
                    "First glue a small bolt here and then within 20 seconds make a point here and then make a point here in 2 seconds",
                    vec![w(6), w(7), w(8)],
                ),
                plan("First glue a big bolt here then glue a point here and here", vec![w(10), w(11), w(12)]),
                plan("First glue a point here then glue a point here then glue a point here", vec![w(15), w(16), w(17)]),
                plan("Glue a big bolt here and glue a small bolt here", vec![w(20), w(22)]),
                plan("First make a point here then within 5 seconds glue a small bolt here", vec![w(24), w(26)]),
                plan("Glue a point here and here and here for 2 seconds", vec![w(1), w(3), w(13)]),
            ]);
            v
        }
    }
}

/// Pause between utterances (s) per showcase, so 3 and 4 last about three minutes.
fn pause(n: u32) -> f64 {
    match n {
        1 | 2 => 1.2,
        _ => 7.5,
    }
}

/// The seed of showcase `n`'s jitter.
pub fn seed(n: u32) -> u64 {
    0xD0E7_0000 + u64::from(n)
}

fn round(v: f64, digits: i32) -> f64 {
    let k = 10f64.powi(digits);
    (v * k).round() / k
}

/// A waypoint of the tool: still at `pos` from `arrive` to `leave`.
#[derive(Debug, Clone, Copy)]
struct Stop {
    arrive: f64,
    leave: f64,
    pos: [f64; 3],
}

/// Showcase `n` (1–4; anything else gives 4) as a recording.
pub fn showcase(n: u32) -> Recording {
    let mut rng = ChaCha8Rng::seed_from_u64(seed(n));
    let mut records: Vec<Record> = Vec::new();
    records.push(Record::Frame(FrameRecord {
        t: 0.0,
        name: "workpiece".into(),
        parent: "bench".into(),
        pose: WORKPIECE,
    }));
    let home = [0.45, 0.0, 0.20];
    let mut stops = vec![Stop {
        arrive: 0.0,
        leave: 0.0,
        pos: home,
    }];
    let mut presses: Vec<(f64, f64)> = Vec::new();
    let mut t: f64 = 1.0;
    for p in script(n) {
        let mut words = Vec::new();
        let mut spots = p.spots.iter();
        let mut last_here = f64::NEG_INFINITY;
        for word in p.text.split_whitespace() {
            let is_here = word.eq_ignore_ascii_case("here");
            if is_here {
                t = t.max(last_here + 1.7);
            }
            let d = 0.24 + 0.1 * rng.random::<f64>();
            words.push(Word {
                w: word.to_string(),
                t0: round(t, 3),
                t1: round(t + d, 3),
            });
            if is_here {
                let th = t + 0.5 * d;
                last_here = th;
                if let Some(spot) = spots.next() {
                    let pos = match *spot {
                        Spot::Work(x, y) => WORKPIECE.transform_point([x, y, 0.0]),
                        Spot::Bench(x, y) => [x, y, 0.02],
                    };
                    stops.push(Stop {
                        arrive: th - 0.4,
                        leave: th + 0.45,
                        pos,
                    });
                    presses.push((round(th - 0.15, 3), round(th + 0.25, 3)));
                }
            }
            t += d + 0.02 + 0.04 * rng.random::<f64>();
        }
        let text = p.text.clone();
        records.push(Record::Speech(SpeechRecord {
            t: words.first().map_or(t, |w| w.t0),
            text,
            words,
        }));
        t += pause(n);
    }
    let end = t + 1.0;
    stops.push(Stop {
        arrive: end,
        leave: end,
        pos: home,
    });
    let down = [1.0, 0.0, 0.0, 0.0];
    let mut k = 0usize;
    let mut seg = 0usize;
    loop {
        let tk = k as f64 / 60.0;
        if tk > end {
            break;
        }
        while seg + 1 < stops.len() && stops[seg + 1].arrive <= tk {
            seg += 1;
        }
        let a = stops[seg];
        let pos = if tk <= a.leave || seg + 1 >= stops.len() {
            a.pos.map(|v| v + 0.0003 * (rng.random::<f64>() - 0.5))
        } else {
            let b = stops[seg + 1];
            let s = ((tk - a.leave) / (b.arrive - a.leave).max(1e-6)).clamp(0.0, 1.0);
            let lift = 0.04 * (std::f64::consts::PI * s).sin();
            let mut p = [0.0; 3];
            for (i, pi) in p.iter_mut().enumerate() {
                *pi = a.pos[i] + s * (b.pos[i] - a.pos[i]) + 0.0005 * (rng.random::<f64>() - 0.5);
            }
            p[2] += lift;
            p
        };
        let pose = Pose {
            p: pos.map(|v| round(v, 5)),
            q: down,
        };
        records.push(Record::Pose(PoseRecord {
            t: round(tk, 4),
            device: "tool".into(),
            parent: "bench".into(),
            pose,
        }));
        k += 1;
    }
    for (p, r) in presses {
        records.push(Record::Button(ButtonRecord {
            t: p,
            device: "tool".into(),
            pressed: true,
        }));
        records.push(Record::Button(ButtonRecord {
            t: r,
            device: "tool".into(),
            pressed: false,
        }));
    }
    // File order is by time; the sort is stable, so equal times keep their kind order.
    records.sort_by(|a, b| a.t().total_cmp(&b.t()));
    Recording {
        header: Some(Header {
            version: RECORDING_VERSION,
            bench: "bench-a".into(),
            reference_frame: "bench".into(),
        }),
        records,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn showcases_are_deterministic_and_ordered() {
        for n in 1..=4 {
            let a = showcase(n);
            assert_eq!(a, showcase(n));
            assert!(a.records.windows(2).all(|w| w[0].t() <= w[1].t()));
        }
        let d = showcase(4).duration();
        assert!((150.0..=200.0).contains(&d), "showcase 4 lasts {d} s");
    }
}
