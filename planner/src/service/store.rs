//! The planner's embedded store (redb, one file): the append log of every session message
//! received, stored problems, the template library (every version), jobs with their last
//! status, plans and per-arm trajectories. Values are wire messages (`codec` envelopes), so
//! the store reads back exactly what crossed the network.
//!
//! Tables:
//! - `log`: `(session, n)` → message (n increases over the whole store: replay order);
//!   `sessions`: session → bench;
//! - `problems`: id → `ProblemMessage`;
//! - `templates`: `(name, version)` → `TemplateMessage`;
//! - `jobs`: id → `Job`; `job_status`: id → `JobStatus`;
//! - `plans`: id → `PlanMessage`; `trajectories`: key → `ArmTrajectory`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use duet_protocol::messages::{
    AnyMessage, ArmTrajectory, Job, JobStatus, PlanMessage, ProblemMessage, TemplateMessage,
};
use duet_protocol::{WireMessage, codec};
use redb::{Database, ReadableDatabase, ReadableTable, TableDefinition};

use super::error::ServiceError;

const LOG: TableDefinition<(&str, u64), &[u8]> = TableDefinition::new("log");
const SESSIONS: TableDefinition<&str, &str> = TableDefinition::new("sessions");
const PROBLEMS: TableDefinition<&str, &[u8]> = TableDefinition::new("problems");
const TEMPLATES: TableDefinition<(&str, u32), &[u8]> = TableDefinition::new("templates");
const JOBS: TableDefinition<&str, &[u8]> = TableDefinition::new("jobs");
const JOB_STATUS: TableDefinition<&str, &[u8]> = TableDefinition::new("job_status");
const PLANS: TableDefinition<&str, &[u8]> = TableDefinition::new("plans");
const TRAJECTORIES: TableDefinition<&str, &[u8]> = TableDefinition::new("trajectories");

/// How long [`Store::open`] retries while another handle (a planner being stopped in the
/// same process) still holds the file.
pub const OPEN_RETRY: Duration = Duration::from_secs(3);

/// The planner's store (see the module docs). Thread-safe; share it in an `Arc`.
pub struct Store {
    db: Database,
    path: PathBuf,
    next: AtomicU64,
}

/// One log entry to append: the session it belongs to and the message.
pub type LogEntry = (String, AnyMessage);

