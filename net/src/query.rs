//! Typed queries: [`get`] / [`get_one`] with a timeout, and queryables that answer with typed
//! replies: [`serve`] (a closure computes the answers) and [`LatestStore`] (the latest
//! message per key, what a late joiner fetches).

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use duet_protocol::{Key, WireMessage, codec};
use zenoh::key_expr::KeyExpr;
use zenoh::query::{ConsolidationMode, Query};
use zenoh::{Session, Wait};

use crate::error::NetError;
use crate::session::Topic;
use crate::subscribe::{Received, decode_sample};

/// Extra time given to the reply channel beyond zenoh's own query timeout.
const GET_SLACK: Duration = Duration::from_millis(500);

/// Queries `topic` and collects every decodable reply that arrives within `timeout`.
/// Undecodable replies are logged and skipped; when only error replies came, the first one is
/// returned as [`NetError::ReplyError`]. No reply at all is `Ok(vec![])`.
pub async fn get<T: WireMessage>(
    session: &Session,
    topic: impl Topic,
    timeout: Duration,
) -> Result<Vec<Received<T>>, NetError> {
    let key = topic.key_expr();
    // every reply counts: zenoh's default keeps only the latest per key, and a bench log
    // answers with one `SessionLog` per session, all at one key
    let replies = session
        .get(key.clone())
        .consolidation(ConsolidationMode::None)
        .timeout(timeout)
        .await
        .map_err(|e| NetError::Query {
            key: key.clone(),
            detail: e.to_string(),
        })?;
    let mut out = Vec::new();
    let mut first_error = None;
    let collect = async {
        while let Ok(reply) = replies.recv_async().await {
            match reply.result() {
                Ok(sample) => match decode_sample(sample, codec::decode::<T>) {
                    Ok(r) => out.push(r),
                    Err(e) => tracing::warn!(query = %key, error = %e, "skipping a bad reply"),
                },
                Err(err) => {
                    let detail = String::from_utf8_lossy(&err.payload().to_bytes()).into_owned();
                    tracing::debug!(query = %key, error = %detail, "error reply");
                    first_error.get_or_insert(detail);
                }
            }
        }
    };
    // zenoh closes the channel at its timeout; this outer one only guards against a hang.
    let _ = tokio::time::timeout(timeout + GET_SLACK, collect).await;
    if out.is_empty() {
        if let Some(detail) = first_error {
            return Err(NetError::ReplyError { key, detail });
        }
    }
    Ok(out)
}

/// Queries one key and returns its message: [`NetError::NoReply`] when nothing answered
/// within `timeout`. A query that reaches no queryable yet (its declaration has not
/// propagated, or the server is still starting) is asked again every
/// [`GET_ONE_RETRY`] until `timeout`. With several answers, the first one decoded wins.
pub async fn get_one<T: WireMessage>(
    session: &Session,
    key: &Key,
    timeout: Duration,
) -> Result<T, NetError> {
    let deadline = tokio::time::Instant::now() + timeout;
    loop {
        let left = deadline.saturating_duration_since(tokio::time::Instant::now());
        let mut all = get::<T>(session, key, left.max(Duration::from_millis(1))).await?;
        if !all.is_empty() {
            return Ok(all.swap_remove(0).msg);
        }
        if tokio::time::Instant::now() + GET_ONE_RETRY >= deadline {
            return Err(NetError::NoReply {
                key: key.to_string(),
                timeout,
            });
        }
        tokio::time::sleep(GET_ONE_RETRY).await;
    }
}

/// Pause between the attempts of [`get_one`].
pub const GET_ONE_RETRY: Duration = Duration::from_millis(50);

/// A declared queryable; answering stops when it is dropped.
pub struct Queryable {
    _inner: zenoh::query::Queryable<()>,
    key_expr: String,
}

impl Queryable {
    /// The key expression it answers on.
    pub fn key_expr(&self) -> &str {
        &self.key_expr
    }
}

