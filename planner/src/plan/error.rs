//! Errors of the planning pipeline.

use crate::staams::StaamsError;

/// Why a problem could not be planned (or a plan failed validation).
#[derive(Debug, Clone, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
    /// Grounding or solving failed (unreachable location, infeasible constraints, ...).
    #[error(transparent)]
    Staams(#[from] StaamsError),
    /// Time-scaling a path failed.
    #[error("arm `{arm}`, {what}: time-scaling failed: {reason}")]
    Timescale {
        /// Arm name.
        arm: String,
        /// Which motion.
        what: String,
        /// The time-scaling error.
        reason: String,
    },
    /// Travel slots still too short after re-solving.
    #[error(
        "after {rounds} rounds {remaining} travel slots are still shorter than their scaled paths"
    )]
    Slots {
        /// Rounds done.
        rounds: usize,
        /// Travels still too short.
        remaining: usize,
    },
    /// The independent validator rejected a plan.
    #[error("plan invalid: {what} (at {time:.3} s): {reason}")]
    Invalid {
        /// What was checked (`arm left`, `ovc o1 action 0`, `constraint o1 -> o2`).
        what: String,
        /// When (s).
        time: f64,
        /// Why.
        reason: String,
    },
}