impl Store {
    /// Opens (or creates) the store file at `path`, creating its folder.
    pub fn open(path: &Path) -> Result<Store, ServiceError> {
        let err = |detail: String| ServiceError::Store {
            path: path.display().to_string(),
            detail,
        };
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| err(e.to_string()))?;
        }
        let deadline = std::time::Instant::now() + OPEN_RETRY;
        let db = loop {
            match Database::create(path) {
                Ok(db) => break db,
                Err(redb::DatabaseError::DatabaseAlreadyOpen)
                    if std::time::Instant::now() < deadline =>
                {
                    std::thread::sleep(Duration::from_millis(20));
                }
                Err(e) => return Err(err(e.to_string())),
            }
        };
        let store = Store {
            db,
            path: path.to_path_buf(),
            next: AtomicU64::new(0),
        };
        // create every table so reads of a fresh store find them
        let txn = store.db.begin_write().map_err(|e| store.err(e))?;
        {
            txn.open_table(LOG).map_err(|e| store.err(e))?;
            txn.open_table(SESSIONS).map_err(|e| store.err(e))?;
            txn.open_table(PROBLEMS).map_err(|e| store.err(e))?;
            txn.open_table(TEMPLATES).map_err(|e| store.err(e))?;
            txn.open_table(JOBS).map_err(|e| store.err(e))?;
            txn.open_table(JOB_STATUS).map_err(|e| store.err(e))?;
            txn.open_table(PLANS).map_err(|e| store.err(e))?;
            txn.open_table(TRAJECTORIES).map_err(|e| store.err(e))?;
        }
        txn.commit().map_err(|e| store.err(e))?;
        let mut max = 0;
        for (_, n, _) in store.log_raw()? {
            max = max.max(n + 1);
        }
        store.next.store(max, Ordering::SeqCst);
        Ok(store)
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn err(&self, e: impl std::fmt::Display) -> ServiceError {
        ServiceError::Store {
            path: self.path.display().to_string(),
            detail: e.to_string(),
        }
    }

    fn corrupt(
        &self,
        table: &'static str,
        entry: String,
        e: impl std::fmt::Display,
    ) -> ServiceError {
        ServiceError::Corrupt {
            path: self.path.display().to_string(),
            table,
            entry,
            detail: e.to_string(),
        }
    }

    /// Appends messages to the session log in one transaction.
    pub fn append(&self, entries: &[LogEntry]) -> Result<(), ServiceError> {
        if entries.is_empty() {
            return Ok(());
        }
        let txn = self.db.begin_write().map_err(|e| self.err(e))?;
        {
            let mut t = txn.open_table(LOG).map_err(|e| self.err(e))?;
            for (session, msg) in entries {
                let bytes = encode_any(msg).map_err(|e| self.err(e))?;
                let n = self.next.fetch_add(1, Ordering::SeqCst);
                t.insert((session.as_str(), n), bytes.as_slice())
                    .map_err(|e| self.err(e))?;
            }
        }
        txn.commit().map_err(|e| self.err(e))
    }

    fn log_raw(&self) -> Result<Vec<(String, u64, Vec<u8>)>, ServiceError> {
        let txn = self.db.begin_read().map_err(|e| self.err(e))?;
        let t = txn.open_table(LOG).map_err(|e| self.err(e))?;
        let mut out = Vec::new();
        for row in t.iter().map_err(|e| self.err(e))? {
            let (k, v) = row.map_err(|e| self.err(e))?;
            let (s, n) = k.value();
            out.push((s.to_string(), n, v.value().to_vec()));
        }
        Ok(out)
    }

    /// The whole log in arrival order: `(session, message)`.
    pub fn log(&self) -> Result<Vec<LogEntry>, ServiceError> {
        let mut raw = self.log_raw()?;
        raw.sort_by_key(|(_, n, _)| *n);
        raw.into_iter()
            .map(|(s, n, bytes)| {
                AnyMessage::decode(&bytes)
                    .map(|m| (s.clone(), m))
                    .map_err(|e| self.corrupt("log", format!("{s}#{n}"), e))
            })
            .collect()
    }

    /// Number of log entries.
    pub fn log_len(&self) -> u64 {
        self.next.load(Ordering::SeqCst)
    }

    fn put<K: redb::Key + 'static, M: WireMessage>(
        &self,
        table: TableDefinition<K, &[u8]>,
        key: K::SelfType<'_>,
        msg: &M,
    ) -> Result<(), ServiceError> {
        let bytes = codec::encode(msg).map_err(|e| self.err(e))?;
        let txn = self.db.begin_write().map_err(|e| self.err(e))?;
        {
            let mut t = txn.open_table(table).map_err(|e| self.err(e))?;
            t.insert(key, bytes.as_slice()).map_err(|e| self.err(e))?;
        }
        txn.commit().map_err(|e| self.err(e))
    }

    fn all<K: redb::Key + 'static, M: WireMessage>(
        &self,
        table: TableDefinition<K, &[u8]>,
        name: &'static str,
    ) -> Result<Vec<M>, ServiceError> {
        let txn = self.db.begin_read().map_err(|e| self.err(e))?;
        let t = txn.open_table(table).map_err(|e| self.err(e))?;
        let mut out = Vec::new();
        for (i, row) in t.iter().map_err(|e| self.err(e))?.enumerate() {
            let (_, v) = row.map_err(|e| self.err(e))?;
            out.push(codec::decode(v.value()).map_err(|e| self.corrupt(name, format!("#{i}"), e))?);
        }
        Ok(out)
    }

    fn one<M: WireMessage>(
        &self,
        table: TableDefinition<&str, &[u8]>,
        name: &'static str,
        key: &str,
    ) -> Result<Option<M>, ServiceError> {
        let txn = self.db.begin_read().map_err(|e| self.err(e))?;
        let t = txn.open_table(table).map_err(|e| self.err(e))?;
        match t.get(key).map_err(|e| self.err(e))? {
            None => Ok(None),
            Some(v) => codec::decode(v.value())
                .map(Some)
                .map_err(|e| self.corrupt(name, key.to_string(), e)),
        }
    }

    /// Records which bench a session belongs to.
    pub fn put_session_bench(&self, session: &str, bench: &str) -> Result<(), ServiceError> {
        let txn = self.db.begin_write().map_err(|e| self.err(e))?;
        {
            let mut t = txn.open_table(SESSIONS).map_err(|e| self.err(e))?;
            t.insert(session, bench).map_err(|e| self.err(e))?;
        }
        txn.commit().map_err(|e| self.err(e))
    }
    /// Session → bench, for every session in the log.
    pub fn session_benches(&self) -> Result<BTreeMap<String, String>, ServiceError> {
        let txn = self.db.begin_read().map_err(|e| self.err(e))?;
        let t = txn.open_table(SESSIONS).map_err(|e| self.err(e))?;
        let mut out = BTreeMap::new();
        for row in t.iter().map_err(|e| self.err(e))? {
            let (k, v) = row.map_err(|e| self.err(e))?;
            out.insert(k.value().to_string(), v.value().to_string());
        }
        Ok(out)
    }

    /// Stores (replaces) a problem.
    pub fn put_problem(&self, p: &ProblemMessage) -> Result<(), ServiceError> {
        self.put(PROBLEMS, p.id.as_str(), p)
    }
    /// A stored problem.
    pub fn problem(&self, id: &str) -> Result<Option<ProblemMessage>, ServiceError> {
        self.one(PROBLEMS, "problems", id)
    }
    /// Every stored problem, by id.
    pub fn problems(&self) -> Result<Vec<ProblemMessage>, ServiceError> {
        self.all(PROBLEMS, "problems")
    }

    /// Stores a template version unless that `(name, version)` is held already; true when
    /// it was new.
    pub fn put_template(&self, t: &TemplateMessage) -> Result<bool, ServiceError> {
        let held = self
            .templates()?
            .iter()
            .any(|h| h.name == t.name && h.version == t.version);
        if held {
            return Ok(false);
        }
        self.put(TEMPLATES, (t.name.as_str(), t.version), t)?;
        Ok(true)
    }
    /// Every template version, by name then version.
    pub fn templates(&self) -> Result<Vec<TemplateMessage>, ServiceError> {
        self.all(TEMPLATES, "templates")
    }
    /// The latest version of every template, by name.
    pub fn latest_templates(&self) -> Result<BTreeMap<String, TemplateMessage>, ServiceError> {
        let mut out: BTreeMap<String, TemplateMessage> = BTreeMap::new();
        for t in self.templates()? {
            if out.get(&t.name).is_none_or(|h| h.version < t.version) {
                out.insert(t.name.clone(), t);
            }
        }
        Ok(out)
    }

    /// Stores a job.
    pub fn put_job(&self, j: &Job) -> Result<(), ServiceError> {
        self.put(JOBS, j.id.as_str(), j)
    }
    /// A stored job.
    pub fn job(&self, id: &str) -> Result<Option<Job>, ServiceError> {
        self.one(JOBS, "jobs", id)
    }
    /// Stores a job's latest status.
    pub fn put_job_status(&self, s: &JobStatus) -> Result<(), ServiceError> {
        self.put(JOB_STATUS, s.id.as_str(), s)
    }
    /// Every job's latest status.
    pub fn job_statuses(&self) -> Result<Vec<JobStatus>, ServiceError> {
        self.all(JOB_STATUS, "job_status")
    }

    /// Stores a plan.
    pub fn put_plan(&self, p: &PlanMessage) -> Result<(), ServiceError> {
        self.put(PLANS, p.id.as_str(), p)
    }
    /// Every stored plan.
    pub fn plans(&self) -> Result<Vec<PlanMessage>, ServiceError> {
        self.all(PLANS, "plans")
    }
    /// Stores an arm's trajectory under its key (the latest plan per arm).
    pub fn put_trajectory(&self, key: &str, t: &ArmTrajectory) -> Result<(), ServiceError> {
        self.put(TRAJECTORIES, key, t)
    }
    /// Every stored arm trajectory.
    pub fn trajectories(&self) -> Result<Vec<ArmTrajectory>, ServiceError> {
        self.all(TRAJECTORIES, "trajectories")
    }
}

/// Encodes an [`AnyMessage`] as its own wire envelope.
pub fn encode_any(m: &AnyMessage) -> Result<Vec<u8>, duet_protocol::CodecError> {
    use duet_protocol::messages::AnyMessage as A;
    match m {
        A::ToolPose(x) => codec::encode(x),
        A::TriggerEvent(x) => codec::encode(x),
        A::Utterance(x) => codec::encode(x),
        A::StaticFrame(x) => codec::encode(x),
        A::SessionBegin(x) => codec::encode(x),
        A::SessionEnd(x) => codec::encode(x),
        A::Feedback(x) => codec::encode(x),
        A::ProblemMessage(x) => codec::encode(x),
        A::TemplateMessage(x) => codec::encode(x),
        A::WorkcellDescription(x) => codec::encode(x),
        A::DetectedFrames(x) => codec::encode(x),
        A::Job(x) => codec::encode(x),
        A::JobStatus(x) => codec::encode(x),
        A::PlanMessage(x) => codec::encode(x),
        A::ArmTrajectory(x) => codec::encode(x),
        A::JointState(x) => codec::encode(x),
        A::ExecutionStatus(x) => codec::encode(x),
        A::SessionLog(x) => codec::encode(x),
    }
}
