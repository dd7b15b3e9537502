//! Plans from the leaf bound: where the bound's best timing of fixed sequences takes every
//! hop on its direct travel, that timing is a schedule in its own right. The branch and
//! bound turns it into one and keeps it if the independent validator accepts it, so a leaf
//! whose decoder timing was slower than its bound is often solved exactly (the bound and
//! the plan meet), instead of leaving the bound's value as a gap.

use super::clash::Occupancy;
use super::instance::{HOME, Instance, StationId, TaskId, UNUSABLE_TRAVEL};
use super::schedule::{Entry, Schedule, Segment, Sequences};
use super::validate::validate;

const EPS: f64 = 1e-9;

/// One step of an arm's timeline in the leaf bound's time points.
#[derive(Debug, Clone, Copy)]
pub(super) enum Step {
    /// Leave `from` at time point `dep` on the direct travel to `to`.
    Hop {
        from: StationId,
        to: StationId,
        dep: usize,
    },
    /// Action `k` of `task` at `station`, starting at time point `start`.
    Act {
        task: TaskId,
        k: usize,
        station: StationId,
        start: usize,
    },
}

/// The schedule of `seqs` whose departures and action starts are the time points `es`:
/// every hop on its direct travel, the arm dwelling at its station between travels.
/// `None` unless every travel fits before what follows it and [`validate`] accepts the
/// whole (actions, durations, precedences, `max_gap`s, clashes).
pub(super) fn realize(
    inst: &Instance,
    seqs: &Sequences,
    steps: &[Vec<Step>],
    es: &[f64],
) -> Option<Schedule> {
    let mut entries = Vec::new();
    let mut timelines: Vec<Vec<Segment>> = Vec::with_capacity(inst.arms.len());
    let mut home_at = vec![0.0f64; inst.arms.len()];
    for (a, arm_steps) in steps.iter().enumerate().take(inst.arms.len()) {
        let mut segs = Vec::new();
        let (mut at, mut since) = (HOME, 0.0f64);
        let mut busy_until = 0.0f64;
        for step in arm_steps {
            match *step {
                Step::Hop { from, to, dep } => {
                    let d = *es.get(dep)?;
                    let t = inst.arms[a].travel(from, to);
                    if from != at || d < busy_until - EPS || t >= UNUSABLE_TRAVEL || !t.is_finite()
                    {
                        return None;
                    }
                    let d = d.max(busy_until);
                    segs.push(dwell(at, since, d));
                    segs.push(Segment {
                        occupancy: Occupancy::Travel(from, to),
                        start: d,
                        end: d + t,
                    });
                    (at, since, busy_until) = (to, d + t, d + t);
                }
                Step::Act {
                    task,
                    k,
                    station,
                    start,
                } => {
                    let s = *es.get(start)?;
                    if station != at || s < busy_until - EPS {
                        return None;
                    }
                    let s = s.max(busy_until);
                    let e = s + inst.duration(task, k);
                    entries.push(Entry {
                        task,
                        action: k,
                        arm: a,
                        station,
                        location: inst.location_of(a, station)?,
                        start: s,
                        end: e,
                    });
                    busy_until = e;
                }
            }
        }
        if at != HOME {
            return None;
        }
        home_at[a] = since;
        timelines.push(segs);
    }
    let makespan = home_at.iter().copied().fold(0.0, f64::max);
    for (a, segs) in timelines.iter_mut().enumerate() {
        segs.push(dwell(HOME, home_at[a], makespan));
    }
    entries.sort_by(|x, y| x.start.total_cmp(&y.start).then(x.arm.cmp(&y.arm)));
    let schedule = Schedule {
        makespan,
        entries,
        timelines,
        sequences: seqs.clone(),
    };
    validate(inst, &schedule).ok()?;
    Some(schedule)
}

fn dwell(at: StationId, start: f64, end: f64) -> Segment {
    Segment {
        occupancy: Occupancy::Dwell(at),
        start,
        end,
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use std::sync::Arc;

    use super::*;
    use crate::staams::clash::ClashOracle;
    use crate::staams::schedule::{Stations, Visit};
    use crate::staams::{ActionSpec, InstanceBuilder};

    /// The arms clash when both are at station 1 (glue point `loc_1`).
    struct BothAtOne;

    impl ClashOracle for BothAtOne {
        fn clash(&self, a: Occupancy, b: Occupancy) -> bool {
            a == Occupancy::Dwell(1) && b == Occupancy::Dwell(1)
        }
    }

    /// Each arm glues `loc_1` for 2 s (tasks `o1` on the left, `o2` on the right), travels
    /// 1 s.
    fn case() -> (Instance, Sequences, Vec<Vec<Step>>) {
        let mut b = InstanceBuilder::new();
        let arms = [b.arm("left"), b.arm("right")];
        let l = b.location("loc_1", None);
        for a in arms {
            b.station(a, l);
        }
        for name in ["o1", "o2"] {
            b.task(name, vec![], vec![ActionSpec::new("glue", None, vec![l])]);
        }
        let inst = b.build(|_, _, _| 1.0, Arc::new(BothAtOne)).unwrap();
        let mut seqs = Sequences::default();
        let mut steps = Vec::new();
        for (a, task) in [(0, 0), (1, 1)] {
            seqs.arms.push(vec![Visit {
                task,
                stations: Stations::from_slice(&[1]),
            }]);
            // time points of arm a: 3a departure, 3a + 1 glue start, 3a + 2 departure home
            steps.push(vec![
                Step::Hop {
                    from: HOME,
                    to: 1,
                    dep: 3 * a,
                },
                Step::Act {
                    task,
                    k: 0,
                    station: 1,
                    start: 3 * a + 1,
                },
                Step::Hop {
                    from: 1,
                    to: HOME,
                    dep: 3 * a + 2,
                },
            ]);
        }
        (inst, seqs, steps)
    }

    #[test]
    fn a_timing_that_keeps_the_arms_apart_is_a_validated_plan() {
        let (inst, seqs, steps) = case();
        // left: out 0–1, glue 1–3, home 3–4; right leaves as the left one is home again
        let es = [0.0, 1.0, 3.0, 3.0, 4.0, 6.0];
        let p = realize(&inst, &seqs, &steps, &es).unwrap();
        assert!((p.makespan - 7.0).abs() < 1e-9, "{}", p.makespan);
        assert_eq!(p.entries.len(), 2);
        assert_eq!(p.timelines[1][0].occupancy, Occupancy::Dwell(HOME));
        assert!((p.timelines[1][0].end - 3.0).abs() < 1e-9);
    }

    #[test]
    fn timings_that_are_not_plans_are_refused() {
        let (inst, seqs, steps) = case();
        // both at station 1 at once: the validator refuses the clash
        assert!(realize(&inst, &seqs, &steps, &[0.0, 1.0, 3.0, 0.0, 1.0, 3.0]).is_none());
        // the glue starts before the arm has arrived
        assert!(realize(&inst, &seqs, &steps, &[0.0, 0.5, 3.0, 3.0, 4.0, 6.0]).is_none());
        // the arm leaves before its glue is done
        assert!(realize(&inst, &seqs, &steps, &[0.0, 1.0, 2.5, 3.0, 4.0, 6.0]).is_none());
        // a time point that does not exist
        assert!(realize(&inst, &seqs, &steps, &[0.0, 1.0]).is_none());
    }
}
