//! Liveliness: a [`Token`] says "this agent is up" at a key (a workcell's `alive` key, a
//! planner's); a [`LivelinessWatch`] follows tokens appearing and vanishing (a vanished
//! token is a lost agent or a lost link); [`alive`] asks once.

use std::time::Duration;

use duet_protocol::Key;
use zenoh::Session;
use zenoh::handlers::{FifoChannel, FifoChannelHandler};
use zenoh::sample::{Sample, SampleKind};

use crate::error::NetError;
use crate::session::Topic;

/// A declared liveliness token; the agent counts as gone when it is dropped (or its
/// session closes or loses its link).
pub struct Token {
    _inner: zenoh::liveliness::LivelinessToken,
    key: Key,
}

impl Token {
    /// Declares a token at `key`.
    pub async fn declare(session: &Session, key: Key) -> Result<Token, NetError> {
        let inner = session
            .liveliness()
            .declare_token(key.to_string())
            .await
            .map_err(|e| NetError::Declare {
                what: "liveliness token",
                key: key.to_string(),
                detail: e.to_string(),
            })?;
        Ok(Token { _inner: inner, key })
    }

    /// Its key.
    pub fn key(&self) -> &Key {
        &self.key
    }
}

/// A token appeared (`alive`) or vanished.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LivelinessEvent {
    /// The token's key.
    pub key: Key,
    /// True when it appeared.
    pub alive: bool,
}

/// Follows the tokens on a topic, starting with those already alive.
pub struct LivelinessWatch {
    inner: zenoh::pubsub::Subscriber<FifoChannelHandler<Sample>>,
    key_expr: String,
}

impl LivelinessWatch {
    /// Watches `topic` (tokens present now are reported first, as `alive`).
    pub async fn declare(session: &Session, topic: impl Topic) -> Result<Self, NetError> {
        let key_expr = topic.key_expr();
        let inner = session
            .liveliness()
            .declare_subscriber(key_expr.clone())
            .history(true)
            .with(FifoChannel::new(256))
            .await
            .map_err(|e| NetError::Declare {
                what: "liveliness subscriber",
                key: key_expr.clone(),
                detail: e.to_string(),
            })?;
        Ok(LivelinessWatch { inner, key_expr })
    }

    /// The next event; tokens on keys that do not parse are logged and skipped.
    /// Cancel-safe.
    pub async fn recv(&self) -> Result<LivelinessEvent, NetError> {
        loop {
            let sample = self
                .inner
                .recv_async()
                .await
                .map_err(|_| NetError::Closed {
                    what: "liveliness subscriber",
                    key: self.key_expr.clone(),
                })?;
            match Key::parse(sample.key_expr().as_str()) {
                Ok(key) => {
                    return Ok(LivelinessEvent {
                        key,
                        alive: sample.kind() == SampleKind::Put,
                    });
                }
                Err(e) => tracing::warn!(watch = %self.key_expr, error = %e, "foreign token"),
            }
        }
    }

    /// [`LivelinessWatch::recv`] with a deadline.
    pub async fn recv_timeout(&self, timeout: Duration) -> Result<LivelinessEvent, NetError> {
        tokio::time::timeout(timeout, self.recv())
            .await
            .map_err(|_| NetError::Timeout {
                what: "a liveliness change",
                key: self.key_expr.clone(),
                timeout,
            })?
    }
}

/// The keys of the tokens alive on `topic` now (asks the network once: a token declared a
/// moment ago elsewhere may not be seen yet; follow changes with a [`LivelinessWatch`]).
pub async fn alive(
    session: &Session,
    topic: impl Topic,
    timeout: Duration,
) -> Result<Vec<Key>, NetError> {
    let key_expr = topic.key_expr();
    let replies = session
        .liveliness()
        .get(key_expr.clone())
        .timeout(timeout)
        .await
        .map_err(|e| NetError::Query {
            key: key_expr.clone(),
            detail: e.to_string(),
        })?;
    let mut out = Vec::new();
    let collect = async {
        while let Ok(reply) = replies.recv_async().await {
            match reply.result() {
                Ok(sample) => match Key::parse(sample.key_expr().as_str()) {
                    Ok(key) => out.push(key),
                    Err(e) => tracing::warn!(query = %key_expr, error = %e, "foreign token"),
                },
                Err(e) => tracing::warn!(query = %key_expr, error = ?e, "liveliness error reply"),
            }
        }
    };
    let _ = tokio::time::timeout(timeout + Duration::from_millis(500), collect).await;
    out.sort();
    out.dedup();
    Ok(out)
}
