//! Placing one action on the two arms' timelines: the earliest departure that clashes
//! with nothing the other arm has committed, the move itself, and sending the other arm
//! home when it is parked in the way.

use super::super::clash::Occupancy;
use super::super::instance::{ArmId, HOME, Instance, StationId};
use super::super::schedule::Segment;
use super::{DecodeError, EPS};

/// One arm's timeline while decoding; its last segment is the open dwell.
pub(in crate::staams) struct ArmState {
    pub(in crate::staams) station: StationId,
    pub(in crate::staams) free: f64,
    pub(in crate::staams) segs: Vec<Segment>,
}

impl ArmState {
    /// At home at time 0.
    pub(in crate::staams) fn home() -> Self {
        ArmState {
            station: HOME,
            free: 0.0,
            segs: vec![Segment {
                occupancy: Occupancy::Dwell(HOME),
                start: 0.0,
                end: f64::INFINITY,
            }],
        }
    }
}

fn occ_clash(inst: &Instance, x: ArmId, a: Occupancy, b: Occupancy) -> bool {
    inst.clashes(x, a, b)
}

#[allow(clippy::too_many_arguments)]
/// Earliest departure `d >= lo` of arm `x` from `p` to `q` (travel `t`), or `None` if blocked.
pub(in crate::staams) fn earliest_departure(
    inst: &Instance,
    x: ArmId,
    other: Option<&ArmState>,
    p: StationId,
    q: StationId,
    t: f64,
    lo: f64,
    want: f64,
) -> Option<f64> {
    let Some(other) = other else {
        return Some(lo.max(want));
    };
    let first = other.segs.partition_point(|s| s.end <= lo);
    let mut dlb = lo;
    let mut forbidden: Vec<(f64, f64)> = Vec::new();
    let (go, stay) = (Occupancy::Travel(p, q), Occupancy::Dwell(q));
    let y_arm = 1 - x;
    for y in &other.segs[first..] {
        // Whole occupancies first; where they clash, the parts that do say when.
        let at_q = occ_clash(inst, x, stay, y.occupancy);
        let on_way = t > 0.0 && occ_clash(inst, x, go, y.occupancy);
        if !(at_q || on_way) {
            continue;
        }
        let theirs = inst.windows(y_arm, y.occupancy, y.start, y.end);
        // One part each: the part's answer is the whole one, known to be a clash.
        let part_clash = |a: Occupancy, k: usize, one: bool, j: usize| {
            (one && theirs.len() == 1) || inst.clashes_part(x, a, k, y.occupancy, j)
        };
        if at_q {
            // dwelling at q from d + t on
            for &(j, _, e) in &theirs {
                if part_clash(stay, 0, true, j) {
                    dlb = dlb.max(e - t);
                }
            }
        }
        if on_way {
            // part k, over [d + a, d + b], must miss part j over [s, e]
            let mine = inst.windows(x, go, 0.0, t);
            for &(k, a, b) in &mine {
                for &(j, s, e) in &theirs {
                    if part_clash(go, k, mine.len() == 1, j) {
                        forbidden.push((s - b, e - a));
                    }
                }
            }
        }
    }
    if !dlb.is_finite() {
        return None;
    }
    let ok = |d: f64| {
        forbidden
            .iter()
            .all(|&(a, b)| !(d > a + EPS && d < b - EPS))
    };
    if want > dlb && ok(want) {
        return Some(want);
    }
    let mut d = dlb;
    loop {
        let mut moved = false;
        for &(a, b) in &forbidden {
            if d > a + EPS && d < b - EPS {
                d = b;
                moved = true;
            }
        }
        if !d.is_finite() {
            return None;
        }
        if !moved {
            return Some(d);
        }
    }
}

