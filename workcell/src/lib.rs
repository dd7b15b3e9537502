//! duet-workcell (see ARCHITECTURE.md).
