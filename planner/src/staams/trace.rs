//! Recorded decodes: the decoder's state before each of its chronological steps, so that
//! decoding nearly the same decisions (a local-search neighbour, or the same decisions
//! with a few tasks released later) resumes at the first step that can differ instead of
//! starting over.
//!
//! A step of the decoder reads only its state and, per arm, the visit at the arm's pointer
//! with that task's release. So two decodes agree on every step before the first one at
//! which some arm points at a visit that differs between them (or whose release does). At
//! step boundaries every arm's timeline ends in its open dwell and its earlier segments
//! are final, so a step's state is a prefix of the recorded timelines and entries.

use super::decode::{ArmState, Timing};
use super::instance::{HOME, Instance, StationId};
use super::schedule::{Entry, Segment, Sequences};

/// The decoder's state before one step (per arm of up to two).
#[derive(Debug, Clone, Copy)]
struct Step {
    ptr: [usize; 2],
    station: [StationId; 2],
    free: [f64; 2],
    segs: [usize; 2],
    entries: usize,
    /// The latest task end before this step (what the decode's limit was checked on).
    max_rel: f64,
}

/// One decode, recorded: its release times, its raw timelines and entries (in placement
/// order, before the closing moves home) and its state before every step and at the end.
#[derive(Debug, Clone, Default)]
pub struct Trace {
    release: Vec<f64>,
    segs: Vec<Vec<Segment>>,
    entries: Vec<Entry>,
    steps: Vec<Step>,
    /// Leading steps not kept here: those of the trace this decode resumed from (most
    /// neighbours are dropped, so their shared steps are copied only by [`Trace::rebase`]).
    skipped: usize,
}

impl Trace {
    /// An empty trace of a decode with `release`.
    pub(super) fn new(release: &[f64]) -> Self {
        Trace {
            release: release.to_vec(),
            ..Trace::default()
        }
    }

    /// Records the state before the next step (or at the end).
    pub(super) fn record(&mut self, t: &Timing) {
        let mut step = Step {
            ptr: [0; 2],
            station: [HOME; 2],
            free: [0.0; 2],
            segs: [0; 2],
            entries: t.entries.len(),
            max_rel: t.max_rel,
        };
        for (a, arm) in t.arms.iter().enumerate().take(2) {
            step.ptr[a] = t.ptr[a];
            step.station[a] = arm.station;
            step.free[a] = arm.free;
            step.segs[a] = arm.segs.len();
        }
        self.steps.push(step);
    }

    /// Keeps the finished decode's raw timelines and entries.
    pub(super) fn finish(&mut self, arms: &[ArmState], entries: &[Entry]) {
        self.segs = arms.iter().map(|a| a.segs.clone()).collect();
        self.entries = entries.to_vec();
    }

    /// The first recorded step a decode of `seqs` with `release` can take differently
    /// from this trace's decode of `base`, and this trace's steps before it (the new
    /// decode's first steps). `None` when the trace does not fit the instance.
    fn first_change(&self, base: &Sequences, seqs: &Sequences, release: &[f64]) -> Option<usize> {
        if self.steps.is_empty()
            || self.skipped > 0
            || base.arms.len() != seqs.arms.len()
            || seqs.arms.len() > 2
            || self.segs.len() != seqs.arms.len()
            || self.release.len() != release.len()
        {
            return None;
        }
        // Per arm, the first position whose visit or release differs.
        let mut diff = [usize::MAX; 2];
        for (a, (old, new)) in base.arms.iter().zip(&seqs.arms).enumerate() {
            diff[a] = old
                .iter()
                .zip(new)
                .position(|(v, w)| v != w || self.release.get(v.task) != release.get(v.task))
                .unwrap_or(old.len().min(new.len()));
        }
        let k = self
            .steps
            .partition_point(|s| (0..seqs.arms.len()).all(|a| s.ptr[a] < diff[a]));
        Some(k.min(self.steps.len() - 1))
    }

