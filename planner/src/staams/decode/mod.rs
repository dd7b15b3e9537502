//! The timing engine: decisions ([`Sequences`]) → a clash-free timed [`Schedule`].
//!
//! Tasks are placed chronologically (the ready task with the earliest estimated start goes
//! next). Each arm's timeline ends in an *open* dwell at its current station (until further
//! notice); a new segment must not clash with anything the other arm has committed,
//! including its open dwell, so both arms' timelines stay clash-free as they grow. The arm
//! departs just in time (it waits at the station it is at, never at the next one) unless a
//! clash forbids it. When the other arm's open dwell blocks a move for good, the other arm is
//! first sent home. A `max_gap` missed by the earliest timing is repaired by delaying the
//! last-ending task of `first`; what cannot be repaired is returned as `violation`.

use super::clash::Occupancy;
use super::floor::{FLOOR_SLACK, Floor};
use super::instance::{ArmId, HOME, Instance, TaskId, UNUSABLE_TRAVEL};
use super::schedule::{Entry, Schedule, Sequences, Visit};
use super::trace::Trace;

mod place;

pub(in crate::staams) use place::{ArmState, earliest_departure, place_or_evacuate};
use place::{can_move, parked_in_the_way, restore, snapshot};

const EPS: f64 = 1e-9;

/// Why decisions could not be timed.
#[derive(Debug, Clone, PartialEq)]
pub enum DecodeError {
    /// The arm sequences contradict the precedences (each arm waits for the other).
    Deadlock,
    /// A move stays blocked by the other arm even after sending it home.
    Blocked(String),
    /// The schedule got longer than the caller's limit (search pruning).
    OverLimit,
}

/// A decoded schedule and its total `max_gap` excess (0 when feasible).
#[derive(Debug, Clone)]
pub struct Evaluation {
    /// The schedule.
    pub schedule: Schedule,
    /// Sum over `max_gap` constraints of the seconds by which they are missed.
    pub violation: f64,
    /// Travels used whose time is at least [`UNUSABLE_TRAVEL`] (paths that cannot be
    /// time-scaled): a schedule with any is not feasible.
    pub unusable_travels: usize,
}

impl Evaluation {
    /// Search cost: makespan plus a heavy penalty per second of missed `max_gap`.
    pub fn cost(&self) -> f64 {
        self.schedule.makespan + 1000.0 * self.violation
    }
    /// True when every constraint holds.
    pub fn feasible(&self) -> bool {
        self.violation <= 1e-6 && self.unusable_travels == 0
    }
    /// The makespan where the plan is feasible, else infinite: what a search prunes at.
    pub fn feasible_makespan(&self) -> f64 {
        if self.feasible() {
            self.schedule.makespan
        } else {
            f64::INFINITY
        }
    }
}

/// Arm `a`'s next visit and its release, when all its predecessors are done.
fn ready<'s>(
    inst: &Instance,
    seqs: &'s Sequences,
    ptr: &[usize],
    done: &[bool],
    end: &[f64],
    release: &[f64],
    a: ArmId,
) -> Option<(&'s Visit, f64)> {
    let v = seqs.arms.get(a)?.get(ptr[a])?;
    let preds = inst.preds(v.task);
    if !preds.iter().all(|&p| done[p]) {
        return None;
    }
    let r = preds
        .iter()
        .map(|&p| end[p])
        .fold(release.get(v.task).copied().unwrap_or(0.0), f64::max);
    Some((v, r))
}

/// Places every action of visit `v` on arm `a`, the first no earlier than `release`.
fn place_visit(
    inst: &Instance,
    arms: &mut [ArmState],
    a: ArmId,
    v: &Visit,
    release: f64,
) -> Result<Vec<Entry>, DecodeError> {
    let mut out = Vec::with_capacity(v.stations.len());
    let mut rel = release;
    for (k, &q) in v.stations.iter().enumerate() {
        let dur = inst.duration(v.task, k);
        let (s, e) = place_or_evacuate(inst, arms, a, q, dur, rel)?;
        out.push(Entry {
            task: v.task,
            action: k,
            arm: a,
            station: q,
            location: inst.location_of(a, q).unwrap_or(usize::MAX),
            start: s,
            end: e,
        });
        rel = e;
    }
    Ok(out)
}

/// The decoder's state between steps.
pub(super) struct Timing {
    pub(super) arms: Vec<ArmState>,
    pub(super) done: Vec<bool>,
    pub(super) end: Vec<f64>,
    pub(super) ptr: Vec<usize>,
    /// Entries in placement order.
    pub(super) entries: Vec<Entry>,
    /// The latest task end so far.
    pub(super) max_rel: f64,
}

impl Timing {
    /// Before the first step: every arm at home at time 0.
    fn start(n_arms: usize, n: usize) -> Self {
        Timing {
            arms: (0..n_arms).map(|_| ArmState::home()).collect(),
            done: vec![false; n],
            end: vec![0.0; n],
            ptr: vec![0; n_arms],
            entries: Vec::new(),
            max_rel: 0.0,
        }
    }
}

