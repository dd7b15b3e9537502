//! Problem validation (to come).
