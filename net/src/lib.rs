//! # duet-net
//!
//! The Zenoh glue every Duet agent shares. Keys come only from [`duet_protocol::Key`] and
//! `duet_protocol::keys::patterns`; payloads only through [`duet_protocol::codec`].
//!
//! - [`NetConfig`]: mode (peer, client, router), connect and listen endpoints, multicast
//!   scouting; from a TOML/JSON5 file or the [`NetArgs`] flags; documented defaults in
//!   [`DEFAULT_CONFIG_TOML`] (`--show-default-config`).
//! - [`open`]: a zenoh [`Session`] from a config.
//! - [`Publisher`] / [`put`]: typed, reliable publishing. [`Publisher::wait_matched`]
//!   before a first put that must arrive: zenoh drops a put that no known subscriber matches.
//! - [`Subscriber`]: typed receiving; undecodable samples are logged, counted and skipped.
//! - [`get`] / [`get_one`]: typed queries with a timeout; [`serve`] and [`LatestStore`]:
//!   queryables with typed replies (late joiners fetch stored state this way).
//! - [`Token`], [`LivelinessWatch`], [`alive`]: liveliness of agents.
//! - [`LocalNet`]: a loopback network (hub router on a free port, scouting off) for
//!   `duet demo`'s all-in-one process and for tests; [`testing::within`] bounds every await.
//!
//! ```no_run
//! # async fn t() -> Result<(), duet_net::NetError> {
//! use std::time::Duration;
//! use duet_net::{LocalNet, Publisher, Subscriber};
//! use duet_protocol::{Key, messages::TriggerEvent};
//!
//! let net = LocalNet::start().await?;
//! let (a, b) = (net.join().await?, net.join().await?);
//! let key = Key::BenchButton { bench: "bench-a".into(), device: "tool".into() };
//! let sub = Subscriber::<TriggerEvent>::declare(&b, &key).await?;
//! let mut publisher = Publisher::<TriggerEvent>::declare(&a, key.clone()).await?;
//! publisher.wait_matched(Duration::from_secs(5)).await?;
//! publisher.put(&TriggerEvent { session: "s".into(), t: 0.0, device: "tool".into(), pressed: true }).await?;
//! let got = sub.recv_timeout(Duration::from_secs(5)).await?;
//! assert_eq!(got.key, key);
//! # Ok(()) }
//! ```
//!
//! Zenoh needs a multi-threaded tokio runtime (`#[tokio::main]`,
//! `#[tokio::test(flavor = "multi_thread")]`).

#![cfg_attr(test, allow(clippy::unwrap_used))]

mod args;
mod config;
mod error;
mod liveliness;
mod local;
mod publish;
mod query;
mod session;
mod subscribe;
pub mod testing;

pub use args::NetArgs;
pub use config::{DEFAULT_CONFIG_TOML, Mode, NetConfig};
pub use error::NetError;
pub use liveliness::{LivelinessEvent, LivelinessWatch, Token, alive};
pub use local::{JOIN_TIMEOUT, LocalNet, free_port, wait_connected};
pub use publish::{Publisher, put};
pub use query::{LatestStore, Queryable, get, get_one, serve};
pub use session::{Topic, open};
pub use subscribe::{Received, SUBSCRIBER_CAPACITY, Subscriber, SubscriberStats};
pub use zenoh::Session;
