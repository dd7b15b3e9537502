//! The `.ovc` text form (to come).
