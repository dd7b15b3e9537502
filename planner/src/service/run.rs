//! The service's event loop: bench messages, fleet templates, job submissions, batched log
//! writes, and recovery from the benches' logs.
//!
//! The loop never waits on the network for long: subscriptions are drained into an
//! unbounded queue at once (zenoh closes a link whose reliable messages wait more than 5 s
//! for room, which a busy loop with full queues caused, losing the rest of a session), and a
//! bench log is fetched by a task of its own whose answer comes back to the loop.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use duet_net::{NetError, Queryable, Session, Subscriber, Token, get, put};
use duet_protocol::Key;
use duet_protocol::keys::patterns;
use duet_protocol::messages::{AnyMessage, Job, ProblemMessage, SessionLog, TemplateMessage};
use tokio::task::JoinSet;

use super::answers::Answers;
use super::error::ServiceError;
use super::follow::Follower;
use super::jobs::{JobContext, run_job};
use super::planner::Planner;
use super::queryables::declare_queryables;
use super::store::{LogEntry, Store};

/// Default store file of `duet planner` (relative to the working directory).
pub const DEFAULT_STORE: &str = "duet-planner.redb";

/// How a planner service runs (defaults in [`ServiceOptions::new`]).
#[derive(Debug, Clone)]
pub struct ServiceOptions {
    /// The redb store file (default [`DEFAULT_STORE`]).
    pub store: PathBuf,
    /// Instance name, for its liveliness token (default `planner`).
    pub name: String,
    /// Benches followed (`None`: every bench, the default).
    pub benches: Option<Vec<String>>,
    /// Take jobs (default true; with several instances, let one take them).
    pub jobs: bool,
    /// Timeout of every query (bench logs, templates, workcells; default 2 s).
    pub fetch_timeout: Duration,
    /// Longest a received message waits in memory before its log batch is written
    /// (default 20 ms; an utterance and a session end are written at once).
    pub flush_every: Duration,
    /// A session not finished and not heard from for this long asks its bench's log for
    /// what it may have missed (once per quiet spell; default 1 s): the end of a session lost
    /// on the way shows no gap, since nothing comes after it.
    pub quiet_after: Duration,
    /// Solver time limit when a job gives none (default 10 s).
    pub default_time_limit: f64,
    /// How long a job waits for execution to finish (default 600 s).
    pub execute_timeout: Duration,
}

impl ServiceOptions {
    /// The defaults with the given store file.
    pub fn new(store: impl Into<PathBuf>) -> ServiceOptions {
        ServiceOptions {
            store: store.into(),
            name: "planner".into(),
            benches: None,
            jobs: true,
            fetch_timeout: Duration::from_secs(2),
            flush_every: Duration::from_millis(20),
            quiet_after: Duration::from_secs(1),
            default_time_limit: 10.0,
            execute_timeout: Duration::from_secs(600),
        }
    }
}

/// A running planner service (see the module docs). Drop or [`PlannerService::stop`] it.
pub struct PlannerService {
    task: tokio::task::JoinHandle<()>,
    stop: tokio::sync::watch::Sender<bool>,
    store: Arc<Store>,
}

struct Loop {
    session: Session,
    opts: ServiceOptions,
    store: Arc<Store>,
    followers: BTreeMap<String, Follower>,
    /// The feedback given, served to bench agents that missed some.
    answers: Answers,
    /// Per session: when a bench message was last taken, and whether the bench's log was
    /// asked since (the quiet check).
    heard: BTreeMap<String, (tokio::time::Instant, bool)>,
    /// Sessions whose bench log is being fetched.
    recovering: BTreeSet<String>,
    fetches: JoinSet<Fetched>,
    /// The session of each fetch task, so that one that fails (a panic) still frees its
    /// session for a later recovery.
    fetching: HashMap<tokio::task::Id, String>,
    batch: Vec<LogEntry>,
    jobs: JoinSet<()>,
    job_ctx: JobContext,
    _queryables: Vec<Queryable>,
    _token: Token,
}