/// Times `seqs` with extra per-task release times (earliest starts), recorded; with
/// `base` (decisions and the trace of their decode), it resumes at the first step that can
/// differ from that decode, with the same result.
pub(super) fn decode_traced(
    inst: &Instance,
    seqs: &Sequences,
    release: &[f64],
    limit: f64,
    base: Option<(&Sequences, &Trace)>,
    floor: Option<&Floor>,
) -> Result<(Schedule, Trace), DecodeError> {
    let n_arms = inst.arms.len();
    let n = inst.tasks.len();
    let resumed = base.and_then(|(b, tr)| tr.resume(inst, b, seqs, release));
    let (mut tm, mut trace) =
        resumed.unwrap_or_else(|| (Timing::start(n_arms, n), Trace::new(release)));
    // The skipped steps' limit checks.
    if tm.max_rel > limit {
        return Err(DecodeError::OverLimit);
    }
    // An arm that can no longer be home by the limit: its free time plus the least time of
    // what is left of its sequence.
    let past = |tm: &Timing, a: ArmId| {
        floor.is_some_and(|f| f.rest(a, tm.ptr[a]) + tm.arms[a].free > limit + FLOOR_SLACK)
    };
    if (0..n_arms).any(|a| past(&tm, a)) {
        return Err(DecodeError::OverLimit);
    }
    loop {
        trace.record(&tm);
        let Timing {
            arms,
            done,
            end,
            ptr,
            ..
        } = &mut tm;
        // Ready next visits; those whose first move is possible now go first.
        let mut best: Option<(bool, f64, ArmId, f64)> = None;
        let mut remaining = false;
        for a in 0..n_arms {
            if seqs.arms.get(a).and_then(|s| s.get(ptr[a])).is_none() {
                continue;
            }
            remaining = true;
            let Some((v, r)) = ready(inst, seqs, ptr, done, end, release, a) else {
                continue;
            };
            let s0 = v.stations.first().copied().unwrap_or(HOME);
            let est = (arms[a].free + inst.arms[a].travel(arms[a].station, s0)).max(r);
            let possible = can_move(inst, arms, a, s0, r);
            let better = match best {
                None => true,
                Some((bp, be, _, _)) => (possible && !bp) || (possible == bp && est < be - EPS),
            };
            if better {
                best = Some((possible, est, a, r));
            }
        }
        let Some((_, _, mut a, mut r)) = best else {
            if remaining {
                return Err(DecodeError::Deadlock);
            }
            break;
        };
        // Placing arm `a`'s visit first may park it where the other arm's ready visit can
        // no longer start (its open dwell blocks the other's move); then the other arm goes
        // first if that leaves `a`'s move possible.
        let mark = snapshot(arms);
        let mut placed = place_visit(inst, arms, a, &seqs.arms[a][ptr[a]], r)?;
        if n_arms == 2 {
            let b = 1 - a;
            if let Some((vb, rb)) = ready(inst, seqs, ptr, done, end, release, b) {
                let sb = vb.stations.first().copied().unwrap_or(HOME);
                if parked_in_the_way(inst, arms, a, b, sb) && !can_move(inst, arms, b, sb, rb) {
                    let va = &seqs.arms[a][ptr[a]];
                    let sa = va.stations.first().copied().unwrap_or(HOME);
                    restore(arms, &mark);
                    let swapped = match place_visit(inst, arms, b, vb, rb) {
                        Ok(e) if can_move(inst, arms, a, sa, r) => Some(e),
                        _ => None,
                    };
                    match swapped {
                        Some(e) => {
                            placed = e;
                            a = b;
                            r = rb;
                        }
                        None => {
                            restore(arms, &mark);
                            placed = place_visit(inst, arms, a, va, r)?;
                        }
                    }
                }
            }
        }
        let v = &seqs.arms[a][ptr[a]];
        let rel = placed.last().map_or(r, |e| e.end);
        tm.entries.extend(placed);
        tm.done[v.task] = true;
        tm.end[v.task] = rel;
        tm.ptr[a] += 1;
        tm.max_rel = tm.max_rel.max(rel);
        if rel > limit || past(&tm, a) {
            return Err(DecodeError::OverLimit);
        }
    }
    let Timing {
        mut arms, entries, ..
    } = tm;
    trace.finish(&arms, &entries);
    let mut order: Vec<ArmId> = (0..n_arms).collect();
    order.sort_by(|&a, &b| arms[a].free.total_cmp(&arms[b].free));
    for a in order {
        if arms[a].station != HOME {
            place_or_evacuate(inst, &mut arms, a, HOME, 0.0, 0.0)?;
        }
    }
    let makespan = arms
        .iter()
        .map(|s| s.segs.last().map_or(0.0, |l| l.start))
        .fold(0.0, f64::max);
    let timelines = arms
        .into_iter()
        .map(|mut s| {
            if let Some(l) = s.segs.last_mut() {
                l.end = makespan;
            }
            s.segs
                .retain(|g| g.end > g.start || matches!(g.occupancy, Occupancy::Dwell(_)));
            s.segs
        })
        .collect();
    let entries = super::schedule::by_start(entries, n_arms);
    let sched = Schedule {
        makespan,
        entries,
        timelines,
        sequences: seqs.clone(),
    };
    Ok((sched, trace))
}

