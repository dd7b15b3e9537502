//! The planner service (`duet planner`, feature `service`): follows every bench over Zenoh,
//! compiles each teaching session incrementally with feedback after every utterance, keeps
//! the fleet's template library, and runs jobs from factory systems.
//!
//! - **Benches** (`duet/bench/*/**`): one [`Follower`] (a language
//!   [`Session`](crate::language::Session)) per session id. An utterance is applied once the
//!   pose/button stream reached its `ready_at` (or at the session's end); a `Feedback` goes
//!   to the bench's feedback key, the session's `ProblemMessage` to `Key::Problem{id}`
//!   after each accepted utterance and at the end.
//! - **Persistence** ([`Store`], redb, `--store PATH`, default [`DEFAULT_STORE`]): every
//!   session message received (append log, batched), problems, templates (every version),
//!   jobs, plans and trajectories. On start the log is replayed into fresh sessions.
//! - **Recovery**: a session with a gap (no begin, a `seq` jump, utterances short of the
//!   end's count), every unfinished session after a restart, and an unfinished session
//!   quiet for [`ServiceOptions::quiet_after`] (its end may have been lost: nothing after
//!   it would show the gap) fetch the bench's `SessionLog` (`Key::BenchLog`, served by
//!   `duet_edge::bench_log::BenchLog`). The fetch runs beside the loop, which never waits
//!   on it; the subscriptions are drained at once into the loop's queue, so a busy loop
//!   never stalls zenoh (which closes a link whose reliable messages wait 5 s for room).
//! - **Templates**: a template taught in a session is stored with a version (1, 2, … per
//!   name, a new one only when it changed), published at `Key::Template{name}` and served;
//!   every instance subscribes to the library, fetches it on start and seeds every new
//!   session with the latest versions.
//! - **Jobs** ([`jobs`]): `Job` → `JobStatus` updates; workcell description and detected
//!   frames fetched, re-grounded, planned by the injected [`Planner`], plan and per-arm
//!   trajectories published and served (a late workcell `get`s them).
//! - Queryables: `duet/bench/*/feedback` (the feedback given, [`Answers`]: a bench agent
//!   that missed some fetches them), `duet/problem/*`, `duet/template/*` (latest versions), `duet/plan/*`,
//!   `duet/workcell/*/arm/*/trajectory`, `duet/job/*/status`; liveliness
//!   `Key::PlannerAlive{name}`.
//!
//! ```no_run
//! # async fn t(session: &duet_net::Session) -> Result<(), duet_planner::service::ServiceError> {
//! use std::sync::Arc;
//! use duet_planner::service::{NoPlanner, PlannerService, ServiceOptions};
//! let service = PlannerService::start(session, ServiceOptions::new("planner.redb"), Arc::new(NoPlanner)).await?;
//! // ... later
//! service.stop().await;
//! # Ok(()) }
//! ```

mod answers;
mod error;
mod follow;
pub mod ground;
pub mod jobs;
mod planner;
mod queryables;
mod run;
mod store;

pub use answers::Answers;
pub use error::ServiceError;
pub use follow::{Follower, Outputs};
pub use planner::{Budget, NoPlanner, Planner};
pub use run::{DEFAULT_STORE, PlannerService, ServiceOptions};
pub use store::{LogEntry, Store};
