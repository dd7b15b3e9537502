//! The bench agent's error enum.

use duet_net::NetError;
use thiserror::Error;

/// What stopped a replay or a live session.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum AgentError {
    /// The network layer failed (the key is in the inner error).
    #[error(transparent)]
    Net(#[from] NetError),
    /// A replay speed that is not a positive number.
    #[error("replay speed {speed} is not a positive finite number")]
    BadSpeed {
        /// The speed given.
        speed: f64,
    },
    /// The recording has no header line (no bench name).
    #[error("recording has no header: the bench name is unknown")]
    NoHeader,
    /// Nobody subscribed to the bench's keys in time (no planner is running).
    #[error("no subscriber on `{key}` after {seconds} s: is a planner running?")]
    NoSubscriber {
        /// The key.
        key: String,
        /// Seconds waited.
        seconds: f64,
    },
    /// Reading the live input failed.
    #[error("reading live input (line {line}): {detail}")]
    Input {
        /// Line number (1-based).
        line: usize,
        /// What failed.
        detail: String,
    },
}
