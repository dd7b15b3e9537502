//! The abstract STAAMS instance: arms with stations and travel times, OVC tasks with their
//! candidate locations and durations, ordering constraints and a clash oracle.
//!
//! The solver never sees sentences or URDF: grounding turns a compiled problem and a workcell
//! into this. A *location* is a named place (a storage slot is a location used at most once
//! overall). A *station* is one configuration of one arm at one location (a location can
//! have several IK solutions per arm); station 0 of every arm is its home.

use std::collections::BTreeMap;
use std::sync::{Arc, OnceLock};

use super::clash::ClashOracle;
use super::error::StaamsError;
use super::leafbound::LegClash;
use super::memo::ClashMemo;

/// Index of an arm (0 or 1).
pub type ArmId = usize;
/// Index of a station within its arm; 0 is home.
pub type StationId = usize;
/// Index of a location.
pub type LocationId = usize;
/// Index of a task (OVC).
pub type TaskId = usize;

/// The home station of every arm.
pub const HOME: StationId = 0;

/// Default `[min, max]` durations (seconds) of actions whose duration is `null`:
/// `glue` 2.0–3.0 (a dot of glue), `pick` 1.0–2.0 and `place` 1.0–2.0 (close or open the
/// gripper with a short approach), anything else 1.0–2.0. The solver plans with the minimum.
pub fn default_duration(kind: &str) -> [f64; 2] {
    match kind {
        "glue" => [2.0, 3.0],
        "pick" | "place" => [1.0, 2.0],
        _ => [1.0, 2.0],
    }
}

/// A named place.
#[derive(Debug, Clone, PartialEq)]
pub struct Location {
    /// Name (`loc_5`).
    pub name: String,
    /// The storage it is a slot of: such a location is used by at most one action.
    pub storage: Option<String>,
}

/// One configuration of an arm.
#[derive(Debug, Clone, PartialEq)]
pub struct Station {
    /// The location it reaches (`None` for home).
    pub location: Option<LocationId>,
}

/// A travel time at or above this (s) marks a travel that must not be used (its path
/// cannot be time-scaled): schedules using one are infeasible ([`super::evaluate`]), and
/// constructive rules pass such stations over.
pub const UNUSABLE_TRAVEL: f64 = 1.0e6;

/// One arm: its stations and the travel times between them.
#[derive(Debug, Clone)]
pub struct Arm {
    /// Name (`left`).
    pub name: String,
    /// Stations; index 0 is home.
    pub stations: Vec<Station>,
    travel: Vec<f64>,
}

impl Arm {
    /// Travel time from station `from` to station `to` (seconds; infinite when unknown).
    pub fn travel(&self, from: StationId, to: StationId) -> f64 {
        let n = self.stations.len();
        if from >= n || to >= n {
            return f64::INFINITY;
        }
        self.travel[from * n + to]
    }

    /// The travel matrix closed under stops at other stations (Floyd–Warshall):
    /// `closed(f, t) = min over k of closed(f, k) + closed(k, t)`. Certified travel times
    /// need not obey the triangle inequality (a straight path that cannot be time-scaled is
    /// penalised, a detour through another station is not), so bounds use this.
    fn close_travel(&mut self) {
        let n = self.stations.len();
        let d = &mut self.travel;
        for k in 0..n {
            for f in 0..n {
                let dfk = d[f * n + k];
                if !dfk.is_finite() || f == k {
                    continue;
                }
                for t in 0..n {
                    let via = dfk + d[k * n + t];
                    if via < d[f * n + t] {
                        d[f * n + t] = via;
                    }
                }
            }
        }
    }

    /// Sets the travel time from `from` to `to` to `time` (e.g. the certified duration of
    /// the time-scaled path, which the trajectory then meets exactly). Out-of-range ids,
    /// `from == to` and negative or non-finite times are ignored.
    pub fn set_travel(&mut self, from: StationId, to: StationId, time: f64) {
        let n = self.stations.len();
        if from < n && to < n && from != to && time.is_finite() && time >= 0.0 {
            self.travel[from * n + to] = time;
        }
    }

    /// Raises the travel time from `from` to `to` to at least `time` (e.g. when the
    /// time-scaled path needs longer than the roadmap's estimate). Out-of-range ids are
    /// ignored.
    pub fn raise_travel(&mut self, from: StationId, to: StationId, time: f64) {
        let n = self.stations.len();
        if from < n && to < n && from != to && time.is_finite() {
            let v = &mut self.travel[from * n + to];
            *v = v.max(time);
        }
    }
}

