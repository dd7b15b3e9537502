//! # duet-workcell
//!
//! The workcell agent: it tells the fleet what this workcell is, receives its arms'
//! trajectories over Zenoh, checks them itself, and executes them on the arms.
//!
//! - [`driver`]: the [`ArmDriver`](driver::ArmDriver) trait (what a real controller
//!   implements), the simulated arm [`SimArm`](driver::SimArm) with fault injection, and the
//!   safety wrapper [`Limited`](driver::Limited) (joint position and speed limits, in front
//!   of every driver).
//! - [`cell`]: the workcell, read by `duet_robots::Workcell` (the fleet's one format), with
//!   what the agent needs at hand ([`load_cell`]).
//! - [`verify`]: independent checks of a plan before anything moves: limits
//!   (`duet_robots::trajectory_check`), start state, workcell and arm set, and collisions
//!   (self, environment, arm–arm) sampled on the plan's common clock.
//! - [`agent`]: [`WorkcellAgent::start`]: description and detected frames as queryables,
//!   liveliness token, trajectories (live and stored), one agreed start for all arms,
//!   joint states at the control rate, execution status, stop-all on any fault or lost link.

pub mod agent;
pub mod cell;
pub mod driver;
mod sample;
pub mod verify;

pub use agent::{AgentError, AgentHandle, AgentOptions, PlanRecord, WorkcellAgent};
pub use cell::{ArmConfig, CellConfig, load_cell, parse_cell};
pub use sample::{end_time, sample};
pub use verify::VerifyOptions;
