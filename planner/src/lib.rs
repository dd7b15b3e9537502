//! duet-planner (see ARCHITECTURE.md).

pub mod timescale;

pub use timescale::{
    FitMode, JointPath, Scaling, TimescaleError, estimate_duration, fit_to_duration, time_optimal,
};
