//! Replaying a recording: [`schedule`] turns it into timed wire messages, [`replay`]
//! publishes them at their times (scaled by the speed).

use std::time::Duration;

use duet_net::Session;
use duet_protocol::messages::{
    Feedback, SessionBegin, SessionEnd, StaticFrame, ToolPose, TriggerEvent, Utterance,
};
use duet_protocol::{Record, Recording};

use crate::agent::error::AgentError;
use crate::agent::feedback::FeedbackLog;
use crate::agent::publishers::BenchPublishers;
use crate::bench_log::BenchLog;

/// Seconds per word assumed for an utterance without word times (when it ends).
pub const SECONDS_PER_WORD: f64 = 0.3;

/// How a replay runs.
#[derive(Debug, Clone)]
pub struct ReplayOptions {
    /// Session id (unique in the fleet).
    pub session: String,
    /// Playback speed: 1 is real time, 10 ten times faster.
    pub speed: f64,
    /// Wait this long for a subscriber (the planner) on each key before its first message;
    /// `None` publishes at once.
    pub match_timeout: Option<Duration>,
    /// Fail (rather than warn and go on) when nobody subscribed within `match_timeout`.
    pub require_subscriber: bool,
    /// After the session ends, wait this long for feedback on every utterance.
    pub feedback_timeout: Duration,
}

impl ReplayOptions {
    /// Real time, waiting up to 10 s for a planner, then 5 s for the last feedback.
    pub fn new(session: impl Into<String>) -> Self {
        ReplayOptions {
            session: session.into(),
            speed: 1.0,
            match_timeout: Some(Duration::from_secs(10)),
            require_subscriber: true,
            feedback_timeout: Duration::from_secs(5),
        }
    }
}

/// What a replay published and heard back.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReplayReport {
    /// Bench name (from the header).
    pub bench: String,
    /// Session id.
    pub session: String,
    /// Frames published.
    pub frames: u64,
    /// Poses published.
    pub poses: u64,
    /// Trigger events published.
    pub buttons: u64,
    /// Utterances published.
    pub utterances: u64,
    /// Feedback received (by utterance seq order of arrival).
    pub feedback: Vec<Feedback>,
    /// Wall-clock seconds the replay took.
    pub wall_seconds: f64,
}

/// One timed message of a session.
#[derive(Debug, Clone, PartialEq)]
pub enum Outgoing {
    /// A static frame.
    Frame(StaticFrame),
    /// A tool pose.
    Pose(ToolPose),
    /// A trigger event.
    Button(TriggerEvent),
    /// An utterance, sent when it ends.
    Utterance(Utterance),
}

