//! What the agent has done, kept across restarts: [`PlanRecord`] lists the plans it started
//! moving and how each one ended, in `<state_dir>/<cell>.plans.json` (written atomically: a
//! temporary file in the same folder, synced, then renamed over the old one).
//!
//! A restarted agent (with the same state dir) ignores every plan in the record, even
//! when the planner still serves its trajectories: a finished plan is not run twice, and a
//! plan that was moving when the agent died is reported as interrupted and never resumed
//! from its start (the arms are somewhere along it; a new plan from where they are is
//! needed).

use std::collections::{BTreeMap, BTreeSet};
use std::io::Write;
use std::path::{Path, PathBuf};

use duet_protocol::keys::encode_chunk;
use duet_protocol::messages::ExecutionState;
use serde::{Deserialize, Serialize};

use crate::agent::AgentError;

/// The plans an agent started, and how those that ended ended.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PlanRecord {
    /// Plans that began to move (cleared from here once they end).
    pub started: BTreeSet<String>,
    /// Plans that ended (executed, faulted, interrupted or rejected) with their final state.
    pub ended: BTreeMap<String, ExecutionState>,
}

/// The record and the file it lives in (`None`: not persisted).
#[derive(Debug)]
pub(crate) struct StateFile {
    path: Option<PathBuf>,
    pub record: PlanRecord,
}

impl StateFile {
    /// Reads `<dir>/<cell>.plans.json` (an empty record when it does not exist yet).
    pub fn open(dir: Option<&Path>, cell: &str) -> Result<StateFile, AgentError> {
        let Some(dir) = dir else {
            return Ok(StateFile {
                path: None,
                record: PlanRecord::default(),
            });
        };
        let path = dir.join(format!("{}.plans.json", encode_chunk(cell)));
        let err = |detail: String| AgentError::State {
            path: path.display().to_string(),
            detail,
        };
        let record = match std::fs::read_to_string(&path) {
            Ok(text) => serde_json::from_str(&text).map_err(|e| err(e.to_string()))?,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => PlanRecord::default(),
            Err(e) => return Err(err(e.to_string())),
        };
        Ok(StateFile {
            path: Some(path),
            record,
        })
    }

    /// True when `plan` was started or ended before.
    pub fn knows(&self, plan: &str) -> bool {
        self.record.started.contains(plan) || self.record.ended.contains_key(plan)
    }

    /// Records that `plan` starts moving (written before any arm moves).
    pub fn started(&mut self, plan: &str) -> Result<(), AgentError> {
        let mut next = self.record.clone();
        next.started.insert(plan.to_string());
        self.write(next)
    }

    /// Records how `plan` ended.
    pub fn ended(&mut self, plan: &str, state: ExecutionState) -> Result<(), AgentError> {
        let mut next = self.record.clone();
        next.started.remove(plan);
        next.ended.insert(plan.to_string(), state);
        self.write(next)
    }

    /// Takes the new record only once it is on disk (a failed write changes nothing).
    fn write(&mut self, next: PlanRecord) -> Result<(), AgentError> {
        if let Some(path) = &self.path {
            write_atomic(path, &next).map_err(|detail| AgentError::State {
                path: path.display().to_string(),
                detail,
            })?;
        }
        self.record = next;
        Ok(())
    }
}

fn write_atomic(path: &Path, record: &PlanRecord) -> Result<(), String> {
    let dir = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| format!("creating {}: {e}", dir.display()))?;
    let text = serde_json::to_string_pretty(record).map_err(|e| e.to_string())?;
    let mut tmp_name = path.as_os_str().to_owned();
    tmp_name.push(".tmp");
    let tmp = PathBuf::from(tmp_name);
    let written = std::fs::File::create(&tmp).and_then(|mut f| {
        f.write_all(text.as_bytes())?;
        f.sync_all()
    });
    if let Err(e) = written.and_then(|()| std::fs::rename(&tmp, path)) {
        let _ = std::fs::remove_file(&tmp);
        return Err(format!("writing {}: {e}", tmp.display()));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_record_survives_a_reopen_and_a_bad_file_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let mut s = StateFile::open(Some(dir.path()), "cell b").unwrap();
        assert!(!s.knows("p1"));
        s.started("p1").unwrap();
        s.started("p2").unwrap();
        s.ended("p1", ExecutionState::Done).unwrap();
        let again = StateFile::open(Some(dir.path()), "cell b").unwrap();
        assert_eq!(again.record, s.record);
        assert!(again.knows("p1") && again.knows("p2"));
        assert_eq!(again.record.started.iter().collect::<Vec<_>>(), vec!["p2"]);
        let file = dir.path().join("cell%20b.plans.json");
        std::fs::write(&file, "{ not json").unwrap();
        let e = StateFile::open(Some(dir.path()), "cell b").unwrap_err();
        assert!(e.to_string().contains("cell%20b.plans.json"), "{e}");
        // without a state dir nothing is written
        let mut mem = StateFile::open(None, "x").unwrap();
        mem.started("p").unwrap();
        assert!(mem.knows("p"));
    }
}
