//! # duet-edge
//!
//! The teaching-bench side of Duet.
//!
//! - [`recording`]: demonstration recordings, JSONL (CONTRACTS §1) and MCAP, read with errors
//!   naming file, line and field, and written atomically.
//! - [`agent`]: the bench agent over Zenoh: [`agent::replay`] publishes a recording as a live
//!   bench would, [`agent::live`] takes typed utterances; both show the planner's feedback.
//! - [`bench_log`]: what a bench published per session, served for planner recovery.
//!
//! ```
//! use duet_edge::recording::parse_jsonl;
//! let text = r#"{"type":"header","version":1,"bench":"bench-a","reference_frame":"bench"}
//! {"type":"button","t":3.2,"device":"tool","pressed":true}
//! {"type":"pose","t":3.0,"device":"tool","parent":"bench","pose":{"p":[0.6,0.07],"q":[0,0,0,1]}}"#;
//! let err = parse_jsonl(text, "demo.jsonl".as_ref()).unwrap_err().to_string();
//! assert!(err.starts_with("demo.jsonl:3: pose record, field `pose.p`"), "{err}");
//! ```

pub mod agent;
pub mod bench_log;
pub mod recording;

pub use recording::{RecordingError, read_jsonl, read_recording, write_jsonl, write_recording};
