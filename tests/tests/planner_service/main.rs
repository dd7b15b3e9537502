//! The planner service over real Zenoh on loopback: showcase replay with feedback per
//! utterance, a rejected utterance, fleet templates across benches and planner instances,
//! recovery (`recovery`: a planner held up under a flood, the lost end of a session, a
//! planner killed and restarted mid-replay, each recovering from the bench agent's log),
//! and jobs from a plain Zenoh client (`jobs`, with the test planner of `planner`).
//! Every await has a timeout (`within`).

#![allow(clippy::unwrap_used)]

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

use duet_edge::agent::{ReplayOptions, ReplayReport};
use duet_net::testing::within;
use duet_net::{LocalNet, Publisher, Session, Subscriber, get, get_one, put, serve};
use duet_planner::service::{Budget, PlannerService, ServiceOptions};
use duet_protocol::keys::patterns;
use duet_protocol::messages::{
    ArmTrajectory, DetectedFrames, ExecutionState, ExecutionStatus, Feedback, Job, JobState,
    JobStatus, PlanMessage, ProblemMessage, ProblemRef, TemplateMessage, WorkcellDescription,
};
use duet_protocol::recording::{ButtonRecord, FrameRecord, Header, PoseRecord, SpeechRecord};
use duet_protocol::{Key, Plan, Pose, Problem, Record, Recording, ScheduledAction, Trajectory};

const T: Duration = Duration::from_secs(20);

fn recording(n: u32) -> Recording {
    let path = format!(
        "{}/../recordings/showcase{n}.jsonl",
        env!("CARGO_MANIFEST_DIR")
    );
    duet_edge::read_recording(&path).unwrap()
}

/// How the tests replay a session through the real bench agent (`duet_edge::agent::replay`,
/// which serves its `BenchLog` for recovery): waits up to `T` for the planner on each key
/// and for the last feedback.
fn replay_opts(id: &str, speed: f64) -> ReplayOptions {
    let mut o = ReplayOptions::new(id);
    o.speed = speed;
    o.match_timeout = Some(T);
    o.feedback_timeout = T;
    o
}

/// Replays `rec` as session `id` at `speed` through the bench agent.
async fn replay(s: &Session, rec: &Recording, id: &str, speed: f64) -> ReplayReport {
    within(
        Duration::from_secs(90),
        duet_edge::agent::replay(s, rec, &replay_opts(id, speed), |_| {}),
    )
    .await
    .unwrap()
}

async fn feedback_sub(s: &Session, bench: &str) -> Subscriber<Feedback> {
    within(
        T,
        Subscriber::declare(
            s,
            Key::BenchFeedback {
                bench: bench.into(),
            },
        ),
    )
    .await
    .unwrap()
}

async fn collect_feedback(sub: &Subscriber<Feedback>, session: &str, n: usize) -> Vec<Feedback> {
    let mut out: Vec<Feedback> = Vec::new();
    while out.len() < n {
        let f = within(T, sub.recv()).await.unwrap().msg;
        if f.session == session {
            out.push(f);
        }
    }
    out
}

