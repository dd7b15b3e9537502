//! Decisions (per-arm task sequences with chosen stations) and the timed schedule they
//! decode to. A [`Schedule`] becomes the `schedule` of a CONTRACTS §3 plan through
//! [`Schedule::to_protocol`].

use duet_protocol::ScheduledAction;

use super::clash::Occupancy;
use super::instance::{ArmId, Instance, LocationId, StationId, TaskId};

/// One task on an arm, with the station chosen for each of its actions.
#[derive(Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Visit {
    /// The task.
    pub task: TaskId,
    /// Station per action.
    pub stations: Stations,
}

/// Copies the stations as a slice of plain values: the local search copies every visit of
/// a plan per move, and `SmallVec`'s own `clone` goes through `extend`, item by item
/// (200-task boards: a tenth of the search's time went to copying plans).
impl Clone for Visit {
    fn clone(&self) -> Self {
        Visit {
            task: self.task,
            stations: Stations::from_slice(&self.stations),
        }
    }

    fn clone_from(&mut self, source: &Self) {
        self.task = source.task;
        self.stations.clear();
        self.stations.extend_from_slice(&source.stations);
    }
}

/// A visit's stations, one per action: inline up to two (glue: one; pick-and-place: two),
/// so copying decisions in the search allocates nothing per visit.
pub type Stations = smallvec::SmallVec<[StationId; 2]>;

/// The discrete decisions: per arm, its tasks in order.
#[derive(Debug, Clone, Default, PartialEq, Eq, Hash)]
pub struct Sequences {
    /// `arms[a]`: arm `a`'s visits in order.
    pub arms: Vec<Vec<Visit>>,
}

impl Sequences {
    /// Empty sequences for `n` arms.
    pub fn empty(n: usize) -> Self {
        Sequences {
            arms: vec![Vec::new(); n],
        }
    }
}

/// An interval during which an arm occupies a station or a path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// What it occupies.
    pub occupancy: Occupancy,
    /// Start (s).
    pub start: f64,
    /// End (s); the last segment of an arm (home) ends at the makespan.
    pub end: f64,
}

/// When and where one action happens.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    /// Task.
    pub task: TaskId,
    /// Action index within the task.
    pub action: usize,
    /// Arm.
    pub arm: ArmId,
    /// Station of the arm.
    pub station: StationId,
    /// Location reached.
    pub location: LocationId,
    /// Start (s).
    pub start: f64,
    /// End (s).
    pub end: f64,
}

/// A timed schedule: actions, each arm's complete timeline from 0 to the makespan (home
/// dwell, travels, dwells, home dwell) and the decisions it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Schedule {
    /// Time until both arms are home again.
    pub makespan: f64,
    /// One entry per action, sorted by start.
    pub entries: Vec<Entry>,
    /// Per arm, contiguous segments covering `[0, makespan]`.
    pub timelines: Vec<Vec<Segment>>,
    /// The decisions.
    pub sequences: Sequences,
}

impl Schedule {
    /// The CONTRACTS §3 `schedule` entries (OVC and location names, arm names, action types).
    pub fn to_protocol(&self, inst: &Instance) -> Vec<ScheduledAction> {
        let mut out: Vec<ScheduledAction> = Vec::new();
        for e in &self.entries {
            let task = &inst.tasks[e.task];
            let action = task.origin.get(e.action).copied().unwrap_or(e.action);
            // The second visit of a `line` extends the entry of its first.
            if e.action > 0
                && task.origin.get(e.action - 1) == Some(&action)
                && let Some(prev) = out
                    .iter_mut()
                    .rev()
                    .find(|s| s.ovc == task.name && s.action == action)
            {
                prev.end = prev.end.max(e.end);
                continue;
            }
            out.push(ScheduledAction {
                ovc: task.name.clone(),
                action,
                kind: task.actions[e.action].kind.clone(),
                arm: inst.arms[e.arm].name.clone(),
                location: inst.locations[e.location].name.clone(),
                start: e.start,
                end: e.end,
            });
        }
        out
    }

    /// The entries of `task`, in action order.
    pub fn task_entries(&self, task: TaskId) -> impl Iterator<Item = &Entry> {
        self.entries.iter().filter(move |e| e.task == task)
    }
}

/// `entries` (in placement order) sorted by start, then arm, keeping placement order among
/// equals: each arm's entries are placed in its order, so where their starts do not go
/// down (always, but it is checked) the arms' runs are merged instead of sorted (a
/// twelfth of the 200-task search went to the sort).
pub(super) fn by_start(mut entries: Vec<Entry>, n_arms: usize) -> Vec<Entry> {
    use std::cmp::Ordering::Greater;
    let key = |a: &Entry, b: &Entry| a.start.total_cmp(&b.start).then(a.arm.cmp(&b.arm));
    let mut last: [Option<f64>; 2] = [None; 2];
    let runs = n_arms == 2
        && entries.iter().all(|e| {
            let Some(l) = last.get_mut(e.arm) else {
                return false;
            };
            let ok = l.is_none_or(|l| l.total_cmp(&e.start) != Greater);
            *l = Some(e.start);
            ok
        });
    if !runs {
        entries.sort_by(key);
        return entries;
    }
    // The next entry of arm `a` at or after `i`.
    let next = |a: usize, mut i: usize| {
        while i < entries.len() && entries[i].arm != a {
            i += 1;
        }
        i
    };
    let mut out = Vec::with_capacity(entries.len());
    let (mut i, mut j) = (next(0, 0), next(1, 0));
    while i < entries.len() || j < entries.len() {
        let take_first =
            j >= entries.len() || (i < entries.len() && key(&entries[i], &entries[j]) != Greater);
        if take_first {
            out.push(entries[i].clone());
            i = next(0, i + 1);
        } else {
            out.push(entries[j].clone());
            j = next(1, j + 1);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::{Entry, by_start};

    /// The merge of the arms' runs gives what a stable sort by start, then arm gives, on
    /// runs with equal starts and on a run whose starts go down (the sort then).
    #[test]
    fn merging_the_arms_runs_equals_a_stable_sort() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for case in 0..200 {
            let mut t = [0.0f64; 2];
            let entries: Vec<Entry> = (0..rng.random_range(0..40))
                .map(|k| {
                    let arm = rng.random_range(0..2);
                    // Whole seconds, so that equal starts happen; case 7 goes back once.
                    t[arm] += f64::from(rng.random_range(0..3u8));
                    if case % 10 == 7 && k == 5 {
                        t[arm] -= 2.0;
                    }
                    Entry {
                        task: k,
                        action: 0,
                        arm,
                        station: 0,
                        location: 0,
                        start: t[arm],
                        end: t[arm],
                    }
                })
                .collect();
            let mut want = entries.clone();
            want.sort_by(|a, b| a.start.total_cmp(&b.start).then(a.arm.cmp(&b.arm)));
            assert_eq!(by_start(entries, 2), want, "case {case}");
        }
    }
}