/// Answers queries on `topic` with typed messages: `answer` receives the query's key
/// expression and returns `(key, message)` pairs (replies on keys the query does not
/// intersect are skipped) or an error text, sent as an error reply.
pub async fn serve<T, F>(
    session: &Session,
    topic: impl Topic,
    answer: F,
) -> Result<Queryable, NetError>
where
    T: WireMessage,
    F: Fn(&str) -> Result<Vec<(Key, T)>, String> + Send + Sync + 'static,
{
    serve_bytes(session, topic.key_expr(), move |q| {
        let pairs = answer(q)?;
        let mut out = Vec::with_capacity(pairs.len());
        for (key, msg) in pairs {
            match codec::encode(&msg) {
                Ok(bytes) => out.push((key.to_string(), bytes)),
                Err(e) => tracing::error!(key = %key, error = %e, "cannot encode a reply"),
            }
        }
        Ok(out)
    })
    .await
}

async fn serve_bytes<F>(
    session: &Session,
    key_expr: String,
    answer: F,
) -> Result<Queryable, NetError>
where
    F: Fn(&str) -> Result<Vec<(String, Vec<u8>)>, String> + Send + Sync + 'static,
{
    let ke = key_expr.clone();
    let inner = session
        .declare_queryable(key_expr.clone())
        .callback(move |query: Query| reply_to(&query, &ke, &answer))
        .await
        .map_err(|e| NetError::Declare {
            what: "queryable",
            key: key_expr.clone(),
            detail: e.to_string(),
        })?;
    Ok(Queryable {
        _inner: inner,
        key_expr,
    })
}

fn reply_to<F>(query: &Query, served: &str, answer: &F)
where
    F: Fn(&str) -> Result<Vec<(String, Vec<u8>)>, String>,
{
    let asked = query.key_expr().as_str().to_string();
    match answer(&asked) {
        Ok(replies) => {
            for (key, bytes) in replies {
                let intersects = KeyExpr::try_from(key.as_str())
                    .map(|k| query.key_expr().intersects(&k))
                    .unwrap_or(false);
                if !intersects {
                    continue;
                }
                if let Err(e) = query.reply(key.clone(), bytes).wait() {
                    tracing::warn!(queryable = %served, key = %key, error = %e, "reply failed");
                }
            }
        }
        Err(detail) => {
            if let Err(e) = query.reply_err(detail).wait() {
                tracing::warn!(queryable = %served, error = %e, "error reply failed");
            }
        }
    }
}

/// The latest message per key, kept in memory and served by a queryable: what a publisher
/// of stored state (a plan's trajectories, a workcell description) puts beside its
/// publications so a late joiner can `get` them. Cloning shares the store.
#[derive(Clone, Default)]
pub struct LatestStore {
    entries: Arc<Mutex<BTreeMap<Key, Vec<u8>>>>,
}

impl LatestStore {
    /// An empty store.
    pub fn new() -> Self {
        Self::default()
    }

    /// Stores (or replaces) the message at `key`.
    pub fn insert<T: WireMessage>(&self, key: Key, msg: &T) -> Result<(), NetError> {
        let bytes = codec::encode(msg).map_err(|source| NetError::Encode {
            key: key.to_string(),
            source,
        })?;
        self.lock().insert(key, bytes);
        Ok(())
    }

    /// Forgets the message at `key`; true when there was one.
    pub fn remove(&self, key: &Key) -> bool {
        self.lock().remove(key).is_some()
    }

    /// Number of keys held.
    pub fn len(&self) -> usize {
        self.lock().len()
    }

    /// True when nothing is held.
    pub fn is_empty(&self) -> bool {
        self.lock().is_empty()
    }

    /// Answers queries on `topic` from the store (each held key the query intersects).
    pub async fn serve(&self, session: &Session, topic: impl Topic) -> Result<Queryable, NetError> {
        let store = self.clone();
        serve_bytes(session, topic.key_expr(), move |_| {
            Ok(store
                .lock()
                .iter()
                .map(|(k, v)| (k.to_string(), v.clone()))
                .collect())
        })
        .await
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, BTreeMap<Key, Vec<u8>>> {
        // A panic while holding the lock leaves a consistent map (single insert/remove).
        self.entries.lock().unwrap_or_else(|p| p.into_inner())
    }
}
