//! STAAMS: simultaneous task allocation and motion scheduling for one or two arms.
//!
//! An [`Instance`] (arms with stations and travel times, OVC tasks, ordering constraints
//! with `max_gap`s, a clash oracle) is solved by [`solve`] for minimum makespan, anytime:
//! a constructive list schedule first, local search after, and for small instances a
//! branch and bound that proves optimality. Every answer carries a proven `lower_bound`.
//! [`validate`] re-checks any [`Schedule`] independently.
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
mod error;
mod exact;
mod explain;
mod export;
mod generate;
mod greedy;
mod ground;
mod instance;
mod local;
mod schedule;
mod solve;
mod timed;
mod validate;

pub use baselines::{Comparison, Strategy, compare};
pub use bounds::Bounds;
pub use clash::{ClashOracle, NoClash, Occupancy, PlanarClash, VertexClash, segment_distance};
pub use decode::{DecodeError, Evaluation, evaluate};
pub use error::StaamsError;
pub use explain::{check, topo_order};
pub use export::{export_instance, export_json};
pub use generate::{Generated, GeneratorConfig, generate};
pub use greedy::{Rule, construct};
pub use ground::{StationLayout, to_plan};
pub use instance::{
    ActionSpec, Arm, ArmId, HOME, Instance, InstanceBuilder, Location, LocationId, Precedence,
    Station, StationId, Task, TaskId, default_duration,
};
pub use schedule::{Entry, Schedule, Segment, Sequences, Visit};
pub use solve::{Method, Outcome, Progress, SolveOptions, solve};
pub use validate::validate;