impl PlannerService {
    /// Opens the store, replays its log, joins the fleet (templates, bench logs), declares
    /// the subscribers, queryables and liveliness token, and starts following.
    pub async fn start(
        session: &Session,
        opts: ServiceOptions,
        planner: Arc<dyn Planner>,
    ) -> Result<PlannerService, ServiceError> {
        let path = opts.store.clone();
        let store = Arc::new(
            tokio::task::spawn_blocking(move || Store::open(&path))
                .await
                .map_err(|e| ServiceError::Store {
                    path: opts.store.display().to_string(),
                    detail: e.to_string(),
                })??,
        );
        // subscribers first: what arrives while we catch up queues up
        let benches = match &opts.benches {
            None => vec![Subscriber::declare_any(session, patterns::all_benches()).await?],
            Some(list) => {
                let mut v = Vec::new();
                for b in list {
                    v.push(Subscriber::declare_any(session, patterns::bench(b)).await?);
                }
                v
            }
        };
        let templates =
            Subscriber::<TemplateMessage>::declare(session, patterns::all_templates()).await?;
        let jobs_sub = if opts.jobs {
            Some(Subscriber::<Job>::declare(session, patterns::all_job_submissions()).await?)
        } else {
            None
        };
        let mut queryables = declare_queryables(session, &store).await?;
        let answers = Answers::default();
        queryables.push(answers.serve(session).await?);
        let token = Token::declare(
            session,
            Key::PlannerAlive {
                planner: opts.name.clone(),
            },
        )
        .await?;
        let job_ctx = JobContext {
            session: session.clone(),
            store: Arc::clone(&store),
            planner,
            fetch_timeout: opts.fetch_timeout,
            default_time_limit: opts.default_time_limit,
            execute_timeout: opts.execute_timeout,
        };
        let mut lp = Loop {
            session: session.clone(),
            opts,
            store: Arc::clone(&store),
            followers: BTreeMap::new(),
            answers,
            heard: BTreeMap::new(),
            recovering: BTreeSet::new(),
            fetches: JoinSet::new(),
            fetching: HashMap::new(),
            batch: Vec::new(),
            jobs: JoinSet::new(),
            job_ctx,
            _queryables: queryables,
            _token: token,
        };
        lp.replay_log()?;
        for t in get::<TemplateMessage>(session, patterns::all_templates(), lp.opts.fetch_timeout)
            .await?
        {
            lp.template(t.msg);
        }
        lp.recover_all();
        let (stop, stop_rx) = tokio::sync::watch::channel(false);
        let task = tokio::spawn(lp.run(benches, templates, jobs_sub, stop_rx));
        Ok(PlannerService { task, stop, store })
    }

    /// The store (for inspection).
    pub fn store(&self) -> &Arc<Store> {
        &self.store
    }

    /// Stops: writes the pending log batch and leaves the network.
    pub async fn stop(self) {
        let _ = self.stop.send(true);
        let _ = self.task.await;
    }

    /// Stops at once without writing the pending batch (what a crash does; for tests).
    pub async fn kill(self) {
        self.task.abort();
        let _ = self.task.await;
    }
}

/// A bench log fetched for one session (by a task of its own).
struct Fetched {
    id: String,
    bench: String,
    logs: Result<Vec<SessionLog>, NetError>,
}

fn session_of(m: &AnyMessage) -> Option<(&str, Option<&str>)> {
    Some(match m {
        AnyMessage::SessionBegin(b) => (b.session.as_str(), Some(b.bench.as_str())),
        AnyMessage::SessionEnd(e) => (e.session.as_str(), Some(e.bench.as_str())),
        AnyMessage::StaticFrame(f) => (f.session.as_str(), None),
        AnyMessage::ToolPose(p) => (p.session.as_str(), None),
        AnyMessage::TriggerEvent(b) => (b.session.as_str(), None),
        AnyMessage::Utterance(u) => (u.session.as_str(), None),
        _ => return None,
    })
}

/// The bench of a key a bench publishes on (`None` for the feedback key and the rest).
fn bench_of(key: &Key) -> Option<&str> {
    match key {
        Key::BenchSession { bench }
        | Key::BenchPose { bench, .. }
        | Key::BenchButton { bench, .. }
        | Key::BenchSpeech { bench }
        | Key::BenchFrame { bench, .. } => Some(bench),
        _ => None,
    }
}

