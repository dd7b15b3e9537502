//! Showcases (to come).