    /// The decoder's state before the first step a decode of `seqs` with `release` can
    /// take differently from this trace's decode of `base`, and the trace of that decode
    /// so far; `None` when nothing can be reused.
    pub(super) fn resume(
        &self,
        inst: &Instance,
        base: &Sequences,
        seqs: &Sequences,
        release: &[f64],
    ) -> Option<(Timing, Trace)> {
        let k = self.first_change(base, seqs, release)?;
        if k == 0 {
            return None;
        }
        let step = self.steps[k];
        let n_arms = seqs.arms.len();
        // Room for as many as the recorded decode had (a neighbour's decode ends about as
        // long), so that growing them does not copy them again.
        let arms = (0..n_arms)
            .map(|a| {
                let mut segs = Vec::with_capacity(self.segs[a].len() + 8);
                segs.extend_from_slice(self.segs[a].get(..step.segs[a])?);
                // At a step boundary the last segment is the open dwell.
                segs.last_mut()?.end = f64::INFINITY;
                Some(ArmState {
                    station: step.station[a],
                    free: step.free[a],
                    segs,
                })
            })
            .collect::<Option<Vec<_>>>()?;
        let mut entries = Vec::with_capacity(self.entries.len() + 4);
        entries.extend_from_slice(self.entries.get(..step.entries)?);
        let n = inst.tasks.len();
        let (mut done, mut end) = (vec![false; n], vec![0.0f64; n]);
        for e in &entries {
            let t = e.task;
            *done.get_mut(t)? = true;
            end[t] = end[t].max(e.end);
        }
        let timing = Timing {
            arms,
            done,
            end,
            ptr: step.ptr[..n_arms].to_vec(),
            entries,
            max_rel: step.max_rel,
        };
        let trace = Trace {
            release: release.to_vec(),
            segs: Vec::new(),
            entries: Vec::new(),
            steps: Vec::new(),
            skipped: k,
        };
        Some((timing, trace))
    }