impl Loop {
    async fn run(
        mut self,
        benches: Vec<Subscriber<AnyMessage>>,
        templates: Subscriber<TemplateMessage>,
        jobs: Option<Subscriber<Job>>,
        mut stop: tokio::sync::watch::Receiver<bool>,
    ) {
        // one forwarding task per bench subscription keeps the select simple; the
        // subscription (`duet/bench/*/**`) also hears the feedback this service publishes
        // itself: only what a bench publishes is forwarded. Unbounded, so the subscription
        // is always drained at once (see the module docs): what waits is in this queue,
        // bounded by what the benches send (a 3-minute session is about 11 000 poses)
        let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel();
        let mut forwards = JoinSet::new();
        for sub in benches {
            let tx = tx.clone();
            forwards.spawn(async move {
                while let Ok(r) = sub.recv().await {
                    if bench_of(&r.key).is_none() {
                        continue;
                    }
                    if tx.send(r).is_err() {
                        break;
                    }
                }
            });
        }
        let mut tick = tokio::time::interval(self.opts.flush_every);
        loop {
            tokio::select! {
                _ = stop.changed() => break,
                Some(r) = rx.recv() => {
                    if let Some(bench) = bench_of(&r.key) {
                        let bench = bench.to_string();
                        self.bench_message(&bench, r.msg).await;
                    }
                }
                Ok(t) = templates.recv() => self.template(t.msg),
                Ok(j) = async { match &jobs { Some(s) => s.recv().await, None => std::future::pending().await } } => {
                    self.jobs.spawn(run_job(self.job_ctx.clone(), j.msg));
                }
                _ = tick.tick() => {
                    self.flush();
                    self.check_quiet();
                }
                Some(done) = self.fetches.join_next_with_id(), if !self.fetches.is_empty() => {
                    match done {
                        Ok((task, f)) => {
                            self.fetching.remove(&task);
                            self.recovered(f).await;
                        }
                        Err(e) => self.fetch_failed(e),
                    }
                }
                Some(_) = self.jobs.join_next(), if !self.jobs.is_empty() => {}
            }
        }
        self.flush();
        forwards.abort_all();
        self.fetches.abort_all();
        self.jobs.abort_all();
    }

    fn flush(&mut self) {
        if self.batch.is_empty() {
            return;
        }
        if let Err(e) = self.store.append(&self.batch) {
            tracing::error!(error = %e, entries = self.batch.len(), "cannot write the log");
        }
        self.batch.clear();
    }

    /// A new session's follower, seeded with the library's latest templates (logged, so a
    /// replay seeds it the same way).
    fn follower(&mut self, bench: &str, id: &str) -> &mut Follower {
        if !self.followers.contains_key(id) {
            let seeds: Vec<TemplateMessage> = self
                .store
                .latest_templates()
                .map(|m| m.into_values().collect())
                .unwrap_or_default();
            for s in &seeds {
                self.batch
                    .push((id.to_string(), AnyMessage::TemplateMessage(s.clone())));
            }
            if let Err(e) = self.store.put_session_bench(id, bench) {
                tracing::error!(session = %id, error = %e, "cannot store the session");
            }
            self.followers
                .insert(id.to_string(), Follower::new(bench, id, seeds));
        }
        // inserted above
        #[allow(clippy::unwrap_used)]
        self.followers.get_mut(id).unwrap()
    }

    async fn bench_message(&mut self, bench: &str, msg: AnyMessage) {
        let Some((id, _)) = session_of(&msg) else {
            return; // feedback and other kinds on bench keys
        };
        let id = id.to_string();
        if self.followers.get(&id).is_some_and(|f| f.finished()) {
            return;
        }
        let urgent = matches!(msg, AnyMessage::Utterance(_) | AnyMessage::SessionEnd(_));
        let f = self.follower(bench, &id);
        if !f.accept(&msg) {
            return;
        }
        self.heard
            .insert(id.clone(), (tokio::time::Instant::now(), false));
        self.batch.push((id.clone(), msg));
        if urgent {
            self.flush();
        }
        if self.followers.get(&id).is_some_and(|f| f.needs_recovery()) {
            self.recover(&id);
        }
        self.step(&id).await;
    }

