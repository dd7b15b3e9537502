//! The bench side of planner recovery: [`BenchLog`] keeps what a bench published in each
//! session and answers queries on `Key::BenchLog{bench}` with one
//! [`SessionLog`] per session, so a planner that was down (or saw a gap in a `seq`) fetches
//! what it missed. The bench agent records every message right after publishing it.
//!
//! ```no_run
//! # async fn t(session: &duet_net::Session) -> Result<(), duet_net::NetError> {
//! use duet_edge::bench_log::BenchLog;
//! let log = BenchLog::new("bench-a");
//! let _queryable = log.serve(session).await?; // keep it alive while the bench runs
//! // after each put: log.pose(&tool_pose), log.utterance(&u), ...
//! # Ok(()) }
//! ```

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex, MutexGuard};

use duet_net::{NetError, Queryable, Session, serve};
use duet_protocol::Key;
use duet_protocol::messages::{
    SessionBegin, SessionEnd, SessionLog, StaticFrame, ToolPose, TriggerEvent, Utterance,
};

/// Sessions kept per bench (the oldest is forgotten beyond this).
pub const KEPT_SESSIONS: usize = 8;

/// What one bench published, per session (cloning shares it).
#[derive(Clone)]
pub struct BenchLog {
    bench: String,
    sessions: Arc<Mutex<BTreeMap<String, (u64, SessionLog)>>>,
}

impl BenchLog {
    /// An empty log for `bench`.
    pub fn new(bench: &str) -> BenchLog {
        BenchLog {
            bench: bench.to_string(),
            sessions: Arc::default(),
        }
    }

    /// Answers queries on `Key::BenchLog{bench}` with every kept session's log.
    pub async fn serve(&self, session: &Session) -> Result<Queryable, NetError> {
        let me = self.clone();
        let key = Key::BenchLog {
            bench: self.bench.clone(),
        };
        serve(session, key.clone(), move |_| {
            Ok(me
                .sessions()
                .into_iter()
                .map(|l| (key.clone(), l))
                .collect())
        })
        .await
    }

    /// Every kept session's log, oldest first.
    pub fn sessions(&self) -> Vec<SessionLog> {
        let map = self.lock();
        let mut v: Vec<&(u64, SessionLog)> = map.values().collect();
        v.sort_by_key(|(order, _)| *order);
        v.into_iter().map(|(_, l)| l.clone()).collect()
    }

    /// The log of one session, if kept.
    pub fn session(&self, id: &str) -> Option<SessionLog> {
        self.lock().get(id).map(|(_, l)| l.clone())
    }

    /// Records a session begin (starts the session's log).
    pub fn begin(&self, m: &SessionBegin) {
        self.with(&m.session, |l| l.begin = Some(m.clone()));
    }
    /// Records a static frame.
    pub fn frame(&self, m: &StaticFrame) {
        self.with(&m.session, |l| l.frames.push(m.clone()));
    }
    /// Records a tool pose.
    pub fn pose(&self, m: &ToolPose) {
        self.with(&m.session, |l| l.poses.push(m.clone()));
    }
    /// Records a trigger event.
    pub fn button(&self, m: &TriggerEvent) {
        self.with(&m.session, |l| l.buttons.push(m.clone()));
    }
    /// Records an utterance.
    pub fn utterance(&self, m: &Utterance) {
        self.with(&m.session, |l| l.utterances.push(m.clone()));
    }
    /// Records a session end.
    pub fn end(&self, m: &SessionEnd) {
        self.with(&m.session, |l| l.end = Some(m.clone()));
    }

    fn with(&self, session: &str, f: impl FnOnce(&mut SessionLog)) {
        let mut map = self.lock();
        let next = map.values().map(|(o, _)| o + 1).max().unwrap_or(0);
        let entry = map.entry(session.to_string()).or_insert_with(|| {
            (
                next,
                SessionLog {
                    bench: self.bench.clone(),
                    session: session.to_string(),
                    ..SessionLog::default()
                },
            )
        });
        f(&mut entry.1);
        while map.len() > KEPT_SESSIONS {
            let oldest = map
                .iter()
                .min_by_key(|(_, (o, _))| *o)
                .map(|(k, _)| k.clone());
            match oldest {
                Some(k) => map.remove(&k),
                None => break,
            };
        }
    }

    fn lock(&self) -> MutexGuard<'_, BTreeMap<String, (u64, SessionLog)>> {
        // every update is a single push or assignment: a poisoned map is still consistent
        self.sessions.lock().unwrap_or_else(|p| p.into_inner())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_sessions_in_order_and_forgets_the_oldest() {
        let log = BenchLog::new("b");
        for i in 0..(KEPT_SESSIONS + 2) {
            log.utterance(&Utterance {
                session: format!("s{i}"),
                seq: 0,
                t: 0.0,
                text: "x".into(),
                words: vec![],
            });
        }
        let all = log.sessions();
        assert_eq!(all.len(), KEPT_SESSIONS);
        assert_eq!(all[0].session, "s2");
        assert_eq!(all[0].bench, "b");
        assert!(log.session("s0").is_none());
        log.end(&SessionEnd {
            bench: "b".into(),
            session: "s2".into(),
            t: 1.0,
            utterances: 1,
        });
        assert_eq!(
            log.session("s2").and_then(|l| l.end).map(|e| e.utterances),
            Some(1)
        );
    }
}
