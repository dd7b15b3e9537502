//! STAAMS: simultaneous task allocation and motion scheduling for one or two arms.
//!
//! An [`Instance`] (arms with stations and travel times, OVC tasks, ordering constraints
//! with `max_gap`s, a clash oracle) is solved by [`solve()`] for minimum makespan, anytime:
//! a constructive list schedule first, local search after, and for small instances a
//! branch and bound that proves optimality. Every answer carries a proven `lower_bound`.
//! [`validate()`] re-checks any [`Schedule`] independently.
//!
//! Model (the rules every schedule obeys):
//! - an OVC ([`Task`]) runs on one arm, its actions in order with nothing else in between
//!   (a held bolt is placed before the arm does anything else); each action at one station
//!   of one of its candidate locations, for its minimum duration ([`default_duration`]
//!   when the problem says `null`); a storage slot serves at most one action;
//! - `starts_after_end(first, then, max_gap)`: every task of `then` starts after every task
//!   of `first` ends, and the earliest start of `then` is at most `max_gap` after the latest
//!   end of `first`;
//! - both arms start and end at home; between actions an arm travels (its roadmap path) or
//!   dwells (working or waiting, always at the station it is at); no two simultaneous
//!   occupancies of the two arms clash ([`ClashOracle`]).
//!
//! Search: [`StationLayout`] grounds a compiled problem; [`solve()`] checks what can be
//! explained without search ([`check`]: no capable arm, cycles, storages, max gaps), builds
//! list schedules (a clash-aware one on real timelines, an earliest-completion and the
//! taught-order one), improves them by local search (seeded), and for small instances runs
//! a branch and bound whose bound is valid for the full problem (clashes and `max_gap`s
//! relaxed): its leaves are timed for real and any leaf whose real timing is slower keeps
//! its relaxed value in the bound. Own search rather than `pumpkin-solver`: pumpkin has no
//! optional intervals (allocation and location choice would need hand-made reification),
//! its build script compiles C/C++ and calls git (a poor fit for offline CI), and the
//! decisive parts here (sequence-dependent travel, clash-aware timing) are custom anyway.
//!
//! ```
//! use std::sync::Arc;
//! use duet_planner::staams::{ActionSpec, InstanceBuilder, NoClash, SolveOptions, solve, validate};
//! let mut b = InstanceBuilder::new();
//! let arm = b.arm("left");
//! let l = b.location("loc_1", None);
//! b.station(arm, l);
//! b.task("o1", vec![], vec![ActionSpec::new("glue", None, vec![l])]);
//! let inst = b.build(|_, _, _| 1.0, Arc::new(NoClash)).unwrap();
//! let out = solve(&inst, &SolveOptions::default(), &mut |_| {}).unwrap();
//! assert!(out.optimal && (out.makespan - 4.0).abs() < 1e-9); // 1 s out, 2 s glue, 1 s back
//! validate(&inst, &out.schedule).unwrap();
//! ```

mod baselines;
mod bounds;
mod clash;
mod decode;
mod edit;
mod error;
mod exact;
mod explain;
mod export;
mod floor;
mod gantt;
mod generate;
mod greedy;
mod ground;
mod ground_cell;
mod ground_rest;
mod heldkarp;
mod instance;
mod leafbound;
mod leafplan;
mod local;
mod memo;
mod moves;
mod occupancy;
mod schedule;
mod serial;
mod solve;
mod timed;
mod trace;
mod validate;

pub use baselines::{Comparison, Strategy, compare};
pub use bounds::Bounds;
pub use clash::{
    ClashOracle, NoClash, Occupancy, PartTiming, PlanarClash, RestClash, VertexClash,
    segment_distance,
};
pub use decode::{DecodeError, Evaluation, evaluate};
pub use error::StaamsError;
pub use explain::{check, topo_order};
pub use export::{export_instance, export_travel_clashes};
pub use gantt::gantt_svg;
pub use generate::{Generated, GeneratorConfig, generate};
pub use greedy::{Rule, construct};
pub use ground::{StationLayout, to_plan};
pub use ground_cell::{CellGrounding, ground_on_workcell};
pub use instance::{
    ActionSpec, Arm, ArmId, HOME, Instance, InstanceBuilder, Location, LocationId, Precedence,
    Station, StationId, Task, TaskId, UNUSABLE_TRAVEL, default_duration,
};
pub use occupancy::Windows;
pub use schedule::{Entry, Schedule, Segment, Sequences, Stations, Visit};
pub use solve::{Method, Outcome, Progress, SolveOptions, solve};
pub use validate::validate;
