//! The workcell agent's error enum.

use duet_net::NetError;
use thiserror::Error;

use crate::driver::DriverError;

/// What stopped the agent (a refused plan or a fault during execution is not an error of
/// the agent: it is published as an `ExecutionStatus`).
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum AgentError {
    /// The workcell file is unreadable or wrong at `key`.
    #[error("workcell file {file}: {key}: {detail}")]
    Config {
        /// File path.
        file: String,
        /// Key path in the file (`arms[0].home`), empty for the whole file.
        key: String,
        /// What is wrong.
        detail: String,
    },
    /// The network layer failed.
    #[error(transparent)]
    Net(#[from] NetError),
    /// An arm of the workcell has no driver, or a driver has no arm.
    #[error("arm `{arm}`: {detail}")]
    Drivers {
        /// Arm name.
        arm: String,
        /// What is wrong.
        detail: String,
    },
    /// A driver failed outside of an execution (at start).
    #[error(transparent)]
    Driver(#[from] DriverError),
    /// The workcell model (file, URDFs) is invalid; the error names file and key.
    #[error(transparent)]
    Model(#[from] duet_robots::RobotsError),
    /// The agent's state file cannot be read or written.
    #[error("state file {path}: {detail}")]
    State {
        /// The file.
        path: String,
        /// What failed.
        detail: String,
    },
}
