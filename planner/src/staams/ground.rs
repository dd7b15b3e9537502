//! Grounding adapter: a compiled [`Problem`] (CONTRACTS §2) plus what a workcell knows
//! (arm names, tool capabilities, IK solutions per location, travel times, clashes) → an
//! [`Instance`]; and an [`Outcome`] → the CONTRACTS §3 [`Plan`] (trajectories are added by
//! time-scaling).
//!
//! Two phases, because travel times and the clash oracle are indexed by stations:
//! [`StationLayout::new`] numbers every arm's stations (home, then each location the
//! problem uses, in name order, one station per IK solution); the caller builds travel
//! times and clashes for those stations; [`StationLayout::build`] makes the instance.

use std::collections::BTreeMap;
use std::sync::Arc;

use duet_protocol::{Plan, Pose, Problem};

use super::clash::ClashOracle;
use super::error::StaamsError;
use super::instance::{
    ActionSpec, ArmId, Instance, InstanceBuilder, LocationId, StationId, TaskId,
};
use super::solve::Outcome;

/// Station numbering of a problem on a workcell.
#[derive(Debug, Clone)]
pub struct StationLayout {
    /// Arm names.
    pub arms: Vec<String>,
    /// Location names, index = [`LocationId`].
    pub locations: Vec<String>,
    /// Per arm, per station: `None` for home, else `(location name, IK solution index)`.
    pub stations: Vec<Vec<Option<(String, usize)>>>,
}

impl StationLayout {
    /// Numbers the stations. `configurations(arm, location)` is the number of IK solutions
    /// of that arm at that location (0: unreachable).
    pub fn new(
        problem: &Problem,
        arms: &[&str],
        configurations: impl Fn(ArmId, &str) -> usize,
    ) -> StationLayout {
        let mut used: Vec<String> = problem
            .ovcs
            .iter()
            .flat_map(|o| o.actions.iter().flat_map(|a| a.locations.iter().cloned()))
            .collect();
        used.sort();
        used.dedup();
        let stations = (0..arms.len())
            .map(|a| {
                let mut v = vec![None];
                for l in &used {
                    for k in 0..configurations(a, l) {
                        v.push(Some((l.clone(), k)));
                    }
                }
                v
            })
            .collect();
        StationLayout {
            arms: arms.iter().map(|s| s.to_string()).collect(),
            locations: used,
            stations,
        }
    }

    /// Builds the instance. `capable(arm, action type, object)` says whether the arm's tool
    /// can do the action; `travel(arm, from, to)` is in this layout's station ids.
    pub fn build(
        &self,
        problem: &Problem,
        capable: impl Fn(ArmId, &str, &str) -> bool,
        travel: impl Fn(ArmId, StationId, StationId) -> f64,
        clash: Arc<dyn ClashOracle>,
    ) -> Result<Instance, StaamsError> {
        let mut b = InstanceBuilder::new();
        let mut slot_of: BTreeMap<&str, &str> = BTreeMap::new();
        for (name, st) in &problem.storages {
            for l in &st.locations {
                slot_of.insert(l.as_str(), name.as_str());
            }
        }
        let mut loc_id: BTreeMap<&str, LocationId> = BTreeMap::new();
        for l in &self.locations {
            if !problem.locations.contains_key(l) {
                return Err(StaamsError::Unknown {
                    what: "location",
                    name: l.clone(),
                });
            }
            loc_id.insert(l, b.location(l, slot_of.get(l.as_str()).copied()));
        }
        for (a, name) in self.arms.iter().enumerate() {
            b.arm(name);
            for s in self.stations[a].iter().skip(1).flatten() {
                b.station(a, loc_id[s.0.as_str()]);
            }
        }
        let mut task_id: BTreeMap<&str, TaskId> = BTreeMap::new();
        for o in &problem.ovcs {
            let allowed: Vec<ArmId> = (0..self.arms.len())
                .filter(|&a| {
                    o.arms
                        .as_ref()
                        .is_none_or(|names| names.contains(&self.arms[a]))
                        && o.actions
                            .iter()
                            .all(|act| capable(a, &act.kind, &act.object))
                })
                .collect();
            // A `line` lists its start and end, both visited: the stroke is a visit of the
            // start (the action's duration) then of the end (no extra time).
            let mut actions = Vec::new();
            let mut origin = Vec::new();
            for (k, act) in o.actions.iter().enumerate() {
                let ids: Vec<LocationId> =
                    act.locations.iter().map(|l| loc_id[l.as_str()]).collect();
                if act.object == "line" && ids.len() == 2 {
                    actions.push(ActionSpec::new(&act.kind, act.duration, vec![ids[0]]));
                    actions.push(ActionSpec::new(&act.kind, Some([0.0, 0.0]), vec![ids[1]]));
                    origin.extend([k, k]);
                } else {
                    actions.push(ActionSpec::new(&act.kind, act.duration, ids));
                    origin.push(k);
                }
            }
            let t = b.task_on(&o.name, allowed, actions);
            b.set_origin(t, origin);
            task_id.insert(o.name.as_str(), t);
        }
        let resolve = |name: &str| -> Result<Vec<TaskId>, StaamsError> {
            if let Some(&t) = task_id.get(name) {
                return Ok(vec![t]);
            }
            match problem.groups.get(name) {
                Some(g) => g
                    .iter()
                    .map(|o| {
                        task_id
                            .get(o.as_str())
                            .copied()
                            .ok_or(StaamsError::Unknown {
                                what: "OVC",
                                name: o.clone(),
                            })
                    })
                    .collect(),
                None => Err(StaamsError::Unknown {
                    what: "OVC or group",
                    name: name.to_string(),
                }),
            }
        };
        for c in &problem.constraints {
            b.precedence(resolve(&c.first)?, resolve(&c.then)?, c.max_gap);
        }
        b.build(travel, clash)
    }
}

/// The CONTRACTS §3 plan of an outcome (no trajectories yet). `world_from_location` gives
/// each used location's grounded pose.
pub fn to_plan(
    inst: &Instance,
    outcome: &Outcome,
    workcell: &str,
    strategy: &str,
    world_from_location: &BTreeMap<String, Pose>,
) -> Plan {
    let schedule = outcome.schedule.to_protocol(inst);
    let grounded_locations = schedule
        .iter()
        .filter_map(|s| {
            world_from_location
                .get(&s.location)
                .map(|p| (s.location.clone(), *p))
        })
        .collect();
    Plan {
        version: duet_protocol::plan::PLAN_VERSION,
        workcell: workcell.to_string(),
        makespan: outcome.makespan,
        lower_bound: outcome.lower_bound,
        optimal: outcome.optimal,
        grounded_locations,
        schedule,
        trajectories: BTreeMap::new(),
        strategy: strategy.to_string(),
        solve_time: outcome.solve_time,
    }
}