/// One action of a task.
#[derive(Debug, Clone, PartialEq)]
pub struct ActionSpec {
    /// Action type (`glue`, `pick`, `place`).
    pub kind: String,
    /// `[min, max]` seconds.
    pub duration: [f64; 2],
    /// Candidate locations.
    pub locations: Vec<LocationId>,
}

impl ActionSpec {
    /// An action; `duration: None` takes [`default_duration`] of its type.
    pub fn new(kind: &str, duration: Option<[f64; 2]>, locations: Vec<LocationId>) -> Self {
        ActionSpec {
            kind: kind.to_string(),
            duration: duration.unwrap_or_else(|| default_duration(kind)),
            locations,
        }
    }
}

/// A task: one OVC, its actions done in sequence by one arm without other work in between.
#[derive(Debug, Clone, PartialEq)]
pub struct Task {
    /// OVC name.
    pub name: String,
    /// Arms allowed (empty at build time means all).
    pub arms: Vec<ArmId>,
    /// Actions, in order.
    pub actions: Vec<ActionSpec>,
    /// Per action, the index of the problem action it comes from (a `line` becomes two
    /// visits of one problem action); the identity unless set by grounding.
    pub origin: Vec<usize>,
}

/// `starts_after_end(first, then, max_gap)`: every task of `then` starts after every task of
/// `first` ends; with `max_gap`, the earliest start of `then` is at most `max_gap` after the
/// latest end of `first`.
#[derive(Debug, Clone, PartialEq)]
pub struct Precedence {
    /// Tasks that end first.
    pub first: Vec<TaskId>,
    /// Tasks that start after.
    pub then: Vec<TaskId>,
    /// Optional maximum gap (seconds).
    pub max_gap: Option<f64>,
    /// Human-readable form (`o1 -> o2`), for explanations.
    pub label: String,
}

/// A solvable instance (built and checked by [`InstanceBuilder`]).
#[derive(Clone)]
pub struct Instance {
    /// Locations.
    pub locations: Vec<Location>,
    /// Arms (one or two).
    pub arms: Vec<Arm>,
    /// Tasks, in taught order.
    pub tasks: Vec<Task>,
    /// Ordering constraints.
    pub precedences: Vec<Precedence>,
    /// Why an arm has no station at a location, when grounding knows more than "out of
    /// reach" (e.g. IK solutions exist but no path from home was found); used by
    /// [`super::check`]'s explanations.
    pub unreachable: BTreeMap<(ArmId, LocationId), String>,
    pub(super) clash: Arc<dyn ClashOracle>,
    /// Answers of `clash` already given (see [`ClashMemo`]).
    pub(super) memo: Arc<ClashMemo>,
    /// Answers of [`Instance::clashes_surely`] already given: the leaf bound asks each
    /// of its pairs of occupancies, leaf after leaf, and a split travel's answer takes
    /// one oracle call per pair of parts.
    pub(super) surely: Arc<ClashMemo>,
    /// Which travels surely clash with which dwells, for the leaf bound: worked out once
    /// per oracle ([`super::leafbound::LegTables::new`]; 3-7 ms on 14-task boards, which
    /// each of a solve's dozen branch and bound runs took on each of its threads).
    pub(super) legs: Arc<OnceLock<LegClash>>,
    /// `[task][arm][action]` → candidate stations (empty when the arm cannot do it).
    options: Vec<Vec<Vec<Vec<StationId>>>>,
    /// `[task]` → tasks that must end before it starts.
    preds: Vec<Vec<TaskId>>,
}

impl std::fmt::Debug for Instance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Instance")
            .field("arms", &self.arms.len())
            .field("tasks", &self.tasks.len())
            .field("precedences", &self.precedences.len())
            .finish()
    }
}

impl Instance {
    /// Candidate stations of `task`'s action `action` on `arm` (empty if unreachable).
    pub fn stations(&self, task: TaskId, arm: ArmId, action: usize) -> &[StationId] {
        self.options
            .get(task)
            .and_then(|t| t.get(arm))
            .and_then(|a| a.get(action))
            .map_or(&[], |v| v.as_slice())
    }

    /// True when `arm` is allowed to and can reach every action of `task`.
    pub fn can_do(&self, task: TaskId, arm: ArmId) -> bool {
        self.tasks[task].arms.contains(&arm)
            && self.options[task][arm].iter().all(|s| !s.is_empty())
    }

    /// Arms that can do `task`.
    pub fn capable_arms(&self, task: TaskId) -> Vec<ArmId> {
        (0..self.arms.len())
            .filter(|&a| self.can_do(task, a))
            .collect()
    }

    /// Tasks that must end before `task` starts.
    pub fn preds(&self, task: TaskId) -> &[TaskId] {
        &self.preds[task]
    }

