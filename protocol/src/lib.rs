//! # duet-protocol
//!
//! Everything that crosses Zenoh between Duet's agents, and the formats of
//! `CONTRACTS.md` that other systems rely on:
//!
//! - [`geometry`]: [`Pose`], a `parent_from_child` transform (`p`, `q = [x, y, z, w]`).
//! - [`recording`]: the demonstration recording (CONTRACTS §1), [`Record`] per JSON line.
//! - [`problem`]: the compiled OVC problem (CONTRACTS §2).
//! - [`plan`]: the plan a workcell executes (CONTRACTS §3).
//! - [`messages`]: every wire message, each with a kind number.
//! - [`keys`]: the key expressions, defined once, with typed builders and parsers.
//! - [`codec`]: bincode 2 inside a versioned envelope.
//!
//! ```
//! use duet_protocol::{codec, keys::Key, messages::TriggerEvent};
//!
//! let key = Key::BenchButton { bench: "bench-a".into(), device: "tool".into() };
//! assert_eq!(key.to_string(), "duet/bench/bench-a/button/tool");
//! assert_eq!(Key::parse(&key.to_string()), Ok(key));
//!
//! let msg = TriggerEvent { session: "s1".into(), t: 3.2, device: "tool".into(), pressed: true };
//! let bytes = codec::encode(&msg).unwrap();
//! assert_eq!(codec::decode::<TriggerEvent>(&bytes).unwrap(), msg);
//! ```

pub mod codec;
pub mod geometry;
pub mod keys;
mod legacy;
pub mod messages;
pub mod plan;
pub mod problem;
pub mod recording;

pub use codec::{CodecError, WireMessage, decode, encode};
pub use geometry::Pose;
pub use keys::{Key, KeyError};
pub use plan::{Plan, ScheduledAction, Trajectory, TrajectoryPoint};
pub use problem::{
    Action, Constraint, FrameDef, LocationDef, Ovc, Problem, StorageDef, TemplateDef,
};
pub use recording::{Record, Recording};
