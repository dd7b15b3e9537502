//! duet-robots (see ARCHITECTURE.md).
