//! The planner's feedback for a bench: [`FeedbackLog`] follows it for one session, and
//! [`format_feedback`] renders one answer for the terminal.
//!
//! Feedback comes by subscription; what did not come (the agent joined late, restarted, or
//! its link dropped it) is fetched from the planner, which serves the feedback it gave on
//! the same key ([`FeedbackLog::fetch`]; [`FeedbackLog::wait_all`] asks once the answers
//! have been quiet for `QUIET`, a second).

use std::collections::BTreeMap;
use std::time::Duration;

use duet_net::{NetError, Session, Subscriber, get};
use duet_protocol::Key;
use duet_protocol::messages::Feedback;

/// How long [`FeedbackLog::wait_all`] waits for the next answer before asking the planner
/// for the ones given.
pub const QUIET: Duration = Duration::from_secs(1);

/// Follows the feedback key of one bench and keeps the answers for one session, by
/// utterance `seq`.
pub struct FeedbackLog {
    sub: Subscriber<Feedback>,
    zenoh: Session,
    key: Key,
    session: String,
    by_seq: BTreeMap<u64, Feedback>,
}

impl FeedbackLog {
    /// Subscribes to the feedback of `bench` for session `session`.
    pub async fn follow(
        session_zenoh: &Session,
        bench: &str,
        session: &str,
    ) -> Result<Self, NetError> {
        let key = Key::BenchFeedback {
            bench: bench.to_string(),
        };
        Ok(FeedbackLog {
            sub: Subscriber::declare(session_zenoh, key.clone()).await?,
            zenoh: session_zenoh.clone(),
            key,
            session: session.to_string(),
            by_seq: BTreeMap::new(),
        })
    }

    /// Asks the planner for the feedback it gave on this session (waiting up to `timeout`
    /// for the replies); returns the answers not received before, by `seq`.
    pub async fn fetch(&mut self, timeout: Duration) -> Result<Vec<Feedback>, NetError> {
        let given = get::<Feedback>(&self.zenoh, self.key.clone(), timeout).await?;
        let mut new: Vec<Feedback> = Vec::new();
        for r in given {
            if r.msg.session == self.session && !self.by_seq.contains_key(&r.msg.seq) {
                if let Some(f) = self.keep(r.msg) {
                    new.push(f);
                }
            }
        }
        new.sort_by_key(|f| f.seq);
        Ok(new)
    }

    /// Feedback already received and not yet returned (never waits).
    pub fn drain(&mut self) -> Vec<Feedback> {
        let mut out = Vec::new();
        while let Some(r) = self.sub.try_recv() {
            if let Some(f) = self.keep(r.msg) {
                out.push(f);
            }
        }
        out
    }

    /// Waits for the next feedback of this session, up to `timeout` (`None` on timeout).
    pub async fn next(&mut self, timeout: Duration) -> Option<Feedback> {
        let deadline = tokio::time::Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(tokio::time::Instant::now());
            let r = tokio::time::timeout(left, self.sub.recv())
                .await
                .ok()?
                .ok()?;
            if let Some(f) = self.keep(r.msg) {
                return Some(f);
            }
        }
    }

    /// Waits until feedback for every `seq < count` arrived (or `timeout`), returning the
    /// new ones in arrival order. Whenever no answer came for a second (`QUIET`), the planner is
    /// asked for the answers it gave ([`FeedbackLog::fetch`]).
    pub async fn wait_all(&mut self, count: u64, timeout: Duration) -> Vec<Feedback> {
        let deadline = tokio::time::Instant::now() + timeout;
        let mut out = self.drain();
        while (0..count).any(|s| !self.by_seq.contains_key(&s)) {
            let left = deadline.saturating_duration_since(tokio::time::Instant::now());
            if left.is_zero() {
                break;
            }
            if let Some(f) = self.next(left.min(QUIET)).await {
                out.push(f);
                continue;
            }
            let left = deadline.saturating_duration_since(tokio::time::Instant::now());
            match self.fetch(left.min(QUIET)).await {
                Ok(new) => out.extend(new),
                Err(e) => tracing::debug!(key = %self.key, error = %e, "no feedback served"),
            }
        }
        out
    }

    /// Every answer kept, by utterance `seq`.
    pub fn answers(&self) -> &BTreeMap<u64, Feedback> {
        &self.by_seq
    }

    fn keep(&mut self, f: Feedback) -> Option<Feedback> {
        if f.session != self.session {
            return None;
        }
        self.by_seq.insert(f.seq, f.clone());
        Some(f)
    }
}

/// One feedback as terminal lines: the utterance, then what was understood or the error.
pub fn format_feedback(f: &Feedback) -> String {
    let mut out = format!("[{}] \"{}\"\n", f.seq, f.text);
    if let Some(e) = &f.error {
        out.push_str(&format!("    error: {e}\n"));
        return out;
    }
    for t in &f.tasks {
        out.push_str(&format!("    task: {t}\n"));
    }
    for c in &f.constraints {
        out.push_str(&format!("    constraint: {c}\n"));
    }
    for n in &f.notes {
        out.push_str(&format!("    note: {n}\n"));
    }
    if f.tasks.is_empty() && f.constraints.is_empty() && f.notes.is_empty() {
        out.push_str("    (understood, nothing added)\n");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_tasks_or_error() {
        let mut f = Feedback {
            session: "s".into(),
            seq: 2,
            text: "glue a point here".into(),
            tasks: vec!["o1: glue point at loc_1".into()],
            constraints: vec![],
            notes: vec![],
            error: None,
        };
        let s = format_feedback(&f);
        assert!(s.contains("[2] \"glue a point here\""));
        assert!(s.contains("task: o1: glue point at loc_1"));
        f.error = Some("`here` has no demonstrated location".into());
        let s = format_feedback(&f);
        assert!(s.contains("error: `here`"));
        assert!(!s.contains("task:"));
    }
}
