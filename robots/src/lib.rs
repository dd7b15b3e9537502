//! duet-robots (see ARCHITECTURE.md).

pub mod trajectory_check;