    /// Starts fetching the bench's log of session `id` (one fetch at a time per session);
    /// [`Loop::recovered`] feeds what was missing when it comes back.
    fn recover(&mut self, id: &str) {
        let Some(bench) = self.followers.get(id).map(|f| f.bench().to_string()) else {
            return;
        };
        if !self.recovering.insert(id.to_string()) {
            return;
        }
        let session = self.session.clone();
        let timeout = self.opts.fetch_timeout;
        let (id, session_id) = (id.to_string(), id.to_string());
        let task = self.fetches.spawn(async move {
            let key = Key::BenchLog {
                bench: bench.clone(),
            };
            let logs = get::<SessionLog>(&session, &key, timeout)
                .await
                .map(|ls| ls.into_iter().map(|l| l.msg).collect());
            Fetched {
                id: session_id,
                bench,
                logs,
            }
        });
        self.fetching.insert(task.id(), id);
    }

    /// A fetch task ended without an answer (it panicked): its session may recover again.
    fn fetch_failed(&mut self, e: tokio::task::JoinError) {
        let session = self.fetching.remove(&e.id());
        tracing::error!(error = %e, session = ?session, "a bench log fetch failed");
        if let Some(id) = session {
            self.recovering.remove(&id);
            if let Some(f) = self.followers.get_mut(&id) {
                f.recovery_done();
            }
        }
    }

    /// A bench log came back: feeds what the session missed, then steps it.
    async fn recovered(&mut self, fetched: Fetched) {
        let Fetched { id, bench, logs } = fetched;
        self.recovering.remove(&id);
        let logs = logs.unwrap_or_else(|e| {
            tracing::warn!(%bench, session = %id, error = %e, "no bench log");
            Vec::new()
        });
        let Some(f) = self.followers.get_mut(&id) else {
            return;
        };
        for l in logs.iter().filter(|l| l.session == id) {
            let new = f.accept_log(l);
            tracing::info!(%bench, session = %id, recovered = new.len(), "bench log");
            self.batch.extend(new.into_iter().map(|m| (id.clone(), m)));
        }
        f.recovery_done();
        self.flush();
        self.step(&id).await;
    }

    /// After a restart: every unfinished session asks its bench for what was missed.
    fn recover_all(&mut self) {
        let open: Vec<String> = self
            .followers
            .iter()
            .filter(|(_, f)| !f.finished())
            .map(|(id, _)| id.clone())
            .collect();
        for id in open {
            self.recover(&id);
        }
    }

    /// Every unfinished session quiet for [`ServiceOptions::quiet_after`] asks its bench's
    /// log once (until it hears from the bench again).
    fn check_quiet(&mut self) {
        let now = tokio::time::Instant::now();
        let quiet: Vec<String> = self
            .heard
            .iter()
            .filter(|(id, (at, asked))| {
                !asked
                    && now.duration_since(*at) >= self.opts.quiet_after
                    && self.followers.get(*id).is_some_and(|f| !f.finished())
            })
            .map(|(id, _)| id.clone())
            .collect();
        for id in quiet {
            if let Some(h) = self.heard.get_mut(&id) {
                h.1 = true;
            }
            tracing::debug!(session = %id, "quiet: asking the bench log");
            self.recover(&id);
        }
        self.heard
            .retain(|id, _| self.followers.get(id).is_some_and(|f| !f.finished()));
    }

    async fn step(&mut self, id: &str) {
        let Some(f) = self.followers.get_mut(id) else {
            return;
        };
        let out = f.step();
        let bench = f.bench().to_string();
        for fb in &out.feedback {
            self.answers.record(&bench, fb);
            let key = Key::BenchFeedback {
                bench: bench.clone(),
            };
            if let Err(e) = put(&self.session, &key, fb).await {
                tracing::warn!(%bench, error = %e, "cannot publish feedback");
            }
        }
        if out.problem_changed {
            let problem = f.problem();
            let msg = self.store_problem(id, problem);
            if let Err(e) = put(&self.session, &Key::Problem { id: id.to_string() }, &msg).await {
                tracing::warn!(session = %id, error = %e, "cannot publish the problem");
            }
        }
        for t in out.taught {
            if let Some(msg) = self.taught(&bench, t) {
                let key = Key::Template {
                    name: msg.name.clone(),
                };
                if let Err(e) = put(&self.session, &key, &msg).await {
                    tracing::warn!(template = %msg.name, error = %e, "cannot publish a template");
                }
            }
        }
    }

