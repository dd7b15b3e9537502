//! # duet-planner
//!
//! The planner of Duet (see ARCHITECTURE.md):
//!
//! - [`language`]: speech and demonstration to a robot-agnostic OVC problem (grammar, lexicon,
//!   alignment of `here`s, the `.ovc` text form);
//! - [`staams`]: allocation, ordering and timing of the tasks on one or two arms without
//!   collisions, minimum makespan with a proven lower bound, baselines, Gantt charts;
//! - `service` (feature `service`): the planner service over Zenoh with its redb store;
//! - [`plan`]: the single entry point, problem + workcell → plan with trajectories, and
//!   the independent plan validator;
//! - [`timescale`]: time-optimal and slot-fitting time-scaling of joint paths (clarabel).

pub mod language;
pub mod plan;
pub mod planner_trait;
#[cfg(feature = "service")]
pub mod service;
pub mod staams;
pub mod timescale;

pub use language::{Language, LanguageError, Session, SessionOptions, UtteranceEffect, compile};
pub use staams::{
    Instance, InstanceBuilder, Outcome, Schedule, SolveOptions, StaamsError, solve, validate,
};
pub use timescale::{
    FitMode, JointPath, Scaling, TimescaleError, estimate_duration, fit_to_duration, time_optimal,
};
