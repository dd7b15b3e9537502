use std::path::PathBuf;

use thiserror::Error;

/// What is wrong with a recording, and where.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum RecordingError {
    /// The file could not be opened, read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// A line is not valid JSON.
    #[error("{path}:{line}: bad JSON: {detail}")]
    BadJson {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What the JSON parser said.
        detail: String,
    },
    /// A line lacks `type`, or names an unknown one.
    #[error("{path}:{line}: {detail}")]
    BadType {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong with `type`.
        detail: String,
    },
    /// A field is missing, has the wrong type or an invalid value.
    #[error("{path}:{line}: {kind} record, field `{field}`: {detail}")]
    BadField {
        /// The file.
        path: PathBuf,
        /// 1-based line number (for MCAP: the message's index, 1-based).
        line: usize,
        /// The record type.
        kind: String,
        /// Path of the field (`pose.p`, `words[2].t0`).
        field: String,
        /// What is wrong.
        detail: String,
    },
    /// Time went backwards.
    #[error("{path}:{line}: time goes backwards: t = {t} after t = {previous}")]
    TimeBackwards {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// The record's time.
        t: f64,
        /// The previous record's time.
        previous: f64,
    },
    /// The header line is missing, or appears again later.
    #[error("{path}:{line}: {detail}")]
    Header {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        detail: String,
    },
    /// The MCAP container itself is malformed.
    #[error("{path}: not a readable MCAP file: {detail}")]
    Mcap {
        /// The file.
        path: PathBuf,
        /// What the MCAP reader said.
        detail: String,
    },
    /// The file's extension does not say which format it is.
    #[error("{path}: unknown recording format (expected a .jsonl or .mcap file)")]
    UnknownFormat {
        /// The file.
        path: PathBuf,
    },
}
