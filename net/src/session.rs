//! Opening a session, and [`Topic`]: what a subscription or query may name (a [`Key`], or a
//! wildcard from `duet_protocol::keys::patterns`).

use duet_protocol::Key;
use zenoh::Session;

use crate::config::NetConfig;
use crate::error::NetError;

/// Opens a zenoh session as `cfg` says. Needs a multi-threaded tokio runtime (zenoh's
/// blocking calls refuse tokio's current-thread scheduler).
pub async fn open(cfg: &NetConfig) -> Result<Session, NetError> {
    let zcfg = cfg.to_zenoh()?;
    let session = zenoh::open(zcfg).await.map_err(|e| NetError::Open {
        mode: cfg.mode.to_string(),
        detail: e.to_string(),
    })?;
    tracing::debug!(zid = %session.zid(), mode = %cfg.mode, connect = ?cfg.connect,
        listen = ?cfg.listen, "zenoh session open");
    Ok(session)
}

/// Something a subscriber, query or queryable can be declared on: one [`Key`] or a wildcard
/// pattern built by `duet_protocol::keys::patterns` (never a key formatted by hand).
pub trait Topic {
    /// The key expression.
    fn key_expr(&self) -> String;
}

impl Topic for Key {
    fn key_expr(&self) -> String {
        self.to_string()
    }
}

impl Topic for &Key {
    fn key_expr(&self) -> String {
        self.to_string()
    }
}

/// A pattern from `duet_protocol::keys::patterns`.
impl Topic for String {
    fn key_expr(&self) -> String {
        self.clone()
    }
}

/// A pattern from `duet_protocol::keys::patterns`.
impl Topic for &String {
    fn key_expr(&self) -> String {
        (*self).clone()
    }
}
