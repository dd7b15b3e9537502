//! Typed publishing: [`put`] for a one-off message, [`Publisher`] for a stream on one key,
//! with [`Publisher::wait_matched`] for the first put.
//!
//! Zenoh routes a put to the subscribers it knows of *at that moment*: on a fresh session
//! (or a fresh publisher) the remote subscribers' declarations may not have arrived yet, and
//! the put is silently dropped. Wait until the publisher matches before the first put of
//! anything that must arrive (a session begin, a trajectory).

use std::marker::PhantomData;
use std::time::Duration;

use duet_protocol::{Key, WireMessage, codec};
use zenoh::Session;
use zenoh::qos::CongestionControl;

use crate::error::NetError;

/// How often [`Publisher::wait_matched`] re-checks the matching status.
const MATCH_POLL: Duration = Duration::from_millis(2);

/// Publishes one message at `key` (reliable: blocks rather than drops under congestion).
/// For repeated messages on one key, declare a [`Publisher`].
pub async fn put<T: WireMessage>(session: &Session, key: &Key, msg: &T) -> Result<(), NetError> {
    let k = key.to_string();
    let bytes = codec::encode(msg).map_err(|source| NetError::Encode {
        key: k.clone(),
        source,
    })?;
    session
        .put(k.clone(), bytes)
        .congestion_control(CongestionControl::Block)
        .await
        .map_err(|e| NetError::Put {
            key: k,
            detail: e.to_string(),
        })
}

/// A typed publisher of `T` on one [`Key`]. Reliable: a put waits rather than drops when the
/// network is congested.
pub struct Publisher<T: WireMessage> {
    inner: zenoh::pubsub::Publisher<'static>,
    key: Key,
    key_str: String,
    last_len: usize,
    _t: PhantomData<fn(&T)>,
}

impl<T: WireMessage> Publisher<T> {
    /// Declares a publisher at `key`.
    pub async fn declare(session: &Session, key: Key) -> Result<Self, NetError> {
        let key_str = key.to_string();
        let inner = session
            .declare_publisher(key_str.clone())
            .congestion_control(CongestionControl::Block)
            .await
            .map_err(|e| NetError::Declare {
                what: "publisher",
                key: key_str.clone(),
                detail: e.to_string(),
            })?;
        Ok(Publisher {
            inner,
            key,
            key_str,
            last_len: 64,
            _t: PhantomData,
        })
    }

    /// The key it publishes at.
    pub fn key(&self) -> &Key {
        &self.key
    }

    /// True when at least one subscriber matching the key is known right now.
    pub async fn is_matched(&self) -> Result<bool, NetError> {
        self.inner
            .matching_status()
            .await
            .map(|s| s.matching())
            .map_err(|e| NetError::Put {
                key: self.key_str.clone(),
                detail: format!("matching status: {e}"),
            })
    }

    /// Waits until at least one subscriber matches, or fails after `timeout`.
    pub async fn wait_matched(&self, timeout: Duration) -> Result<(), NetError> {
        let deadline = tokio::time::Instant::now() + timeout;
        loop {
            if self.is_matched().await? {
                return Ok(());
            }
            if tokio::time::Instant::now() >= deadline {
                return Err(NetError::Timeout {
                    what: "a matching subscriber",
                    key: self.key_str.clone(),
                    timeout,
                });
            }
            tokio::time::sleep(MATCH_POLL).await;
        }
    }

    /// Publishes one message.
    pub async fn put(&mut self, msg: &T) -> Result<(), NetError> {
        // zenoh takes the buffer; start the next one at the last message's size.
        let mut buf = Vec::with_capacity(self.last_len);
        codec::encode_into(msg, &mut buf).map_err(|source| NetError::Encode {
            key: self.key_str.clone(),
            source,
        })?;
        self.last_len = buf.len();
        self.inner.put(buf).await.map_err(|e| NetError::Put {
            key: self.key_str.clone(),
            detail: e.to_string(),
        })
    }
}
