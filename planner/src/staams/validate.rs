//! The independent schedule validator: it re-checks a [`Schedule`] against the instance
//! from scratch (it shares no code with the decoder) and names every rule broken.

use super::clash::Occupancy;
use super::error::StaamsError;
use super::instance::{HOME, Instance};
use super::schedule::{Schedule, Segment};

const TOL: f64 = 1e-6;

/// Checks every rule: each action once, on an allowed arm at one of its locations, for at
/// least its minimum and at most its maximum duration; an OVC's actions in order on one arm
/// with nothing in between; storage slots used once; every precedence and `max_gap`; each
/// arm's timeline contiguous from home at 0 to home at the makespan, travels no faster than
/// the travel time, every action inside a dwell at its station; no two overlapping
/// occupancies of the two arms that clash.
pub fn validate(inst: &Instance, s: &Schedule) -> Result<(), StaamsError> {
    let mut errs: Vec<String> = Vec::new();
    let n = inst.tasks.len();
    let mut start = vec![f64::INFINITY; n];
    let mut end = vec![f64::NEG_INFINITY; n];
    // Actions.
    for (t, task) in inst.tasks.iter().enumerate() {
        let es: Vec<_> = s.entries.iter().filter(|e| e.task == t).collect();
        if es.len() != task.actions.len() {
            errs.push(format!(
                "OVC `{}` has {} scheduled actions, expected {}",
                task.name,
                es.len(),
                task.actions.len()
            ));
            continue;
        }
        let mut es = es;
        es.sort_by_key(|e| e.action);
        for (k, e) in es.iter().enumerate() {
            let act = &task.actions[k];
            if e.action != k {
                errs.push(format!(
                    "OVC `{}`: action {k} missing or repeated",
                    task.name
                ));
            }
            if e.arm != es[0].arm {
                errs.push(format!("OVC `{}`: actions on different arms", task.name));
            }
            if !task.arms.contains(&e.arm) {
                errs.push(format!(
                    "OVC `{}` on arm `{}`, which it does not allow",
                    task.name, inst.arms[e.arm].name
                ));
            }
            let loc = inst.location_of(e.arm, e.station);
            if loc != Some(e.location) || !act.locations.contains(&e.location) {
                errs.push(format!(
                    "OVC `{}` action {k}: station {} of arm `{}` is not at one of its locations",
                    task.name, e.station, inst.arms[e.arm].name
                ));
            }
            let d = e.end - e.start;
            if d < act.duration[0] - TOL || d > act.duration[1] + TOL {
                errs.push(format!(
                    "OVC `{}` action {k}: lasts {d:.3} s, outside [{}, {}]",
                    task.name, act.duration[0], act.duration[1]
                ));
            }
            if k > 0 && e.start < es[k - 1].end - TOL {
                errs.push(format!(
                    "OVC `{}`: action {k} starts before action {} ends",
                    task.name,
                    k - 1
                ));
            }
        }
        start[t] = es[0].start;
        end[t] = es[es.len() - 1].end;
        let arm = es[0].arm;
        if let Some(o) = s.entries.iter().find(|o| {
            o.task != t && o.arm == arm && o.start < end[t] - TOL && o.end > start[t] + TOL
        }) {
            errs.push(format!(
                "OVC `{}` is interrupted by OVC `{}` on arm `{}`",
                task.name, inst.tasks[o.task].name, inst.arms[arm].name
            ));
        }
    }
    // Storage slots.
    for (l, loc) in inst.locations.iter().enumerate() {
        if let Some(st) = &loc.storage {
            let uses = s.entries.iter().filter(|e| e.location == l).count();
            if uses > 1 {
                errs.push(format!(
                    "storage `{st}` slot `{}` used {uses} times",
                    loc.name
                ));
            }
        }
    }
    // Precedences.
    for p in &inst.precedences {
        let fe = p
            .first
            .iter()
            .map(|&t| end[t])
            .fold(f64::NEG_INFINITY, f64::max);
        let ts = p
            .then
            .iter()
            .map(|&t| start[t])
            .fold(f64::INFINITY, f64::min);
        if ts < fe - TOL {
            errs.push(format!(
                "constraint `{}`: `then` starts at {ts:.3} before `first` ends at {fe:.3}",
                p.label
            ));
        }
        if let Some(g) = p.max_gap
            && ts - fe > g + TOL
        {
            errs.push(format!(
                "constraint `{}`: gap {:.3} s exceeds max_gap {g} s",
                p.label,
                ts - fe
            ));
        }
    }
    // Timelines.
    if s.timelines.len() != inst.arms.len() {
        errs.push(format!(
            "{} timelines for {} arms",
            s.timelines.len(),
            inst.arms.len()
        ));
    }
    let mut horizon: f64 = 0.0;
    for (a, tl) in s.timelines.iter().enumerate() {
        let name = &inst.arms.get(a).map_or("?", |x| x.name.as_str());
        let (Some(first), Some(last)) = (tl.first(), tl.last()) else {
            errs.push(format!("arm `{name}` has an empty timeline"));
            continue;
        };
        if first.start.abs() > TOL {
            errs.push(format!("arm `{name}` does not start at home at 0"));
        }
        if last.occupancy != Occupancy::Dwell(HOME) || (last.end - s.makespan).abs() > TOL {
            errs.push(format!("arm `{name}` is not home at the makespan"));
        }
        horizon = horizon.max(last.end);
        let mut at = HOME;
        for (i, g) in tl.iter().enumerate() {
            if g.end < g.start - TOL {
                errs.push(format!("arm `{name}`: segment {i} ends before it starts"));
            }
            if i > 0 && (g.start - tl[i - 1].end).abs() > TOL {
                errs.push(format!("arm `{name}`: gap or overlap before segment {i}"));
            }
            match g.occupancy {
                Occupancy::Travel(p, q) => {
                    if p != at {
                        errs.push(format!(
                            "arm `{name}`: travels from station {p} while at {at}"
                        ));
                    }
                    let need = inst.arms[a].travel(p, q);
                    if g.end - g.start < need - TOL {
                        errs.push(format!(
                            "arm `{name}`: travel {p}->{q} takes {:.3} s, needs {need:.3} s",
                            g.end - g.start
                        ));
                    }
                    at = q;
                }
                Occupancy::Dwell(q) => {
                    if q != at && inst.arms[a].travel(at, q) > TOL {
                        errs.push(format!("arm `{name}`: jumps from station {at} to {q}"));
                    }
                    at = q;
                }
            }
        }
    }
    if (horizon - s.makespan).abs() > TOL {
        errs.push(format!(
            "makespan {} differs from the timelines' end {horizon}",
            s.makespan
        ));
    }
    for e in &s.entries {
        let inside = s.timelines.get(e.arm).is_some_and(|tl| {
            tl.iter().any(|g| {
                g.occupancy == Occupancy::Dwell(e.station)
                    && g.start <= e.start + TOL
                    && g.end >= e.end - TOL
            })
        });
        if !inside {
            errs.push(format!(
                "OVC `{}` action {}: arm `{}` is not dwelling at station {} throughout",
                inst.tasks[e.task].name, e.action, inst.arms[e.arm].name, e.station
            ));
        }
    }
    // Clashes.
    if s.timelines.len() == 2 && inst.arms.len() == 2 {
        let (t0, t1) = (&s.timelines[0], &s.timelines[1]);
        let mut j0 = 0;
        for g in t0 {
            while j0 < t1.len() && t1[j0].end <= g.start + TOL {
                j0 += 1;
            }
            let mut j = j0;
            while j < t1.len() && t1[j].start < g.end - TOL {
                let h = &t1[j];
                let overlap = g.end.min(h.end) - g.start.max(h.start);
                if overlap > TOL && clash_in_parts(inst, g, h) {
                    errs.push(format!(
                        "arms clash during [{:.3}, {:.3}]: {:?} vs {:?}",
                        g.start.max(h.start),
                        g.end.min(h.end),
                        g.occupancy,
                        h.occupancy
                    ));
                }
                j += 1;
            }
        }
    }
    if errs.is_empty() {
        Ok(())
    } else {
        Err(StaamsError::Invalid(errs.join("; ")))
    }
}

/// Whether arm 0's segment `g` and arm 1's `h` clash while both are there: some part of
/// one clashes with a part of the other that overlaps it in time ([`Instance::windows`]).
fn clash_in_parts(inst: &Instance, g: &Segment, h: &Segment) -> bool {
    if !inst.clashes(0, g.occupancy, h.occupancy) {
        return false;
    }
    let theirs = inst.windows(1, h.occupancy, h.start, h.end);
    inst.windows(0, g.occupancy, g.start, g.end)
        .iter()
        .any(|&(k, s0, e0)| {
            theirs.iter().any(|&(j, s1, e1)| {
                e0.min(e1) - s0.max(s1) > TOL
                    && inst.clashes_part(0, g.occupancy, k, h.occupancy, j)
            })
        })
}
