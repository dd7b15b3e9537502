//! The feedback the service gave, kept per bench and served on `duet/bench/*/feedback`, so a
//! bench agent that missed some (it joined late, restarted, or its link dropped them)
//! fetches them instead of waiting for answers that were already sent. Feedback is derived
//! from the log, so after a restart the replay fills it again.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex, MutexGuard};

use duet_net::{NetError, Queryable, Session, serve};
use duet_protocol::Key;
use duet_protocol::messages::Feedback;

/// Sessions whose feedback is kept per bench (the oldest is forgotten beyond this).
pub const KEPT_SESSIONS: usize = 16;

/// Per bench, per session: the order it was first answered in and its feedback by `seq`.
type Board = BTreeMap<String, BTreeMap<String, (u64, BTreeMap<u64, Feedback>)>>;

/// The feedback given (see the module docs). Cloning shares it.
#[derive(Clone, Default)]
pub struct Answers {
    board: Arc<Mutex<Board>>,
}

impl Answers {
    fn lock(&self) -> MutexGuard<'_, Board> {
        // every update is completed under the lock: a poisoned board is still consistent
        self.board.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Keeps `f`, given to `bench` (a later answer to the same utterance replaces it).
    pub fn record(&self, bench: &str, f: &Feedback) {
        let mut board = self.lock();
        let sessions = board.entry(bench.to_string()).or_default();
        let next = sessions.values().map(|(o, _)| o + 1).max().unwrap_or(0);
        sessions
            .entry(f.session.clone())
            .or_insert_with(|| (next, BTreeMap::new()))
            .1
            .insert(f.seq, f.clone());
        while sessions.len() > KEPT_SESSIONS {
            let oldest = sessions
                .iter()
                .min_by_key(|(_, (o, _))| *o)
                .map(|(k, _)| k.clone());
            match oldest {
                Some(k) => sessions.remove(&k),
                None => break,
            };
        }
    }

    /// Every kept feedback of `bench` (all benches for `None`), by session then `seq`.
    pub fn of(&self, bench: Option<&str>) -> Vec<(String, Feedback)> {
        let board = self.lock();
        board
            .iter()
            .filter(|(b, _)| bench.is_none_or(|x| x == b.as_str()))
            .flat_map(|(b, sessions)| {
                sessions
                    .values()
                    .flat_map(|(_, by_seq)| by_seq.values().map(|f| (b.clone(), f.clone())))
            })
            .collect()
    }

    /// Answers queries on `duet/bench/*/feedback` (one bench's key, or the wildcard).
    pub async fn serve(&self, session: &Session) -> Result<Queryable, NetError> {
        let me = self.clone();
        serve(
            session,
            duet_protocol::keys::patterns::all_feedback(),
            move |asked| {
                let bench = match Key::parse(asked) {
                    Ok(Key::BenchFeedback { bench }) => Some(bench),
                    _ => None,
                };
                Ok(me
                    .of(bench.as_deref())
                    .into_iter()
                    .map(|(bench, f)| (Key::BenchFeedback { bench }, f))
                    .collect())
            },
        )
        .await
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fb(session: &str, seq: u64, text: &str) -> Feedback {
        Feedback {
            session: session.into(),
            seq,
            text: text.into(),
            tasks: vec![],
            constraints: vec![],
            notes: vec![],
            error: None,
        }
    }

    #[test]
    fn keeps_the_latest_answer_per_utterance_and_forgets_the_oldest_sessions() {
        let a = Answers::default();
        a.record("b", &fb("s0", 0, "first"));
        a.record("b", &fb("s0", 0, "again"));
        a.record("c", &fb("x", 0, "other bench"));
        for i in 1..=KEPT_SESSIONS {
            a.record("b", &fb(&format!("s{i}"), 0, "t"));
        }
        let b = a.of(Some("b"));
        assert_eq!(b.len(), KEPT_SESSIONS);
        assert!(b.iter().all(|(bench, f)| bench == "b" && f.session != "s0"));
        assert_eq!(a.of(Some("c")).len(), 1);
        assert_eq!(a.of(None).len(), KEPT_SESSIONS + 1);
        let c = Answers::default();
        c.record("b", &fb("s0", 0, "first"));
        c.record("b", &fb("s0", 0, "again"));
        assert_eq!(c.of(Some("b"))[0].1.text, "again");
    }
}