/// The messages of a recording with their send times (session seconds), in send order:
/// records at their `t`, utterances when their last word ends. Per-device pose `seq` and
/// utterance `seq` count from 0.
pub fn schedule(recording: &Recording, session: &str) -> Vec<(f64, Outgoing)> {
    let mut out = Vec::with_capacity(recording.records.len());
    let mut pose_seq = std::collections::BTreeMap::<String, u64>::new();
    let mut utterance_seq = 0u64;
    for record in &recording.records {
        match record {
            Record::Header(_) => {}
            Record::Frame(f) => out.push((
                f.t,
                Outgoing::Frame(StaticFrame {
                    session: session.into(),
                    t: f.t,
                    name: f.name.clone(),
                    parent: f.parent.clone(),
                    pose: f.pose,
                }),
            )),
            Record::Pose(p) => {
                let seq = pose_seq.entry(p.device.clone()).or_insert(0);
                out.push((
                    p.t,
                    Outgoing::Pose(ToolPose {
                        session: session.into(),
                        t: p.t,
                        device: p.device.clone(),
                        parent: p.parent.clone(),
                        pose: p.pose,
                        seq: *seq,
                    }),
                ));
                *seq += 1;
            }
            Record::Button(b) => out.push((
                b.t,
                Outgoing::Button(TriggerEvent {
                    session: session.into(),
                    t: b.t,
                    device: b.device.clone(),
                    pressed: b.pressed,
                }),
            )),
            Record::Speech(s) => {
                let end = match s.words.last() {
                    Some(w) => w.t1.max(s.t),
                    None => s.t + s.text.split_whitespace().count() as f64 * SECONDS_PER_WORD,
                };
                out.push((
                    end,
                    Outgoing::Utterance(Utterance {
                        session: session.into(),
                        seq: utterance_seq,
                        t: s.t,
                        text: s.text.clone(),
                        words: s.words.clone(),
                    }),
                ));
                utterance_seq += 1;
            }
        }
    }
    // stable: records with equal times keep their file order
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

/// Publishes `recording` as bench `header.bench` would live: SessionBegin, every message at
/// its time divided by `speed`, SessionEnd; then waits for the feedback on every utterance.
/// `on_feedback` sees each feedback as it arrives. While it runs, the bench's [`BenchLog`]
/// (every message published so far) is served on `Key::BenchLog{bench}`, so a planner
/// restarted mid-session recovers what it missed.
pub async fn replay(
    session: &Session,
    recording: &Recording,
    opts: &ReplayOptions,
    mut on_feedback: impl FnMut(&Feedback),
) -> Result<ReplayReport, AgentError> {
    if !(opts.speed.is_finite() && opts.speed > 0.0) {
        return Err(AgentError::BadSpeed { speed: opts.speed });
    }
    let header = recording.header.as_ref().ok_or(AgentError::NoHeader)?;
    let bench = header.bench.clone();
    let plan = schedule(recording, &opts.session);
    let mut report = ReplayReport {
        bench: bench.clone(),
        session: opts.session.clone(),
        ..ReplayReport::default()
    };
    let mut feedback = FeedbackLog::follow(session, &bench, &opts.session).await?;
    let log = BenchLog::new(&bench);
    let _log_queryable = log.serve(session).await?;
    let mut pubs = BenchPublishers::new(
        session,
        log,
        &bench,
        opts.match_timeout,
        opts.require_subscriber,
    );
    pubs.begin(&SessionBegin {
        bench: bench.clone(),
        session: opts.session.clone(),
        reference_frame: header.reference_frame.clone(),
    })
    .await?;
    let start = tokio::time::Instant::now();
    for (t, msg) in &plan {
        let at = start + Duration::from_secs_f64((t / opts.speed).max(0.0));
        tokio::time::sleep_until(at).await;
        match msg {
            Outgoing::Frame(f) => {
                pubs.frame(f).await?;
                report.frames += 1;
            }
            Outgoing::Pose(p) => {
                pubs.pose(p).await?;
                report.poses += 1;
            }
            Outgoing::Button(b) => {
                pubs.button(b).await?;
                report.buttons += 1;
            }
            Outgoing::Utterance(u) => {
                pubs.utterance(u).await?;
                report.utterances += 1;
            }
        }
        for f in feedback.drain() {
            on_feedback(&f);
            report.feedback.push(f);
        }
    }
    let end_t = plan
        .last()
        .map(|(t, _)| *t)
        .unwrap_or(0.0)
        .max(recording.duration());
    pubs.end(&SessionEnd {
        bench: bench.clone(),
        session: opts.session.clone(),
        t: end_t,
        utterances: report.utterances,
    })
    .await?;
    for f in feedback
        .wait_all(report.utterances, opts.feedback_timeout)
        .await
    {
        on_feedback(&f);
        report.feedback.push(f);
    }
    report.wall_seconds = start.elapsed().as_secs_f64();
    Ok(report)
}

#[cfg(test)]
mod tests {
    use duet_protocol::Pose;
    use duet_protocol::recording::{ButtonRecord, Header, PoseRecord, SpeechRecord, Word};

    use super::*;

    fn rec() -> Recording {
        Recording {
            header: Some(Header {
                version: 1,
                bench: "bench-a".into(),
                reference_frame: "bench".into(),
            }),
            records: vec![
                Record::Pose(PoseRecord {
                    t: 0.5,
                    device: "tool".into(),
                    parent: "bench".into(),
                    pose: Pose::IDENTITY,
                }),
                Record::Speech(SpeechRecord {
                    t: 0.6,
                    text: "glue here".into(),
                    words: vec![
                        Word {
                            w: "glue".into(),
                            t0: 0.6,
                            t1: 0.8,
                        },
                        Word {
                            w: "here".into(),
                            t0: 0.8,
                            t1: 1.2,
                        },
                    ],
                }),
                Record::Button(ButtonRecord {
                    t: 1.0,
                    device: "tool".into(),
                    pressed: true,
                }),
                Record::Pose(PoseRecord {
                    t: 1.1,
                    device: "tool".into(),
                    parent: "bench".into(),
                    pose: Pose::IDENTITY,
                }),
                Record::Speech(SpeechRecord {
                    t: 2.0,
                    text: "then this".into(),
                    words: vec![],
                }),
            ],
        }
    }

    #[test]
    fn utterances_go_out_when_they_end_and_seqs_count() {
        let s = schedule(&rec(), "s1");
        let kinds: Vec<(f64, &str)> = s
            .iter()
            .map(|(t, m)| {
                (
                    *t,
                    match m {
                        Outgoing::Frame(_) => "frame",
                        Outgoing::Pose(_) => "pose",
                        Outgoing::Button(_) => "button",
                        Outgoing::Utterance(_) => "utterance",
                    },
                )
            })
            .collect();
        assert_eq!(
            kinds,
            vec![
                (0.5, "pose"),
                (1.0, "button"),
                (1.1, "pose"),
                (1.2, "utterance"),
                (2.0 + 2.0 * SECONDS_PER_WORD, "utterance"),
            ]
        );
        let seqs: Vec<u64> = s
            .iter()
            .filter_map(|(_, m)| match m {
                Outgoing::Pose(p) => Some(p.seq),
                Outgoing::Utterance(u) => Some(100 + u.seq),
                _ => None,
            })
            .collect();
        assert_eq!(seqs, vec![0, 1, 100, 101]);
    }
}
