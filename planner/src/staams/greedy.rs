//! Constructive list scheduling on relaxed timing (no clashes): the first solution and the
//! demonstrated-order baselines. The decoder then times the result for real.

use super::explain::topo_order;
use super::instance::{ArmId, Instance, LocationId, StationId, TaskId};
use super::schedule::{Sequences, Stations, Visit};

/// A set of locations, a bit each (the storage slots a plan uses): built for every
/// re-stationed visit of the local search, where a tree set's allocations showed.
#[derive(Debug, Clone, Default)]
pub struct LocationSet(Vec<u64>);

/// Equal when the same locations are in (however far the words were grown).
impl PartialEq for LocationSet {
    fn eq(&self, other: &Self) -> bool {
        let n = self.0.len().max(other.0.len());
        (0..n).all(|w| self.0.get(w).unwrap_or(&0) == other.0.get(w).unwrap_or(&0))
    }
}

impl Eq for LocationSet {}

impl LocationSet {
    /// Adds `l`.
    pub fn insert(&mut self, l: LocationId) {
        let w = l / 64;
        if self.0.len() <= w {
            self.0.resize(w + 1, 0);
        }
        self.0[w] |= 1 << (l % 64);
    }

    /// Takes `l` out.
    pub fn remove(&mut self, l: LocationId) {
        if let Some(w) = self.0.get_mut(l / 64) {
            *w &= !(1 << (l % 64));
        }
    }

    /// Whether `l` is in.
    pub fn contains(&self, l: LocationId) -> bool {
        self.0.get(l / 64).is_some_and(|w| (w >> (l % 64)) & 1 == 1)
    }

    /// How many are in.
    #[cfg(test)]
    pub(super) fn len(&self) -> usize {
        self.0.iter().map(|w| w.count_ones() as usize).sum()
    }
}

/// How the next task is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rule {
    /// Taught order (topologically sorted); each task to the arm that finishes it first.
    Taught,
    /// Any ready task: urgent `max_gap` successors first, else the earliest completion.
    EarliestCompletion,
}

struct Relaxed {
    station: Vec<StationId>,
    time: Vec<f64>,
    end: Vec<f64>,
    done: Vec<bool>,
    used: LocationSet,
}

/// Stations for `task` on `arm` from `from`, nearest first, avoiding used storage slots.
pub fn pick_stations(
    inst: &Instance,
    task: TaskId,
    arm: ArmId,
    from: StationId,
    used: &LocationSet,
) -> Option<(Stations, f64)> {
    let mut at = from;
    let mut t = 0.0;
    let mut out = Stations::new();
    let mut mine: smallvec::SmallVec<[LocationId; 4]> = smallvec::SmallVec::new();
    for k in 0..inst.tasks[task].actions.len() {
        let free = |s: &&StationId| {
            inst.location_of(arm, **s).is_none_or(|l| {
                inst.locations[l].storage.is_none() || (!used.contains(l) && !mine.contains(&l))
            })
        };
        let s = *inst
            .stations(task, arm, k)
            .iter()
            .filter(free)
            .min_by(|&&x, &&y| {
                inst.arms[arm]
                    .travel(at, x)
                    .total_cmp(&inst.arms[arm].travel(at, y))
            })?;
        t += inst.arms[arm].travel(at, s) + inst.duration(task, k);
        if let Some(l) = inst.location_of(arm, s) {
            mine.push(l);
        }
        out.push(s);
        at = s;
    }
    Some((out, t))
}

fn trial(inst: &Instance, st: &Relaxed, t: TaskId, a: ArmId) -> Option<(f64, Stations)> {
    let (stations, _) = pick_stations(inst, t, a, st.station[a], &st.used)?;
    let arm = &inst.arms[a];
    let release = inst.preds(t).iter().map(|&p| st.end[p]).fold(0.0, f64::max);
    let mut at = st.station[a];
    let mut time = st.time[a];
    for (k, &s) in stations.iter().enumerate() {
        time = (time + arm.travel(at, s)).max(if k == 0 { release } else { 0.0 });
        time += inst.duration(t, k);
        at = s;
    }
    Some((time, stations))
}

fn commit(
    inst: &Instance,
    st: &mut Relaxed,
    seqs: &mut Sequences,
    t: TaskId,
    a: ArmId,
    end: f64,
    stations: Stations,
) {
    for &s in &stations {
        if let Some(l) = inst.location_of(a, s)
            && inst.locations[l].storage.is_some()
        {
            st.used.insert(l);
        }
    }
    st.station[a] = *stations.last().unwrap_or(&st.station[a]);
    st.time[a] = end;
    st.end[t] = end;
    st.done[t] = true;
    seqs.arms[a].push(Visit { task: t, stations });
}

/// Builds sequences by a list-scheduling rule, using only `arms` (None for all).
pub fn construct(inst: &Instance, rule: Rule, arms: Option<&[ArmId]>) -> Option<Sequences> {
    let n = inst.tasks.len();
    let na = inst.arms.len();
    let allowed: Vec<ArmId> = arms.map_or((0..na).collect(), |a| a.to_vec());
    let mut st = Relaxed {
        station: vec![0; na],
        time: vec![0.0; na],
        end: vec![0.0; n],
        done: vec![false; n],
        used: LocationSet::default(),
    };
    let mut seqs = Sequences::empty(na);
    let best_arm = |st: &Relaxed, t: TaskId| {
        allowed
            .iter()
            .filter(|&&a| inst.can_do(t, a))
            .filter_map(|&a| trial(inst, st, t, a).map(|(e, s)| (e, a, s)))
            .min_by(|x, y| x.0.total_cmp(&y.0))
    };
    match rule {
        Rule::Taught => {
            for t in topo_order(inst).ok()? {
                let (e, a, s) = best_arm(&st, t)?;
                commit(inst, &mut st, &mut seqs, t, a, e, s);
            }
        }
        Rule::EarliestCompletion => {
            for _ in 0..n {
                let ready: Vec<TaskId> = (0..n)
                    .filter(|&t| !st.done[t] && inst.preds(t).iter().all(|&p| st.done[p]))
                    .collect();
                // Urgent: `then` tasks whose `first` group is done and that carry a max gap.
                let urgent = ready
                    .iter()
                    .filter_map(|&t| {
                        inst.precedences
                            .iter()
                            .filter(|p| p.max_gap.is_some() && p.then.contains(&t))
                            .filter(|p| p.first.iter().all(|&f| st.done[f]))
                            .map(|p| {
                                let fe = p.first.iter().map(|&f| st.end[f]).fold(0.0, f64::max);
                                fe + p.max_gap.unwrap_or(0.0)
                            })
                            .min_by(f64::total_cmp)
                            .map(|d| (d, t))
                    })
                    .min_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
                let pick = if let Some((_, t)) = urgent {
                    best_arm(&st, t).map(|b| (t, b))
                } else {
                    ready
                        .iter()
                        .filter_map(|&t| best_arm(&st, t).map(|b| (t, b)))
                        .min_by(|x, y| x.1.0.total_cmp(&y.1.0).then(x.0.cmp(&y.0)))
                };
                let (t, (e, a, s)) = pick?;
                commit(inst, &mut st, &mut seqs, t, a, e, s);
            }
        }
    }
    Some(seqs)
}