    /// The clash oracle.
    pub fn clash_oracle(&self) -> &dyn ClashOracle {
        self.clash.as_ref()
    }

    /// Duration planned for an action (its minimum).
    pub fn duration(&self, task: TaskId, action: usize) -> f64 {
        self.tasks[task].actions[action].duration[0]
    }

    /// The location of `arm`'s station `s` (`None` for home).
    pub fn location_of(&self, arm: ArmId, s: StationId) -> Option<LocationId> {
        self.arms.get(arm)?.stations.get(s)?.location
    }

    /// A copy whose travel times are closed under intermediate stops: a lower bound on the
    /// time of any route between two stations, which is what a sound bound needs (the
    /// instance's own travel times need not obey the triangle inequality).
    pub fn metric_closure(&self) -> Instance {
        let mut inst = self.clone();
        for arm in &mut inst.arms {
            arm.close_travel();
        }
        inst
    }

    /// A copy with another clash oracle (e.g. [`super::NoClash`], to see what the arms'
    /// clashes cost).
    pub fn with_clash(&self, clash: Arc<dyn ClashOracle>) -> Instance {
        let mut inst = self.clone();
        inst.clash = clash;
        inst.memo = Arc::new(ClashMemo::new(stations_of(&self.arms)));
        inst.surely = Arc::new(ClashMemo::new(stations_of(&self.arms)));
        inst.legs = Arc::default();
        inst
    }

    /// A copy where only `arm` may do tasks (the other arm stays home): the single-arm
    /// baseline.
    pub fn only_arm(&self, arm: ArmId) -> Instance {
        let mut inst = self.clone();
        for t in &mut inst.tasks {
            t.arms.retain(|&a| a == arm);
        }
        inst
    }
}

/// Builds an [`Instance`] by name-free indices.
#[derive(Debug, Default, Clone)]
pub struct InstanceBuilder {
    locations: Vec<Location>,
    arms: Vec<(String, Vec<Station>)>,
    tasks: Vec<Task>,
    /// Per task: `arms` is exact (empty means none) rather than empty-means-all.
    exact_arms: Vec<bool>,
    precedences: Vec<Precedence>,
}

impl InstanceBuilder {
    /// An empty builder.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a location.
    pub fn location(&mut self, name: &str, storage: Option<&str>) -> LocationId {
        self.locations.push(Location {
            name: name.to_string(),
            storage: storage.map(str::to_string),
        });
        self.locations.len() - 1
    }

    /// Adds an arm (with its home station 0).
    pub fn arm(&mut self, name: &str) -> ArmId {
        self.arms
            .push((name.to_string(), vec![Station { location: None }]));
        self.arms.len() - 1
    }

    /// Adds a station of `arm` at `location` (one IK solution).
    pub fn station(&mut self, arm: ArmId, location: LocationId) -> StationId {
        match self.arms.get_mut(arm) {
            Some((_, st)) => {
                st.push(Station {
                    location: Some(location),
                });
                st.len() - 1
            }
            None => usize::MAX,
        }
    }

    /// Adds a task; empty `arms` means any arm.
    pub fn task(&mut self, name: &str, arms: Vec<ArmId>, actions: Vec<ActionSpec>) -> TaskId {
        self.exact_arms.push(false);
        let origin = (0..actions.len()).collect();
        self.tasks.push(Task {
            origin,
            name: name.to_string(),
            arms,
            actions,
        });
        self.tasks.len() - 1
    }

    /// Adds a task allowed on exactly `arms` (empty: on none, which [`super::check`]
    /// then explains).
    pub fn task_on(&mut self, name: &str, arms: Vec<ArmId>, actions: Vec<ActionSpec>) -> TaskId {
        let t = self.task(name, arms, actions);
        self.exact_arms[t] = true;
        t
    }

    /// Sets which problem action each action of `task` comes from.
    pub fn set_origin(&mut self, task: TaskId, origin: Vec<usize>) {
        if let Some(t) = self.tasks.get_mut(task)
            && origin.len() == t.actions.len()
        {
            t.origin = origin;
        }
    }

    /// Adds `starts_after_end(first, then, max_gap)`.
    pub fn precedence(&mut self, first: Vec<TaskId>, then: Vec<TaskId>, max_gap: Option<f64>) {
        let names = |ts: &[TaskId]| {
            let v: Vec<String> = ts
                .iter()
                .map(|&t| self.tasks.get(t).map_or("?".into(), |t| t.name.clone()))
                .collect();
            if v.len() == 1 {
                v[0].clone()
            } else {
                format!("[{}]", v.join(", "))
            }
        };
        let label = format!("{} -> {}", names(&first), names(&then));
        self.precedences.push(Precedence {
            first,
            then,
            max_gap,
            label,
        });
    }