    /// Makes a trace that resumed from `from` whole (its skipped steps copied from there),
    /// so that later decodes can resume from it; a whole trace is left as it is.
    pub(super) fn rebase(&mut self, from: &Trace) {
        if self.skipped == 0 {
            return;
        }
        let mut steps = from.steps[..self.skipped.min(from.steps.len())].to_vec();
        steps.append(&mut self.steps);
        self.steps = steps;
        self.skipped = 0;
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use crate::staams::decode::{DecodeError, evaluate_floored, evaluate_traced};
    use crate::staams::floor::Floor;
    use crate::staams::moves::neighbour;
    use crate::staams::{GeneratorConfig, Rule, construct, generate};

    /// Along a seeded random walk of local-search neighbours, a decode resumed from the
    /// current plan's trace gives exactly what a decode from scratch gives (the plan, its
    /// `max_gap` excess, and the same errors under a limit), while skipping steps.
    #[test]
    fn a_resumed_decode_equals_a_decode_from_scratch() {
        let mut skipped = 0usize;
        let mut steps = 0usize;
        let mut compared = 0usize;
        for (seed, tasks, max_gap) in [(1, 30, 10.0), (2, 40, 3.0), (3, 60, 10.0)] {
            let g = generate(&GeneratorConfig {
                tasks,
                seed,
                max_gap,
                ..GeneratorConfig::default()
            })
            .unwrap();
            let inst = &g.instance;
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut cur = construct(inst, Rule::EarliestCompletion, None).unwrap();
            let (mut cur_ev, mut cur_trace) =
                evaluate_traced(inst, &cur, f64::INFINITY, None).unwrap();
            for _ in 0..400 {
                let Some(n) = neighbour(inst, &cur, &mut rng) else {
                    continue;
                };
                // Sometimes a limit the neighbour may miss (the search's pruning).
                let limit = if rng.random_bool(0.3) {
                    cur_ev.schedule.makespan + rng.random_range(-2.0..2.0)
                } else {
                    f64::INFINITY
                };
                let full = evaluate_traced(inst, &n, limit, None);
                let inc = evaluate_traced(inst, &n, limit, Some((&cur, &cur_trace)));
                let k = cur_trace.first_change(&cur, &n, &vec![0.0; inst.tasks.len()]);
                skipped += k.unwrap_or(0);
                steps += cur_trace.steps.len();
                compared += 1;
                match (full, inc) {
                    (Ok((a, _)), Ok((b, tb))) => {
                        assert_eq!(a.schedule, b.schedule, "seed {seed}");
                        assert_eq!(a.violation, b.violation, "seed {seed}");
                        assert_eq!(a.unusable_travels, b.unusable_travels);
                        if rng.random_bool(0.5) {
                            let mut tb = tb;
                            tb.rebase(&cur_trace);
                            (cur, cur_ev, cur_trace) = (n, b, tb);
                        }
                    }
                    (Err(a), Err(b)) => assert_eq!(a, b, "seed {seed}"),
                    (a, b) => panic!(
                        "seed {seed}: from scratch {:?}, resumed {:?}",
                        a.map(|x| x.0.schedule.makespan),
                        b.map(|x| x.0.schedule.makespan)
                    ),
                }
            }
        }
        assert!(compared > 1000, "{compared} neighbours compared");
        eprintln!("{skipped} of {steps} steps skipped");
        // The point of it: a good share of the steps is skipped.
        assert!(skipped * 5 > steps, "{skipped} of {steps} steps skipped");
    }

    /// Along the same kind of walk, with limits around the current makespan: a decode that
    /// gives up by the floor (an arm's free time plus the least time of the rest) does so
    /// only on plans that end over the limit, and otherwise gives exactly what the decode
    /// without it gives; and it does give up early, on plans the plain decode timed in
    /// full.
    #[test]
    fn a_floored_decode_gives_up_only_on_plans_over_the_limit() {
        let mut early = 0usize;
        for (seed, tasks) in [(4, 40), (5, 80)] {
            let g = generate(&GeneratorConfig {
                tasks,
                seed,
                ..GeneratorConfig::default()
            })
            .unwrap();
            let inst = &g.instance;
            let closed = inst.metric_closure();
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut cur = construct(inst, Rule::EarliestCompletion, None).unwrap();
            let (mut cur_ev, mut cur_trace) =
                evaluate_traced(inst, &cur, f64::INFINITY, None).unwrap();
            let mut floor = Floor::default();
            for _ in 0..600 {
                let Some(n) = neighbour(inst, &cur, &mut rng) else {
                    continue;
                };
                let limit = cur_ev.schedule.makespan + rng.random_range(-1.0..0.5);
                let least = floor.fill(&closed, &n);
                let plain = evaluate_traced(inst, &n, limit, None);
                let floored =
                    evaluate_floored(inst, &n, limit, Some((&cur, &cur_trace)), Some(&floor));
                match (plain, floored) {
                    (Ok((a, _)), Ok((b, tb))) => {
                        assert_eq!(a.schedule, b.schedule, "seed {seed}");
                        assert_eq!(a.violation, b.violation, "seed {seed}");
                        assert!(least <= a.schedule.makespan + 1e-6, "seed {seed}");
                        if rng.random_bool(0.5) {
                            let mut tb = tb;
                            tb.rebase(&cur_trace);
                            (cur, cur_ev, cur_trace) = (n, b, tb);
                        }
                    }
                    (Ok((a, _)), Err(DecodeError::OverLimit)) => {
                        assert!(
                            a.schedule.makespan > limit,
                            "seed {seed}: {} within {limit}",
                            a.schedule.makespan
                        );
                        early += 1;
                    }
                    // Given up before the plain decode's own failure.
                    (Err(a), Err(b)) => {
                        assert!(
                            a == b || b == DecodeError::OverLimit,
                            "seed {seed}: {a:?}, {b:?}"
                        )
                    }
                    (a, b) => panic!(
                        "seed {seed}: plain {:?}, floored {:?}",
                        a.map(|x| x.0.schedule.makespan),
                        b.map(|x| x.0.schedule.makespan)
                    ),
                }
            }
        }
        assert!(early > 20, "{early} plans given up early");
    }
}
