//! duet-planner (see ARCHITECTURE.md).