    /// Number of stations of `arm` so far (including home).
    pub fn station_count(&self, arm: ArmId) -> usize {
        self.arms.get(arm).map_or(0, |a| a.1.len())
    }

    /// Checks indices and numbers, fills the travel matrices from `travel(arm, from, to)`
    /// and returns the instance.
    pub fn build(
        self,
        travel: impl Fn(ArmId, StationId, StationId) -> f64,
        clash: Arc<dyn ClashOracle>,
    ) -> Result<Instance, StaamsError> {
        let n_arms = self.arms.len();
        if !(1..=2).contains(&n_arms) {
            return Err(StaamsError::ArmCount { count: n_arms });
        }
        let n_loc = self.locations.len();
        let mut arms = Vec::with_capacity(n_arms);
        for (a, (name, stations)) in self.arms.into_iter().enumerate() {
            let n = stations.len();
            for s in &stations {
                if let Some(l) = s.location
                    && l >= n_loc
                {
                    return Err(StaamsError::Index {
                        what: "location",
                        index: l,
                        len: n_loc,
                    });
                }
            }
            let mut m = vec![0.0; n * n];
            for f in 0..n {
                for t in 0..n {
                    let v = if f == t { 0.0 } else { travel(a, f, t) };
                    if !(v.is_finite() && v >= 0.0) {
                        return Err(StaamsError::BadTravel {
                            arm: name,
                            from: f,
                            to: t,
                            value: v,
                        });
                    }
                    m[f * n + t] = v;
                }
            }
            arms.push(Arm {
                name,
                stations,
                travel: m,
            });
        }
        let mut tasks = self.tasks;
        for (t, exact) in tasks.iter_mut().zip(&self.exact_arms) {
            if t.arms.is_empty() && !exact {
                t.arms = (0..n_arms).collect();
            }
            for &a in &t.arms {
                if a >= n_arms {
                    return Err(StaamsError::Index {
                        what: "arm",
                        index: a,
                        len: n_arms,
                    });
                }
            }
            for (i, act) in t.actions.iter().enumerate() {
                let [lo, hi] = act.duration;
                if !(lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo <= hi) {
                    return Err(StaamsError::BadDuration {
                        ovc: t.name.clone(),
                        action: i,
                        min: lo,
                        max: hi,
                    });
                }
                if let Some(&l) = act.locations.iter().find(|&&l| l >= n_loc) {
                    return Err(StaamsError::Index {
                        what: "location",
                        index: l,
                        len: n_loc,
                    });
                }
            }
        }
        let n_tasks = tasks.len();
        let mut preds = vec![Vec::new(); n_tasks];
        for p in &self.precedences {
            if let Some(&t) = p.first.iter().chain(&p.then).find(|&&t| t >= n_tasks) {
                return Err(StaamsError::Index {
                    what: "OVC",
                    index: t,
                    len: n_tasks,
                });
            }
            if let Some(g) = p.max_gap
                && !(g.is_finite() && g >= 0.0)
            {
                return Err(StaamsError::Invalid(format!(
                    "constraint `{}`: max_gap {g} is not a finite non-negative number",
                    p.label
                )));
            }
            for &t in &p.then {
                for &f in &p.first {
                    if !preds[t].contains(&f) {
                        preds[t].push(f);
                    }
                }
            }
        }
        let options = tasks
            .iter()
            .map(|t| {
                (0..n_arms)
                    .map(|a| {
                        t.actions
                            .iter()
                            .map(|act| {
                                if !t.arms.contains(&a) {
                                    return Vec::new();
                                }
                                let mut v: Vec<StationId> = arms[a]
                                    .stations
                                    .iter()
                                    .enumerate()
                                    .filter(|(_, s)| {
                                        s.location.is_some_and(|l| act.locations.contains(&l))
                                    })
                                    .map(|(i, _)| i)
                                    .collect();
                                v.sort_unstable();
                                v
                            })
                            .collect()
                    })
                    .collect()
            })
            .collect();
        let stations = stations_of(&arms);
        Ok(Instance {
            locations: self.locations,
            arms,
            tasks,
            precedences: self.precedences,
            unreachable: BTreeMap::new(),
            clash,
            memo: Arc::new(ClashMemo::new(stations)),
            surely: Arc::new(ClashMemo::new(stations)),
            legs: Arc::default(),
            options,
            preds,
        })
    }
}

/// The arms' stations in all (what sizes an instance's clash memo).
fn stations_of(arms: &[Arm]) -> usize {
    arms.iter().map(|a| a.stations.len()).sum()
}
