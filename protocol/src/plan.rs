//! The plan a workcell executes (CONTRACTS §3).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::geometry::Pose;

/// Version of the plan format written by this crate.
pub const PLAN_VERSION: u32 = 1;

/// A solved, time-scaled plan for one workcell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct Plan {
    /// Format version ([`PLAN_VERSION`]).
    pub version: u32,
    /// The workcell this plan was made for (its agent refuses any other).
    pub workcell: String,
    /// Time from the common start until both arms are home again (seconds).
    pub makespan: f64,
    /// A proven lower bound on the optimal makespan (seconds).
    pub lower_bound: f64,
    /// True when `makespan == lower_bound` (within solver tolerance): proven optimal.
    pub optimal: bool,
    /// Each used location's pose in the workcell's world frame (`world_from_tool`).
    pub grounded_locations: BTreeMap<String, Pose>,
    /// One entry per action.
    pub schedule: Vec<ScheduledAction>,
    /// Per arm, the joint trajectory from the common start.
    pub trajectories: BTreeMap<String, Trajectory>,
    /// Which strategy produced it (`staams`, `demonstrated`, `single-arm`, …).
    #[serde(default)]
    pub strategy: String,
    /// Wall-clock seconds the solver used.
    #[serde(default)]
    pub solve_time: f64,
}

/// When and where one action happens.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct ScheduledAction {
    /// OVC name.
    pub ovc: String,
    /// Index of the action in its OVC.
    pub action: usize,
    /// Action type (`glue`, `pick`, `place`).
    #[serde(rename = "type")]
    pub kind: String,
    /// Arm that does it.
    pub arm: String,
    /// Location chosen (a key of `grounded_locations`).
    pub location: String,
    /// Start time (seconds from the plan's start).
    pub start: f64,
    /// End time (seconds from the plan's start).
    pub end: f64,
}

/// A time-stamped joint trajectory for one arm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct Trajectory {
    /// Joint names, in the order of `q`.
    pub joint_names: Vec<String>,
    /// Samples, at most 0.05 s apart, `t` strictly increasing.
    pub points: Vec<TrajectoryPoint>,
}

/// One sample of a joint trajectory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct TrajectoryPoint {
    /// Seconds from the plan's start.
    pub t: f64,
    /// Joint positions (rad).
    pub q: Vec<f64>,
    /// Joint velocities (rad/s).
    pub qd: Vec<f64>,
    /// Joint accelerations (rad/s²).
    #[serde(default)]
    pub qdd: Vec<f64>,
}