/// Waits until the stored problem of `id` (fetched with `get`, as a late joiner does)
/// satisfies `ok`.
async fn wait_problem(s: &Session, id: &str, ok: impl Fn(&Problem) -> bool) -> Problem {
    let deadline = Instant::now() + T;
    loop {
        let key = Key::Problem { id: id.into() };
        if let Ok(p) = get_one::<ProblemMessage>(s, &key, Duration::from_secs(2)).await {
            if ok(&p.problem) {
                return p.problem;
            }
        }
        assert!(
            Instant::now() < deadline,
            "problem {id} never became as expected"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

fn opts(dir: &Path, file: &str) -> ServiceOptions {
    let mut o = ServiceOptions::new(dir.join(file));
    o.fetch_timeout = Duration::from_secs(1);
    o
}

async fn start(s: &Session, o: ServiceOptions) -> PlannerService {
    within(
        T,
        PlannerService::start(s, o, Arc::new(planner::sequential)),
    )
    .await
    .unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_replayed_showcase_gets_feedback_per_utterance_and_the_compiled_problem() {
    let dir = tempfile::tempdir().unwrap();
    let net = within(T, LocalNet::start()).await.unwrap();
    let (ps, bs) = (
        within(T, net.join()).await.unwrap(),
        within(T, net.join()).await.unwrap(),
    );
    let planner = start(&ps, opts(dir.path(), "p.redb")).await;
    let fb = feedback_sub(&bs, "bench-a").await;
    let rec = recording(4);
    // 20x real time: 3 minutes of teaching in ~9 s
    let sent = Instant::now();
    let report = replay(&bs, &rec, "s4", 20.0).await;
    assert_eq!(report.utterances, 12);
    let feedback = collect_feedback(&fb, "s4", report.utterances as usize).await;
    let wall = sent.elapsed();
    assert_eq!(feedback.len(), 12);
    for (i, f) in feedback.iter().enumerate() {
        assert_eq!(f.seq, i as u64, "feedback in utterance order");
        assert_eq!(f.error, None, "utterance {i}: {}", f.text);
    }
    assert!(feedback[2].tasks.len() >= 2, "{:?}", feedback[2]);
    assert!(
        !feedback[3].notes.is_empty(),
        "a template note: {:?}",
        feedback[3]
    );
    let expected = duet_planner::language::compile(&rec).unwrap();
    let got = wait_problem(&bs, "s4", |p| p.ovcs.len() == expected.ovcs.len()).await;
    assert_eq!(got, expected);
    let templates: Vec<TemplateMessage> = within(
        T,
        get(&bs, patterns::all_templates(), Duration::from_secs(2)),
    )
    .await
    .unwrap()
    .into_iter()
    .map(|r| r.msg)
    .collect();
    let mut names: Vec<(String, u32)> = templates
        .iter()
        .map(|t| (t.name.clone(), t.version))
        .collect();
    names.sort();
    assert_eq!(
        names,
        vec![
            ("glue a big bolt".into(), 1),
            ("glue a small bolt".into(), 1)
        ]
    );
    eprintln!(
        "showcase 4 at 20x: {} utterances answered, replay+feedback {wall:?}",
        feedback.len()
    );
    planner.stop().await;
}

fn p(x: f64, y: f64) -> Pose {
    Pose {
        p: [x, y, 0.05],
        q: [1.0, 0.0, 0.0, 0.0],
    }
}

/// A tiny session at `bench`: a workpiece frame, one press per `here` (cycling through
/// `spots`), the tool stream going on past each utterance, then the next.
fn small_recording(bench: &str, spots: &[(f64, f64)], texts: &[&str]) -> Recording {
    let mut records = vec![Record::Frame(FrameRecord {
        t: 0.0,
        name: "workpiece".into(),
        parent: "bench".into(),
        pose: Pose {
            p: [0.55, 0.02, 0.03],
            q: [0.0, 0.0, 0.0, 1.0],
        },
    })];
    let pose = |t: f64, (x, y): (f64, f64)| {
        Record::Pose(PoseRecord {
            t,
            device: "tool".into(),
            parent: "bench".into(),
            pose: p(x, y),
        })
    };
    let button = |t: f64, pressed: bool| {
        Record::Button(ButtonRecord {
            t,
            device: "tool".into(),
            pressed,
        })
    };
    let mut t = 0.0;
    let mut spot = spots.iter().cycle();
    for text in texts {
        let t0 = t + 0.5;
        let mut wt = t0;
        let mut words = Vec::new();
        for w in text.split_whitespace() {
            words.push(duet_protocol::recording::Word {
                w: w.to_string(),
                t0: wt,
                t1: wt + 0.3,
            });
            if w == "here" {
                let at = *spot.next().unwrap();
                records.push(pose(wt, at));
                records.push(button(wt + 0.05, true));
                records.push(pose(wt + 0.1, at));
                records.push(button(wt + 0.15, false));
                records.push(pose(wt + 0.2, at));
            }
            wt += 0.3;
        }
        records.push(Record::Speech(SpeechRecord {
            t: t0,
            text: text.to_string(),
            words,
        }));
        // the stream goes on past ready_at (last word + 1.5 s)
        for k in 0..12 {
            records.push(pose(wt + 0.2 * k as f64, (0.3, 0.0)));
        }
        t = wt + 2.4;
    }
    records.sort_by(|a, b| a.t().total_cmp(&b.t()));
    Recording {
        header: Some(Header {
            version: 1,
            bench: bench.into(),
            reference_frame: "bench".into(),
        }),
        records,
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_bad_utterance_gets_an_error_and_changes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let net = within(T, LocalNet::start()).await.unwrap();
    let (ps, bs) = (
        within(T, net.join()).await.unwrap(),
        within(T, net.join()).await.unwrap(),
    );
    let planner = start(&ps, opts(dir.path(), "p.redb")).await;
    let fb = feedback_sub(&bs, "bench-a").await;
    let rec = small_recording(
        "bench-a",
        &[(0.5, 0.0), (0.6, 0.1)],
        &[
            "first glue a point here and then glue a point here",
            "glue a frobnicator here",
        ],
    );
    replay(&bs, &rec, "bad", 50.0).await;
    let feedback = collect_feedback(&fb, "bad", 2).await;
    assert_eq!(feedback[0].error, None);
    assert_eq!(feedback[0].tasks.len(), 2);
    let err = feedback[1].error.clone().expect("an error");
    assert!(err.contains("frobnicator"), "{err}");
    let problem = wait_problem(&bs, "bad", |_| true).await;
    assert_eq!(problem.ovcs.len(), 2, "the bad utterance added nothing");
    assert_eq!(problem.constraints.len(), 1);
    planner.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_template_taught_at_bench_a_is_used_at_bench_b_through_another_planner() {
    let dir = tempfile::tempdir().unwrap();
    let net = within(T, LocalNet::start()).await.unwrap();
    let s1 = within(T, net.join()).await.unwrap();
    let s2 = within(T, net.join()).await.unwrap();
    let bs = within(T, net.join()).await.unwrap();
    let mut o1 = opts(dir.path(), "p1.redb");
    o1.benches = Some(vec!["bench-a".into()]);
    o1.name = "p1".into();
    let mut o2 = opts(dir.path(), "p2.redb");
    o2.benches = Some(vec!["bench-b".into()]);
    o2.name = "p2".into();
    o2.jobs = false;
    let p1 = start(&s1, o1).await;
    let p2 = start(&s2, o2.clone()).await;
    let fa = feedback_sub(&bs, "bench-a").await;
    replay(&bs, &recording(4), "a1", 1000.0).await;
    collect_feedback(&fa, "a1", 12).await;
    // p2 has the library (subscription), survives a restart, and seeds bench-b's session
    let deadline = Instant::now() + T;
    while p2.store().latest_templates().unwrap().len() < 2 {
        assert!(Instant::now() < deadline, "p2 never got the templates");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    within(T, p2.stop()).await;
    let p2 = start(&s2, o2).await;
    assert_eq!(p2.store().latest_templates().unwrap().len(), 2);
    let fb = feedback_sub(&bs, "bench-b").await;
    let rec = small_recording("bench-b", &[(0.5, 0.05)], &["glue a small bolt here"]);
    replay(&bs, &rec, "b1", 50.0).await;
    let f = collect_feedback(&fb, "b1", 1).await;
    assert_eq!(f[0].error, None, "{:?}", f[0]);
    assert!(!f[0].tasks.is_empty(), "{:?}", f[0]);
    let problem = wait_problem(&bs, "b1", |p| !p.ovcs.is_empty()).await;
    assert!(problem.templates.contains_key("glue a small bolt"));
    assert!(
        problem
            .ovcs
            .iter()
            .any(|o| o.actions.iter().any(|a| a.kind == "pick"))
    );
    p1.stop().await;
    p2.stop().await;
}

mod jobs;
mod planner;
mod recovery;