/// Moves arm `x` to `q` and does an action of `dur` starting no earlier than `release`.
/// Returns the action's (start, end).
fn place(
    inst: &Instance,
    arms: &mut [ArmState],
    x: ArmId,
    q: StationId,
    dur: f64,
    release: f64,
) -> Option<(f64, f64)> {
    let (p, free) = (arms[x].station, arms[x].free);
    if p == q {
        let s = free.max(release);
        arms[x].free = s + dur;
        return Some((s, s + dur));
    }
    let t = inst.arms[x].travel(p, q);
    let other = if arms.len() == 2 {
        Some(&arms[1 - x])
    } else {
        None
    };
    let d = earliest_departure(inst, x, other, p, q, t, free, release - t)?;
    let me = &mut arms[x];
    if let Some(last) = me.segs.last_mut() {
        last.end = d;
    }
    if t > 0.0 {
        me.segs.push(Segment {
            occupancy: Occupancy::Travel(p, q),
            start: d,
            end: d + t,
        });
    }
    me.segs.push(Segment {
        occupancy: Occupancy::Dwell(q),
        start: d + t,
        end: f64::INFINITY,
    });
    let s = (d + t).max(release);
    me.station = q;
    me.free = s + dur;
    Some((s, s + dur))
}

/// Whether arm `x` can move to `q` now (without sending the other arm home). Only the
/// other arm's open dwell can block a move for good, so the timeline is scanned only when
/// that dwell is in the way.
pub(super) fn can_move(
    inst: &Instance,
    arms: &[ArmState],
    x: ArmId,
    q: StationId,
    release: f64,
) -> bool {
    let (p, free) = (arms[x].station, arms[x].free);
    if p == q || arms.len() < 2 || !parked_in_the_way(inst, arms, 1 - x, x, q) {
        return true;
    }
    let t = inst.arms[x].travel(p, q);
    earliest_departure(inst, x, Some(&arms[1 - x]), p, q, t, free, release - t).is_some()
}

/// Places with one repair: if blocked, send the other arm home first.
pub(in crate::staams) fn place_or_evacuate(
    inst: &Instance,
    arms: &mut [ArmState],
    x: ArmId,
    q: StationId,
    dur: f64,
    release: f64,
) -> Result<(f64, f64), DecodeError> {
    if let Some(r) = place(inst, arms, x, q, dur, release) {
        return Ok(r);
    }
    if arms.len() == 2 && arms[1 - x].station != HOME {
        let y = 1 - x;
        if place(inst, arms, y, HOME, 0.0, 0.0).is_some()
            && let Some(r) = place(inst, arms, x, q, dur, release)
        {
            return Ok(r);
        }
    }
    Err(DecodeError::Blocked(format!(
        "arm `{}` cannot reach station {q} without a clash",
        inst.arms[x].name
    )))
}

/// The timeline state of (up to) two arms to return to: per arm its station, free time,
/// segment count and the end of its last segment.
type Mark = [(StationId, f64, usize, f64); 2];

pub(super) fn snapshot(arms: &[ArmState]) -> Mark {
    let mut m = [(HOME, 0.0, 0, f64::INFINITY); 2];
    for (slot, s) in m.iter_mut().zip(arms) {
        let end = s.segs.last().map_or(f64::INFINITY, |g| g.end);
        *slot = (s.station, s.free, s.segs.len(), end);
    }
    m
}

pub(super) fn restore(arms: &mut [ArmState], mark: &Mark) {
    for (s, &(station, free, len, end)) in arms.iter_mut().zip(mark) {
        s.station = station;
        s.free = free;
        s.segs.truncate(len);
        if let Some(g) = s.segs.last_mut() {
            g.end = end;
        }
    }
}

/// Whether arm `a`'s open dwell (the only segment without an end) clashes with arm `b`'s
/// move to `q`: two oracle queries, a necessary condition for [`can_move`] to fail because
/// of it (a travel may still leave before the dwell starts), checked before the scan.
pub(super) fn parked_in_the_way(
    inst: &Instance,
    arms: &[ArmState],
    a: ArmId,
    b: ArmId,
    q: StationId,
) -> bool {
    let p = arms[b].station;
    if p == q {
        return false;
    }
    let open = Occupancy::Dwell(arms[a].station);
    occ_clash(inst, b, Occupancy::Dwell(q), open)
        || (inst.arms[b].travel(p, q) > 0.0 && occ_clash(inst, b, Occupancy::Travel(p, q), open))
}
