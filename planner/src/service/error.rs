//! The service's one error enum.

use thiserror::Error;

/// What went wrong in the planner service.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ServiceError {
    /// The redb store failed (open, read, write).
    #[error("store {path}: {detail}")]
    Store {
        /// Store file.
        path: String,
        /// What failed.
        detail: String,
    },
    /// A stored entry does not decode (the store was written by another build?).
    #[error("store {path}, table {table}, entry {entry}: {detail}")]
    Corrupt {
        /// Store file.
        path: String,
        /// Table.
        table: &'static str,
        /// Entry key.
        entry: String,
        /// The decoding error.
        detail: String,
    },
    /// Zenoh failed.
    #[error(transparent)]
    Net(#[from] duet_net::NetError),
    /// A job could not be carried out (`job` names it; `message` says what was wrong).
    #[error("job {job}: {message}")]
    Job {
        /// Job id.
        job: String,
        /// What was wrong.
        message: String,
    },
}
