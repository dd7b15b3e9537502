//! Clash-aware constructive plan: list scheduling on the decoder's real timelines. At each
//! step every ready task is tried on every capable arm (nearest free stations), its first
//! move timed against the other arm's committed timeline; urgent `max_gap` successors go
//! first, otherwise the earliest completion wins.

use super::decode::{ArmState, earliest_departure, place_or_evacuate};
use super::greedy::{LocationSet, pick_stations};
use super::instance::{ArmId, Instance, TaskId};
use super::schedule::{Sequences, Stations, Visit};

/// Builds sequences by timed list scheduling (None when some task cannot be placed).
pub fn timed_construct(inst: &Instance) -> Option<Sequences> {
    timed_construct_in(inst, None)
}

/// Timed list scheduling; with `order`, tasks go strictly in that order (each to the arm
/// that finishes it first on the real timelines): the demonstrated-order baseline.
pub fn timed_construct_in(inst: &Instance, order: Option<&[TaskId]>) -> Option<Sequences> {
    let n = inst.tasks.len();
    let na = inst.arms.len();
    let mut arms: Vec<ArmState> = (0..na).map(|_| ArmState::home()).collect();
    let mut done = vec![false; n];
    let mut end = vec![0.0f64; n];
    let mut used = LocationSet::default();
    let mut seqs = Sequences::empty(na);
    for step in 0..n {
        let forced = order.and_then(|o| o.get(step).copied());
        let mut best: Option<(f64, TaskId, ArmId, Stations, f64)> = None;
        let mut urgent: Option<(f64, TaskId)> = None;
        for t in (0..n).filter(|&t| !done[t] && inst.preds(t).iter().all(|&p| done[p])) {
            for p in &inst.precedences {
                if let Some(g) = p.max_gap
                    && p.then.contains(&t)
                    && p.first.iter().all(|&f| done[f])
                {
                    let d = p.first.iter().map(|&f| end[f]).fold(0.0, f64::max) + g;
                    if urgent.is_none_or(|u| d < u.0) {
                        urgent = Some((d, t));
                    }
                }
            }
        }
        for t in (0..n).filter(|&t| !done[t] && inst.preds(t).iter().all(|&p| done[p])) {
            if forced.is_some_and(|f| f != t)
                || (forced.is_none() && urgent.is_some_and(|u| u.1 != t))
            {
                continue;
            }
            let release = inst.preds(t).iter().map(|&p| end[p]).fold(0.0, f64::max);
            for a in 0..na {
                if !inst.can_do(t, a) {
                    continue;
                }
                let Some((stations, proc)) = pick_stations(inst, t, a, arms[a].station, &used)
                else {
                    continue;
                };
                let (p, q) = (arms[a].station, stations[0]);
                let tt = inst.arms[a].travel(p, q);
                let other = if na == 2 { Some(&arms[1 - a]) } else { None };
                let start = if p == q {
                    arms[a].free.max(release)
                } else {
                    match earliest_departure(inst, a, other, p, q, tt, arms[a].free, release - tt) {
                        Some(d) => (d + tt).max(release),
                        None => f64::INFINITY,
                    }
                };
                let finish = start + proc - tt;
                if best.as_ref().is_none_or(|b| finish < b.0) {
                    best = Some((finish, t, a, stations, release));
                }
            }
        }
        let (finish, t, a, stations, release) = best?;
        let _ = finish;
        let mut rel = release;
        for (k, &q) in stations.iter().enumerate() {
            let (_, e) = place_or_evacuate(inst, &mut arms, a, q, inst.duration(t, k), rel).ok()?;
            rel = e;
            if let Some(l) = inst.location_of(a, q)
                && inst.locations[l].storage.is_some()
            {
                used.insert(l);
            }
        }
        done[t] = true;
        end[t] = rel;
        seqs.arms[a].push(Visit { task: t, stations });
    }
    Some(seqs)
}