    fn store_problem(&self, id: &str, problem: duet_protocol::Problem) -> ProblemMessage {
        let msg = ProblemMessage {
            id: id.to_string(),
            problem,
        };
        if let Err(e) = self.store.put_problem(&msg) {
            tracing::error!(session = %id, error = %e, "cannot store the problem");
        }
        msg
    }

    /// A template taught here: a new version unless the latest one is identical.
    fn taught(
        &mut self,
        bench: &str,
        t: crate::language::TaughtTemplate,
    ) -> Option<TemplateMessage> {
        let latest = self.store.latest_templates().ok()?.remove(&t.name);
        if let Some(l) = &latest {
            if l.template == t.template && l.locations == t.locations {
                return None;
            }
        }
        let msg = TemplateMessage {
            name: t.name,
            version: latest.map_or(1, |l| l.version + 1),
            bench: bench.to_string(),
            template: t.template,
            locations: t.locations,
        };
        match self.store.put_template(&msg) {
            Ok(_) => Some(msg),
            Err(e) => {
                tracing::error!(template = %msg.name, error = %e, "cannot store a template");
                None
            }
        }
    }

    /// A template from the fleet (published by any instance): stored when new.
    fn template(&mut self, t: TemplateMessage) {
        match self.store.put_template(&t) {
            Ok(true) => tracing::info!(template = %t.name, version = t.version, "fleet template"),
            Ok(false) => {}
            Err(e) => tracing::error!(template = %t.name, error = %e, "cannot store a template"),
        }
    }

    /// Rebuilds every session from the store's log (no publishing; problems and templates
    /// are stored again, which is idempotent).
    fn replay_log(&mut self) -> Result<(), ServiceError> {
        let log = self.store.log()?;
        let benches = self.store.session_benches()?;
        let mut seeds: BTreeMap<String, Vec<TemplateMessage>> = BTreeMap::new();
        for (id, m) in &log {
            if let AnyMessage::TemplateMessage(t) = m {
                seeds.entry(id.clone()).or_default().push(t.clone());
            }
        }
        for (id, m) in log {
            if matches!(m, AnyMessage::TemplateMessage(_)) {
                continue;
            }
            if !self.followers.contains_key(&id) {
                let bench = benches.get(&id).cloned().unwrap_or_default();
                let f = Follower::new(&bench, &id, seeds.remove(&id).unwrap_or_default());
                self.followers.insert(id.clone(), f);
            }
            if let Some(f) = self.followers.get_mut(&id) {
                f.accept(&m);
            }
        }
        let ids: Vec<String> = self.followers.keys().cloned().collect();
        for id in ids {
            let Some(f) = self.followers.get_mut(&id) else {
                continue;
            };
            let out = f.step();
            let bench = f.bench().to_string();
            for fb in &out.feedback {
                self.answers.record(&bench, fb);
            }
            if out.problem_changed {
                let p = f.problem();
                self.store_problem(&id, p);
            }
            for t in out.taught {
                self.taught(&bench, t);
            }
        }
        tracing::info!(
            sessions = self.followers.len(),
            entries = self.store.log_len(),
            "log replayed"
        );
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_what_a_bench_publishes_is_followed() {
        let b = || "bench-a".to_string();
        assert_eq!(bench_of(&Key::BenchSpeech { bench: b() }), Some("bench-a"));
        assert_eq!(
            bench_of(&Key::BenchPose {
                bench: b(),
                device: "tool".into()
            }),
            Some("bench-a")
        );
        // the service's own feedback (and the bench's log queryable) are not bench input
        assert_eq!(bench_of(&Key::BenchFeedback { bench: b() }), None);
        assert_eq!(bench_of(&Key::BenchLog { bench: b() }), None);
    }
}
