//! End-to-end suites across processes and sessions on loopback (see `tests/tests/`).
