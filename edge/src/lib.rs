//! duet-edge (see ARCHITECTURE.md).
