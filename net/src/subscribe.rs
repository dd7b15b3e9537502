//! Typed subscribing: [`Subscriber<T>`] decodes every sample into `T` (or [`AnyMessage`] for a
//! key with several message kinds, like a bench's `session` key). A sample that does not
//! decode, or arrives on a key that is not a Duet key, is logged (`warn`) and counted, never
//! a panic and never the end of the stream.

use std::marker::PhantomData;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use duet_protocol::messages::AnyMessage;
use duet_protocol::{CodecError, Key, WireMessage, codec};
use zenoh::Session;
use zenoh::handlers::{FifoChannel, FifoChannelHandler};
use zenoh::sample::{Sample, SampleKind};

use crate::error::NetError;
use crate::session::Topic;

/// Samples buffered per subscriber before zenoh applies back-pressure (nothing is dropped).
pub const SUBSCRIBER_CAPACITY: usize = 4096;

/// A decoded message and the key it arrived on.
#[derive(Debug, Clone, PartialEq)]
pub struct Received<M> {
    /// The key, parsed.
    pub key: Key,
    /// The message.
    pub msg: M,
}

/// Counters of one subscriber (shared, so a monitor can read them while a task receives).
#[derive(Debug, Default)]
pub struct SubscriberStats {
    received: AtomicU64,
    decode_errors: AtomicU64,
}

impl SubscriberStats {
    /// Messages delivered decoded.
    pub fn received(&self) -> u64 {
        self.received.load(Ordering::Relaxed)
    }
    /// Samples dropped because they did not decode (or their key did not parse).
    pub fn decode_errors(&self) -> u64 {
        self.decode_errors.load(Ordering::Relaxed)
    }
}

type DecodeFn<M> = fn(&[u8]) -> Result<M, CodecError>;

/// A typed subscriber on a [`Topic`].
pub struct Subscriber<M> {
    inner: zenoh::pubsub::Subscriber<FifoChannelHandler<Sample>>,
    key_expr: String,
    decode: DecodeFn<M>,
    stats: Arc<SubscriberStats>,
    _m: PhantomData<fn() -> M>,
}

impl<T: WireMessage> Subscriber<T> {
    /// Subscribes to messages of type `T` on `topic`.
    pub async fn declare(session: &Session, topic: impl Topic) -> Result<Self, NetError> {
        declare_with(session, topic.key_expr(), codec::decode::<T>).await
    }
}

impl Subscriber<AnyMessage> {
    /// Subscribes to every Duet message kind on `topic` (dispatch on the [`AnyMessage`]).
    pub async fn declare_any(session: &Session, topic: impl Topic) -> Result<Self, NetError> {
        declare_with(session, topic.key_expr(), AnyMessage::decode).await
    }
}

async fn declare_with<M>(
    session: &Session,
    key_expr: String,
    decode: DecodeFn<M>,
) -> Result<Subscriber<M>, NetError> {
    let inner = session
        .declare_subscriber(key_expr.clone())
        .with(FifoChannel::new(SUBSCRIBER_CAPACITY))
        .await
        .map_err(|e| NetError::Declare {
            what: "subscriber",
            key: key_expr.clone(),
            detail: e.to_string(),
        })?;
    Ok(Subscriber {
        inner,
        key_expr,
        decode,
        stats: Arc::default(),
        _m: PhantomData,
    })
}

impl<M> Subscriber<M> {
    /// The key expression subscribed to.
    pub fn key_expr(&self) -> &str {
        &self.key_expr
    }

    /// Counters (received, decode errors).
    pub fn stats(&self) -> Arc<SubscriberStats> {
        Arc::clone(&self.stats)
    }

    /// Samples dropped so far because they did not decode.
    pub fn decode_errors(&self) -> u64 {
        self.stats.decode_errors()
    }

    /// The next decodable message. Undecodable samples are logged, counted and skipped.
    /// Cancel-safe (use it in `tokio::select!`). Fails only when the subscriber is closed.
    pub async fn recv(&self) -> Result<Received<M>, NetError> {
        loop {
            let sample = self
                .inner
                .recv_async()
                .await
                .map_err(|_| NetError::Closed {
                    what: "subscriber",
                    key: self.key_expr.clone(),
                })?;
            if let Some(r) = self.accept(&sample) {
                return Ok(r);
            }
        }
    }

    /// [`Subscriber::recv`] with a deadline: `NetError::Timeout` when nothing decodable came.
    pub async fn recv_timeout(&self, timeout: Duration) -> Result<Received<M>, NetError> {
        tokio::time::timeout(timeout, self.recv())
            .await
            .map_err(|_| NetError::Timeout {
                what: "a message",
                key: self.key_expr.clone(),
                timeout,
            })?
    }

    /// A message already received, if any (never waits).
    pub fn try_recv(&self) -> Option<Received<M>> {
        while let Ok(Some(sample)) = self.inner.try_recv() {
            if let Some(r) = self.accept(&sample) {
                return Some(r);
            }
        }
        None
    }

    fn accept(&self, sample: &Sample) -> Option<Received<M>> {
        if sample.kind() == SampleKind::Delete {
            tracing::debug!(key = %sample.key_expr(), "ignoring a delete");
            return None;
        }
        match decode_sample(sample, self.decode) {
            Ok(r) => {
                self.stats.received.fetch_add(1, Ordering::Relaxed);
                Some(r)
            }
            Err(e) => {
                let n = self.stats.decode_errors.fetch_add(1, Ordering::Relaxed) + 1;
                tracing::warn!(subscription = %self.key_expr, error = %e, dropped = n,
                    "dropping an undecodable sample");
                None
            }
        }
    }
}

/// Decodes one sample: key parsed as a [`Key`], payload with `decode`.
pub(crate) fn decode_sample<M>(
    sample: &Sample,
    decode: DecodeFn<M>,
) -> Result<Received<M>, NetError> {
    let key_str = sample.key_expr().as_str();
    let key = Key::parse(key_str).map_err(|e| NetError::Decode {
        key: key_str.to_string(),
        source: CodecError::Payload {
            kind: "key",
            detail: e.to_string(),
        },
    })?;
    let bytes = sample.payload().to_bytes();
    let msg = decode(&bytes).map_err(|source| NetError::Decode {
        key: key_str.to_string(),
        source,
    })?;
    Ok(Received { key, msg })
}
