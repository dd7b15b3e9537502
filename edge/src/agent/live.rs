//! A live bench: utterances typed on a line input (stdin), trigger presses as commands, the
//! tool poses published by the tracker itself on the bench's pose keys (the agent follows
//! them to report the tracker's rate).
//!
//! Input lines: any text is one utterance; `/press` and `/release` send a trigger event for
//! the device; `/status` reports the poses seen; `/end` (or end of input) ends the session.

use std::time::Duration;

use duet_net::{Session, Subscriber};
use duet_protocol::Key;
use duet_protocol::messages::{SessionBegin, SessionEnd, ToolPose, TriggerEvent, Utterance};
use duet_protocol::recording::Word;
use tokio::io::{AsyncBufRead, AsyncBufReadExt};

use crate::agent::error::AgentError;
use crate::agent::feedback::{FeedbackLog, format_feedback};
use crate::agent::publishers::BenchPublishers;
use crate::agent::replay::SECONDS_PER_WORD;
use crate::bench_log::BenchLog;

/// How a live session runs.
#[derive(Debug, Clone)]
pub struct LiveOptions {
    /// Bench name.
    pub bench: String,
    /// Session id.
    pub session: String,
    /// Reference frame of the tracker's poses.
    pub reference_frame: String,
    /// Tracked device whose trigger `/press` and `/release` operate.
    pub device: String,
    /// Wait this long for the planner before the first message of each key.
    pub match_timeout: Option<Duration>,
    /// Wait this long for the feedback on each utterance.
    pub feedback_timeout: Duration,
}

impl LiveOptions {
    /// Defaults: reference frame `bench`, device `tool`, 10 s for the planner, 5 s per
    /// feedback.
    pub fn new(bench: impl Into<String>, session: impl Into<String>) -> Self {
        LiveOptions {
            bench: bench.into(),
            session: session.into(),
            reference_frame: "bench".into(),
            device: "tool".into(),
            match_timeout: Some(Duration::from_secs(10)),
            feedback_timeout: Duration::from_secs(5),
        }
    }
}

/// What a live session sent and heard.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LiveReport {
    /// Utterances sent.
    pub utterances: u64,
    /// Trigger events sent.
    pub buttons: u64,
    /// Tracker poses seen on the bench's pose key.
    pub poses_seen: u64,
    /// Feedback received, in arrival order.
    pub feedback: Vec<duet_protocol::messages::Feedback>,
}

/// Runs a live session reading `input` line by line; `output` receives the text to show
/// (feedback, status). Everything sent is also served in the bench's
/// [`BenchLog`] for planner recovery while the session runs.
pub async fn live<R: AsyncBufRead + Unpin>(
    session: &Session,
    opts: &LiveOptions,
    input: R,
    mut output: impl FnMut(String),
) -> Result<LiveReport, AgentError> {
    let mut report = LiveReport::default();
    let mut feedback = FeedbackLog::follow(session, &opts.bench, &opts.session).await?;
    let poses = Subscriber::<ToolPose>::declare(
        session,
        Key::BenchPose {
            bench: opts.bench.clone(),
            device: opts.device.clone(),
        },
    )
    .await?;
    // what this bench published, served for a planner that missed some of it
    let log = BenchLog::new(&opts.bench);
    let _log_queryable = log.serve(session).await?;
    let mut pubs = BenchPublishers::new(session, log, &opts.bench, opts.match_timeout, false);
    pubs.begin(&SessionBegin {
        bench: opts.bench.clone(),
        session: opts.session.clone(),
        reference_frame: opts.reference_frame.clone(),
    })
    .await?;
    let start = tokio::time::Instant::now();
    let mut last_pose: Option<ToolPose> = None;
    let mut lines = input.lines();
    let mut line_no = 0usize;
    loop {
        line_no += 1;
        let line = match lines.next_line().await {
            Ok(Some(l)) => l,
            Ok(None) => break,
            Err(e) => {
                return Err(AgentError::Input {
                    line: line_no,
                    detail: e.to_string(),
                });
            }
        };
        while let Some(p) = poses.try_recv() {
            report.poses_seen += 1;
            last_pose = Some(p.msg);
        }
        let now = start.elapsed().as_secs_f64();
        let text = line.trim();
        match text {
            "" => continue,
            "/end" => break,
            "/press" | "/release" => {
                pubs.button(&TriggerEvent {
                    session: opts.session.clone(),
                    t: now,
                    device: opts.device.clone(),
                    pressed: text == "/press",
                })
                .await?;
                report.buttons += 1;
            }
            "/status" => output(match &last_pose {
                Some(p) => format!(
                    "tracker: {} poses of `{}` seen, last at t={:.2} p={:?}\n",
                    report.poses_seen, opts.device, p.t, p.pose.p
                ),
                None => format!("tracker: no pose of `{}` seen yet\n", opts.device),
            }),
            _ => {
                let u = utterance_now(&opts.session, report.utterances, text, now);
                pubs.utterance(&u).await?;
                report.utterances += 1;
                // show the answer to this utterance before reading the next one
                let want = u.seq;
                let deadline = tokio::time::Instant::now() + opts.feedback_timeout;
                while !feedback.answers().contains_key(&want) {
                    let left = deadline.saturating_duration_since(tokio::time::Instant::now());
                    match feedback.next(left).await {
                        Some(f) => {
                            output(format_feedback(&f));
                            report.feedback.push(f);
                        }
                        None => {
                            output(format!("[{want}] (no feedback from the planner yet)\n"));
                            break;
                        }
                    }
                }
            }
        }
    }
    pubs.end(&SessionEnd {
        bench: opts.bench.clone(),
        session: opts.session.clone(),
        t: start.elapsed().as_secs_f64(),
        utterances: report.utterances,
    })
    .await?;
    for f in feedback
        .wait_all(report.utterances, opts.feedback_timeout)
        .await
    {
        output(format_feedback(&f));
        report.feedback.push(f);
    }
    Ok(report)
}

/// An utterance typed at `now`: its words spread evenly over the time just before.
fn utterance_now(session: &str, seq: u64, text: &str, now: f64) -> Utterance {
    let words: Vec<&str> = text.split_whitespace().collect();
    let t = (now - words.len() as f64 * SECONDS_PER_WORD).max(0.0);
    let step = if words.is_empty() {
        0.0
    } else {
        (now - t) / words.len() as f64
    };
    Utterance {
        session: session.into(),
        seq,
        t,
        text: text.into(),
        words: words
            .iter()
            .enumerate()
            .map(|(i, w)| Word {
                w: (*w).to_string(),
                t0: t + i as f64 * step,
                t1: t + (i + 1) as f64 * step,
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn typed_words_end_at_now() {
        let u = utterance_now("s", 3, "glue a point here", 10.0);
        assert_eq!(u.seq, 3);
        assert_eq!(u.words.len(), 4);
        assert!((u.words[3].t1 - 10.0).abs() < 1e-9);
        assert!((u.t - (10.0 - 4.0 * SECONDS_PER_WORD)).abs() < 1e-9);
        let u = utterance_now("s", 0, "hi", 0.1);
        assert_eq!(u.t, 0.0);
    }
}
