//! One typed publisher per bench key, declared on first use and (optionally) waited on until
//! it matches before its first put; every message put is then recorded in the bench's
//! [`BenchLog`] (served on `Key::BenchLog`), so a planner that missed it recovers it.

use std::collections::BTreeMap;
use std::time::Duration;

use duet_net::{NetError, Publisher, Session};
use duet_protocol::messages::{
    SessionBegin, SessionEnd, StaticFrame, ToolPose, TriggerEvent, Utterance,
};
use duet_protocol::{Key, WireMessage};

use crate::agent::error::AgentError;
use crate::bench_log::BenchLog;

/// The bench's publishers, one per key, and the log of what they published.
pub(crate) struct BenchPublishers {
    session: Session,
    log: BenchLog,
    bench: String,
    match_timeout: Option<Duration>,
    require_match: bool,
    session_key: Option<Publisher<SessionBegin>>,
    session_end: Option<Publisher<SessionEnd>>,
    frames: BTreeMap<String, Publisher<StaticFrame>>,
    poses: BTreeMap<String, Publisher<ToolPose>>,
    buttons: BTreeMap<String, Publisher<TriggerEvent>>,
    speech: Option<Publisher<Utterance>>,
}

impl BenchPublishers {
    pub(crate) fn new(
        session: &Session,
        log: BenchLog,
        bench: &str,
        match_timeout: Option<Duration>,
        require_match: bool,
    ) -> Self {
        BenchPublishers {
            session: session.clone(),
            log,
            bench: bench.to_string(),
            match_timeout,
            require_match,
            session_key: None,
            session_end: None,
            frames: BTreeMap::new(),
            poses: BTreeMap::new(),
            buttons: BTreeMap::new(),
            speech: None,
        }
    }

    async fn declare<T: WireMessage>(&self, key: Key) -> Result<Publisher<T>, AgentError> {
        let p = Publisher::<T>::declare(&self.session, key).await?;
        if let Some(timeout) = self.match_timeout {
            match p.wait_matched(timeout).await {
                Ok(()) => {}
                Err(NetError::Timeout { key, .. }) if self.require_match => {
                    return Err(AgentError::NoSubscriber {
                        key,
                        seconds: timeout.as_secs_f64(),
                    });
                }
                Err(NetError::Timeout { key, .. }) => {
                    tracing::warn!(%key, "no subscriber yet; publishing anyway");
                }
                Err(e) => return Err(e.into()),
            }
        }
        Ok(p)
    }

    pub(crate) async fn begin(&mut self, msg: &SessionBegin) -> Result<(), AgentError> {
        if self.session_key.is_none() {
            let key = Key::BenchSession {
                bench: self.bench.clone(),
            };
            self.session_key = Some(self.declare(key).await?);
        }
        if let Some(p) = self.session_key.as_mut() {
            p.put(msg).await?;
            self.log.begin(msg);
        }
        Ok(())
    }

    pub(crate) async fn end(&mut self, msg: &SessionEnd) -> Result<(), AgentError> {
        if self.session_end.is_none() {
            let key = Key::BenchSession {
                bench: self.bench.clone(),
            };
            self.session_end = Some(self.declare(key).await?);
        }
        if let Some(p) = self.session_end.as_mut() {
            p.put(msg).await?;
            self.log.end(msg);
        }
        Ok(())
    }

    pub(crate) async fn frame(&mut self, msg: &StaticFrame) -> Result<(), AgentError> {
        if !self.frames.contains_key(&msg.name) {
            let key = Key::BenchFrame {
                bench: self.bench.clone(),
                name: msg.name.clone(),
            };
            let p = self.declare(key).await?;
            self.frames.insert(msg.name.clone(), p);
        }
        if let Some(p) = self.frames.get_mut(&msg.name) {
            p.put(msg).await?;
            self.log.frame(msg);
        }
        Ok(())
    }

    pub(crate) async fn pose(&mut self, msg: &ToolPose) -> Result<(), AgentError> {
        if !self.poses.contains_key(&msg.device) {
            let key = Key::BenchPose {
                bench: self.bench.clone(),
                device: msg.device.clone(),
            };
            let p = self.declare(key).await?;
            self.poses.insert(msg.device.clone(), p);
        }
        if let Some(p) = self.poses.get_mut(&msg.device) {
            p.put(msg).await?;
            self.log.pose(msg);
        }
        Ok(())
    }

    pub(crate) async fn button(&mut self, msg: &TriggerEvent) -> Result<(), AgentError> {
        if !self.buttons.contains_key(&msg.device) {
            let key = Key::BenchButton {
                bench: self.bench.clone(),
                device: msg.device.clone(),
            };
            let p = self.declare(key).await?;
            self.buttons.insert(msg.device.clone(), p);
        }
        if let Some(p) = self.buttons.get_mut(&msg.device) {
            p.put(msg).await?;
            self.log.button(msg);
        }
        Ok(())
    }

    pub(crate) async fn utterance(&mut self, msg: &Utterance) -> Result<(), AgentError> {
        if self.speech.is_none() {
            let key = Key::BenchSpeech {
                bench: self.bench.clone(),
            };
            self.speech = Some(self.declare(key).await?);
        }
        if let Some(p) = self.speech.as_mut() {
            p.put(msg).await?;
            self.log.utterance(msg);
        }
        Ok(())
    }
}
