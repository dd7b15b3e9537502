//! duet-planner (see ARCHITECTURE.md).

pub mod staams;

pub use staams::{
    Instance, InstanceBuilder, Outcome, Schedule, SolveOptions, StaamsError, solve, validate,
};
