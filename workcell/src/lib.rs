//! # duet-workcell
//!
//! The workcell agent: it tells the fleet what this workcell is, receives its arms'
//! trajectories over Zenoh, checks them itself, and executes them on the arms.
//!
//! - [`driver`]: the [`ArmDriver`](driver::ArmDriver) trait (what a real controller
//!   implements), the simulated arm [`SimArm`](driver::SimArm) with fault injection, and the
//!   safety wrapper [`Limited`](driver::Limited) (joint position and speed limits, in front
//!   of every driver).
//! - [`cell`]: the parts of the workcell file the agent needs ([`load_cell`]).
//! - [`verify`]: independent checks of a plan before anything moves.
//! - [`agent`]: [`WorkcellAgent::start`]: description and detected frames as queryables,
//!   liveliness token, trajectories (live and stored), one agreed start for all arms,
//!   joint states at the control rate, execution status, stop-all on any fault or lost link.
//!
//! Not yet here: collision checking of received motions (it needs `duet_robots`' model;
//! the limit, timing and start-state checks are done).

pub mod agent;
pub mod cell;
pub mod driver;
mod sample;
pub mod verify;

pub use agent::{AgentError, AgentHandle, AgentOptions, WorkcellAgent};
pub use cell::{ArmConfig, CellConfig, load_cell, parse_cell};
pub use sample::{end_time, sample};
