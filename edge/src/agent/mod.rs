//! The bench agent: publishes a teaching session over Zenoh exactly as a live bench does,
//! and shows the planner's feedback for each utterance.
//!
//! A session on the wire, all keys from [`duet_protocol::Key`] for bench `B`:
//!
//! ```text
//! SessionBegin            duet/bench/B/session        first
//! StaticFrame per frame   duet/bench/B/frame/NAME     at its time
//! ToolPose (~60 Hz)       duet/bench/B/pose/DEVICE    at its time, seq per device
//! TriggerEvent            duet/bench/B/button/DEVICE  at its time
//! Utterance (seq, words)  duet/bench/B/speech         when it ends (as speech-to-text does)
//! SessionEnd              duet/bench/B/session        last, with the utterance count
//! Feedback                duet/bench/B/feedback       from the planner, one per utterance
//! ```
//!
//! [`replay()`] plays a [`Recording`](duet_protocol::Recording) in real time (or faster);
//! [`live()`] takes utterances typed on a line input (stdin) while the tracker publishes the
//! poses itself.

mod error;
mod feedback;
mod live;
mod publishers;
mod replay;

pub use error::AgentError;
pub use feedback::{FeedbackLog, format_feedback};
pub use live::{LiveOptions, LiveReport, live};
pub use replay::{Outgoing, ReplayOptions, ReplayReport, SECONDS_PER_WORD, replay, schedule};
