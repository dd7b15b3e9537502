//! The workcell agent.
//!
//! On start it serves its [`WorkcellDescription`](duet_protocol::messages::WorkcellDescription)
//! and [`DetectedFrames`](duet_protocol::messages::DetectedFrames) as queryables, declares its
//! liveliness token, subscribes to its arms' trajectories and fetches those already stored
//! (a late joiner runs a plan published before it started). Then, per plan:
//!
//! ```text
//! parts arriving ──▶ all arms of `arms` held ──▶ Verifying ──▶ Rejected (nothing moves)
//!                                                     └──────▶ Ready (start = now + delay)
//!                                                                └─▶ Executing ──▶ Done
//!                                                                        └──────▶ Fault (all arms stopped)
//! ```
//!
//! Executing streams one interpolated set-point per arm per control tick (250 Hz by
//! default) through the [`Limited`](crate::driver::Limited) wrapper, and publishes each
//! arm's measured `JointState` every tick. Any fault stops every arm: a driver error, a
//! limit, a tracking error beyond tolerance, a driver whose state stops advancing (a stalled
//! stream), or the loss of every planner seen alive when execution started (a lost link).
//!
//! With [`AgentOptions::state_dir`] the agent records every plan it starts moving and how
//! it ended ([`PlanRecord`], written atomically); a restarted agent runs none of them again
//! and reports one that was moving when it died as interrupted.

mod accept;
mod error;
mod exec;
mod run;
mod state;

pub use error::AgentError;
pub use run::{AgentHandle, AgentOptions, WorkcellAgent};
pub use state::PlanRecord;
