//! # duet-planner
//!
//! The planner of Duet (see ARCHITECTURE.md): the teaching language ([`language`]: speech
//! and demonstration to an OVC problem), and the solver parts others add beside it.

pub mod language;

pub use language::{Language, LanguageError, Session, SessionOptions, UtteranceEffect, compile};
