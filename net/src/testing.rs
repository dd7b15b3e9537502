//! Test helpers: a timeout on every await ([`within`]), and the loopback network
//! ([`crate::LocalNet`]: free ports, multicast scouting off).
//!
//! ```no_run
//! # async fn t() -> Result<(), duet_net::NetError> {
//! use std::time::Duration;
//! let net = duet_net::LocalNet::start().await?;
//! let a = net.join().await?;
//! let b = net.join().await?;
//! let ok = duet_net::testing::within(Duration::from_secs(5), async { 1 + 1 }).await;
//! assert_eq!(ok, 2);
//! # Ok(()) }
//! ```

use std::future::{Future, IntoFuture};
use std::time::Duration;

/// Awaits `fut` (anything awaitable, zenoh builders included), panicking with the location of the call if it takes longer than `limit`.
/// For tests only (a hung await fails the test instead of hanging the suite).
#[track_caller]
pub fn within<F: IntoFuture>(limit: Duration, fut: F) -> impl Future<Output = F::Output> {
    let caller = std::panic::Location::caller();
    async move {
        match tokio::time::timeout(limit, fut.into_future()).await {
            Ok(v) => v,
            Err(_) => panic!("timed out after {limit:?} at {caller}"),
        }
    }
}

/// The default per-await limit of the test suites.
pub const TEST_TIMEOUT: Duration = Duration::from_secs(10);
