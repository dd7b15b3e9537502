//! The one error enum of `duet-net`.

use std::path::PathBuf;
use std::time::Duration;

use duet_protocol::CodecError;
use thiserror::Error;

/// What went wrong in the network layer. Every variant names the key (or file) involved.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum NetError {
    /// A net config file could not be read or parsed.
    #[error("net config {path}: {detail}")]
    ConfigFile {
        /// The file.
        path: PathBuf,
        /// What was wrong (with line and field when the parser gave them).
        detail: String,
    },
    /// A config value zenoh does not accept (an endpoint that does not parse, …).
    #[error("net config field `{field}`: {detail}")]
    Config {
        /// The field (`connect`, `listen`, `mode`, …).
        field: &'static str,
        /// What zenoh said.
        detail: String,
    },
    /// The zenoh session could not be opened.
    #[error("cannot open zenoh session ({mode}): {detail}")]
    Open {
        /// Mode asked for.
        mode: String,
        /// What zenoh said.
        detail: String,
    },
    /// Declaring a publisher, subscriber, queryable or token failed.
    #[error("cannot declare {what} on `{key}`: {detail}")]
    Declare {
        /// `publisher`, `subscriber`, `queryable`, `liveliness token`, …
        what: &'static str,
        /// Key expression.
        key: String,
        /// What zenoh said.
        detail: String,
    },
    /// A message could not be encoded.
    #[error("cannot encode message for `{key}`: {source}")]
    Encode {
        /// Key it was for.
        key: String,
        /// Codec error.
        source: CodecError,
    },
    /// A received message did not decode.
    #[error("undecodable message on `{key}`: {source}")]
    Decode {
        /// Key it came from.
        key: String,
        /// Codec error.
        source: CodecError,
    },
    /// A put failed.
    #[error("cannot publish on `{key}`: {detail}")]
    Put {
        /// Key.
        key: String,
        /// What zenoh said.
        detail: String,
    },
    /// A query failed to start.
    #[error("query `{key}` failed: {detail}")]
    Query {
        /// Selector.
        key: String,
        /// What zenoh said.
        detail: String,
    },
    /// A queryable answered with an error.
    #[error("query `{key}` answered with an error: {detail}")]
    ReplyError {
        /// Selector.
        key: String,
        /// The error payload, as text.
        detail: String,
    },
    /// A query got no (decodable) reply.
    #[error("query `{key}` got no reply within {timeout:?}")]
    NoReply {
        /// Selector.
        key: String,
        /// How long it waited.
        timeout: Duration,
    },
    /// Something did not happen in time.
    #[error("timed out after {timeout:?} waiting for {what} on `{key}`")]
    Timeout {
        /// What was awaited (`a matching subscriber`, …).
        what: &'static str,
        /// Key expression.
        key: String,
        /// How long it waited.
        timeout: Duration,
    },
    /// The session (or the entity's channel) is closed.
    #[error("`{key}`: {what} is closed")]
    Closed {
        /// `subscriber`, `session`, …
        what: &'static str,
        /// Key expression.
        key: String,
    },
}