/// Latest end of `first` and earliest start of `then` in a schedule.
pub fn gap_of(starts: &[f64], ends: &[f64], first: &[TaskId], then: &[TaskId]) -> (f64, f64) {
    let fe = first
        .iter()
        .map(|&t| ends[t])
        .fold(f64::NEG_INFINITY, f64::max);
    let ts = then
        .iter()
        .map(|&t| starts[t])
        .fold(f64::INFINITY, f64::min);
    (fe, ts)
}

/// Decodes `seqs`, repairing missed `max_gap`s by delaying tasks (a few rounds).
pub fn evaluate(inst: &Instance, seqs: &Sequences) -> Result<Evaluation, DecodeError> {
    evaluate_within(inst, seqs, f64::INFINITY)
}

/// [`evaluate`], giving up with [`DecodeError::OverLimit`] once any task ends after `limit`
/// (repairs only delay tasks, so such a plan cannot come back under the limit).
pub fn evaluate_within(
    inst: &Instance,
    seqs: &Sequences,
    limit: f64,
) -> Result<Evaluation, DecodeError> {
    evaluate_traced(inst, seqs, limit, None).map(|(ev, _)| ev)
}

/// [`evaluate_within`], also returning the trace of the first decode (without repairs);
/// with `base` (decisions and such a trace of theirs) the first decode resumes from it, and
/// its trace then needs [`Trace::rebase`] on `base`'s before another decode can resume from
/// it. Each repair round resumes from the round before.
pub(super) fn evaluate_traced(
    inst: &Instance,
    seqs: &Sequences,
    limit: f64,
    base: Option<(&Sequences, &Trace)>,
) -> Result<(Evaluation, Trace), DecodeError> {
    evaluate_floored(inst, seqs, limit, base, None)
}

/// [`evaluate_traced`], giving up as soon as an arm's free time plus the least time of the
/// rest of its sequence (`floor`, of `seqs`) passes `limit`: the same answer as without it
/// (such a plan ends over the limit), found before the rest is timed.
pub(super) fn evaluate_floored(
    inst: &Instance,
    seqs: &Sequences,
    limit: f64,
    base: Option<(&Sequences, &Trace)>,
    floor: Option<&Floor>,
) -> Result<(Evaluation, Trace), DecodeError> {
    let n = inst.tasks.len();
    let mut release = vec![0.0; n];
    let mut last = None;
    let mut first: Option<Trace> = None;
    let mut prev: Option<Trace> = None;
    for _round in 0..6 {
        // A repair round resumes from the round before, which must be whole for it.
        if let (Some(f), Some((_, b))) = (first.as_mut(), base) {
            f.rebase(b);
        }
        let from = match (&prev, &first) {
            (Some(p), _) => Some((seqs, p)),
            (None, Some(f)) => Some((seqs, f)),
            (None, None) => base,
        };
        let (sched, mut trace) = decode_traced(inst, seqs, &release, limit, from, floor)?;
        if let Some((_, f)) = from {
            if first.is_some() {
                trace.rebase(f);
            }
        }
        if first.is_none() {
            first = Some(trace);
        } else {
            prev = Some(trace);
        }
        let mut starts = vec![f64::INFINITY; n];
        let mut ends = vec![f64::NEG_INFINITY; n];
        for e in &sched.entries {
            starts[e.task] = starts[e.task].min(e.start);
            ends[e.task] = ends[e.task].max(e.end);
        }
        let mut violation = 0.0;
        for p in &inst.precedences {
            let Some(g) = p.max_gap else { continue };
            let (fe, ts) = gap_of(&starts, &ends, &p.first, &p.then);
            let v = ts - fe - g;
            if v > 1e-9 {
                violation += v;
                if let Some(&i) = p
                    .first
                    .iter()
                    .max_by(|&&a, &&b| ends[a].total_cmp(&ends[b]))
                {
                    release[i] = release[i].max(starts[i] + v);
                }
            }
        }
        let done = violation <= 1e-9;
        let unusable_travels = unusable_travels(inst, &sched);
        last = Some(Evaluation {
            schedule: sched,
            violation,
            unusable_travels,
        });
        if done {
            break;
        }
    }
    match (last, first) {
        (Some(ev), Some(tr)) => Ok((ev, tr)),
        _ => Err(DecodeError::Deadlock),
    }
}

/// Travels of `sched` whose time is at least [`UNUSABLE_TRAVEL`].
fn unusable_travels(inst: &Instance, sched: &Schedule) -> usize {
    sched
        .timelines
        .iter()
        .enumerate()
        .flat_map(|(a, tl)| tl.iter().map(move |seg| (a, seg)))
        .filter(|(a, seg)| match seg.occupancy {
            Occupancy::Travel(f, t) => inst.arms[*a].travel(f, t) >= UNUSABLE_TRAVEL,
            Occupancy::Dwell(_) => false,
        })
        .count()
}
