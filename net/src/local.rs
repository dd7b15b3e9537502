//! [`LocalNet`]: a Zenoh network inside one machine (or one process). A hub session in
//! router mode listens on a free loopback port with multicast scouting off; every agent
//! joins it with its own session. `duet demo` runs all roles in one process this way, the
//! tests use it as their loopback harness, and another process can join through
//! [`LocalNet::joiner_config`].

use std::time::Duration;

use zenoh::Session;

use crate::config::{Mode, NetConfig};
use crate::error::NetError;
use crate::session::open;

/// How long [`LocalNet::join`] waits for the new session to reach the hub.
pub const JOIN_TIMEOUT: Duration = Duration::from_secs(5);

/// A hub (router) on `tcp/127.0.0.1:<free port>` and the sessions that join it.
pub struct LocalNet {
    hub: Session,
    endpoint: String,
}

/// A TCP port that was free a moment ago on 127.0.0.1.
pub fn free_port() -> Result<u16, NetError> {
    let listener = std::net::TcpListener::bind("127.0.0.1:0").map_err(|e| NetError::Open {
        mode: "router".into(),
        detail: format!("no free loopback port: {e}"),
    })?;
    listener
        .local_addr()
        .map(|a| a.port())
        .map_err(|e| NetError::Open {
            mode: "router".into(),
            detail: format!("no free loopback port: {e}"),
        })
}

impl LocalNet {
    /// Starts the hub on a free loopback port (retrying when another process takes the
    /// port between the probe and the bind).
    pub async fn start() -> Result<LocalNet, NetError> {
        let mut last = None;
        for _ in 0..5 {
            let endpoint = format!("tcp/127.0.0.1:{}", free_port()?);
            let cfg = NetConfig::loopback(Mode::Router, vec![endpoint.clone()], vec![]);
            match open(&cfg).await {
                Ok(hub) => return Ok(LocalNet { hub, endpoint }),
                Err(e) => last = Some(e),
            }
        }
        Err(last.unwrap_or(NetError::Open {
            mode: "router".into(),
            detail: "no attempt made".into(),
        }))
    }

    /// The hub's endpoint (`tcp/127.0.0.1:PORT`).
    pub fn endpoint(&self) -> &str {
        &self.endpoint
    }

    /// The hub's own session (usable by an agent too).
    pub fn hub(&self) -> &Session {
        &self.hub
    }

    /// The config another process uses to join: `mode` connecting to the hub, loopback only.
    pub fn joiner_config(&self, mode: Mode) -> NetConfig {
        // peers and routers listen (loopback only, ephemeral port) so others may reach them
        // directly; a client never listens
        let listen = match mode {
            Mode::Peer | Mode::Router => vec!["tcp/127.0.0.1:0".to_string()],
            Mode::Client => vec![],
        };
        NetConfig::loopback(mode, listen, vec![self.endpoint.clone()])
    }

    /// Opens a new session (a client of the hub) and waits until it is connected.
    pub async fn join(&self) -> Result<Session, NetError> {
        self.join_as(Mode::Client).await
    }

    /// Opens a new session in `mode` connected to the hub and waits until the hub is seen.
    pub async fn join_as(&self, mode: Mode) -> Result<Session, NetError> {
        let session = open(&self.joiner_config(mode)).await?;
        wait_connected(&session, &self.endpoint, JOIN_TIMEOUT).await?;
        Ok(session)
    }
}

/// Waits until `session` has a router (or a peer) to talk to.
pub async fn wait_connected(
    session: &Session,
    endpoint: &str,
    timeout: Duration,
) -> Result<(), NetError> {
    let deadline = tokio::time::Instant::now() + timeout;
    loop {
        let routers = session.info().routers_zid().await.count();
        let peers = session.info().peers_zid().await.count();
        if routers + peers > 0 {
            return Ok(());
        }
        if tokio::time::Instant::now() >= deadline {
            return Err(NetError::Timeout {
                what: "a connection",
                key: endpoint.to_string(),
                timeout,
            });
        }
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
}
