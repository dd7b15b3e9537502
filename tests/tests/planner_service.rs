//! The planner service over real Zenoh on loopback: showcase replay with feedback per
//! utterance, a rejected utterance, fleet templates across benches and planner instances,
//! a planner killed and restarted mid-replay (it recovers what it missed from the bench
//! agent's log), and jobs from a plain Zenoh client.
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

/// A planner held up inside its loop (here by a bench log that answers too slowly) while a
/// bench floods it must still answer every utterance. Zenoh closes a link whose reliable
/// (blocking) messages wait more than 5 s for room; a planner whose queues filled up while
/// its loop was busy lost its link to the hub, and with it the rest of the session (a CI
/// flake under load: two answers of twelve at 1000x speed).
#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_planner_held_up_while_a_bench_floods_it_still_answers_every_utterance() {
    use duet_protocol::messages::{SessionBegin, SessionEnd, SessionLog, ToolPose, Utterance};
    const POSES: u64 = 20_000;
    let dir = tempfile::tempdir().unwrap();
    let net = within(T, LocalNet::start()).await.unwrap();
    let ps = within(T, net.join()).await.unwrap();
    let bs = within(T, net.join()).await.unwrap();
    let ls = within(T, net.join()).await.unwrap();
    let bench = "bench-a".to_string();
    // answers only after the planner gave up waiting for it (`fetch_timeout` below)
    let _slow_log = within(
        T,
        serve(
            &ls,
            Key::BenchLog {
                bench: bench.clone(),
            },
            |_| {
                std::thread::sleep(Duration::from_secs(8));
                Ok(Vec::<(Key, SessionLog)>::new())
            },
        ),
    )
    .await
    .unwrap();
    let mut o = opts(dir.path(), "p.redb");
    o.fetch_timeout = Duration::from_secs(7); // longer than zenoh's 5 s
    let planner = start(&ps, o).await;
    let fb = feedback_sub(&bs, &bench).await;
    let id = "flood".to_string();
    let pose = {
        let id = id.clone();
        move |seq: u64| ToolPose {
            session: id.clone(),
            t: seq as f64 * 0.001,
            device: "tool".into(),
            parent: "bench".into(),
            pose: p(0.5, 0.0),
            seq,
        }
    };
    let utterance = |seq: u64, t: f64| Utterance {
        session: id.clone(),
        seq,
        t,
        text: "glue a point".into(),
        words: Vec::new(),
    };
    let pose_key = Key::BenchPose {
        bench: bench.clone(),
        device: "tool".into(),
    };
    let mut poses = within(T, Publisher::<ToolPose>::declare(&bs, pose_key))
        .await
        .unwrap();
    within(T, poses.wait_matched(T)).await.unwrap();
    // seq 1 first: a gap, so the planner asks the (slow) bench log and is held up
    poses.put(&pose(1)).await.unwrap();
    let session_key = Key::BenchSession {
        bench: bench.clone(),
    };
    let speech_key = Key::BenchSpeech {
        bench: bench.clone(),
    };
    let begin = SessionBegin {
        bench: bench.clone(),
        session: id.clone(),
        reference_frame: "bench".into(),
    };
    put(&bs, &session_key, &begin).await.unwrap();
    poses.put(&pose(0)).await.unwrap();
    put(&bs, &speech_key, &utterance(0, 0.0)).await.unwrap();
    // the flood: the publisher blocks while the planner's queues are full
    let flood = {
        let (bs, id, bench) = (bs.clone(), id.clone(), bench.clone());
        let mid = utterance(1, (POSES / 2) as f64 * 0.001);
        tokio::spawn(async move {
            for seq in 2..POSES {
                poses.put(&pose(seq)).await.unwrap();
                if seq == POSES / 2 {
                    put(&bs, &speech_key, &mid).await.unwrap();
                }
            }
            let end = SessionEnd {
                bench,
                session: id,
                t: POSES as f64 * 0.001,
                utterances: 2,
            };
            put(&bs, &session_key, &end).await.unwrap();
        })
    };
    let answers = collect_feedback(&fb, &id, 2).await;
    assert_eq!(
        answers.iter().map(|f| f.seq).collect::<Vec<_>>(),
        vec![0, 1]
    );
    within(T, flood).await.unwrap();
    planner.stop().await;
}

/// Messages lost at the end of a session (no later message shows the gap) are fetched from
/// the bench's log once the session has gone quiet: the planner answers the last utterance
/// and closes the session.
#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn the_lost_end_of_a_session_is_recovered_from_the_bench_log_once_it_goes_quiet() {
    use duet_edge::agent::{Outgoing, schedule};
    use duet_edge::bench_log::BenchLog;
    use duet_protocol::messages::{SessionBegin, SessionEnd};
    let dir = tempfile::tempdir().unwrap();
    let net = within(T, LocalNet::start()).await.unwrap();
    let ps = within(T, net.join()).await.unwrap();
    let bs = within(T, net.join()).await.unwrap();
    let bench = "bench-a".to_string();
    let log = BenchLog::new(&bench);
    let _served = within(T, log.serve(&bs)).await.unwrap();
    let planner = start(&ps, opts(dir.path(), "p.redb")).await;
    let fb = feedback_sub(&bs, &bench).await;
    let id = "quiet".to_string();
    let rec = small_recording(
        &bench,
        &[(0.5, 0.0), (0.6, 0.1)],
        &["glue a point here", "glue a point here"],
    );
    let plan = schedule(&rec, &id);
    let second = plan
        .iter()
        .filter_map(|(t, m)| matches!(m, Outgoing::Utterance(u) if u.seq == 1).then_some(*t))
        .next()
        .unwrap();
    let begin = SessionBegin {
        bench: bench.clone(),
        session: id.clone(),
        reference_frame: "bench".into(),
    };
    let session_key = Key::BenchSession {
        bench: bench.clone(),
    };
    // every subscriber is known before the first put (zenoh drops a put nobody matches yet)
    let probe = within(
        T,
        Publisher::<SessionBegin>::declare(&bs, session_key.clone()),
    )
    .await
    .unwrap();
    within(T, probe.wait_matched(T)).await.unwrap();
    put(&bs, &session_key, &begin).await.unwrap();
    log.begin(&begin);
    // published and logged: everything before the second utterance; logged only (lost on
    // the way): the second utterance, the stream after it and the end
    for (t, m) in &plan {
        let published = *t < second;
        let b = bench.clone();
        match m {
            Outgoing::Frame(f) => {
                log.frame(f);
                if published {
                    let k = Key::BenchFrame {
                        bench: b,
                        name: f.name.clone(),
                    };
                    put(&bs, &k, f).await.unwrap();
                }
            }
            Outgoing::Pose(x) => {
                log.pose(x);
                if published {
                    let k = Key::BenchPose {
                        bench: b,
                        device: x.device.clone(),
                    };
                    put(&bs, &k, x).await.unwrap();
                }
            }
            Outgoing::Button(x) => {
                log.button(x);
                if published {
                    let k = Key::BenchButton {
                        bench: b,
                        device: x.device.clone(),
                    };
                    put(&bs, &k, x).await.unwrap();
                }
            }
            Outgoing::Utterance(u) => {
                log.utterance(u);
                if published {
                    put(&bs, &Key::BenchSpeech { bench: b }, u).await.unwrap();
                }
            }
        }
    }
    log.end(&SessionEnd {
        bench: bench.clone(),
        session: id.clone(),
        t: rec.duration(),
        utterances: 2,
    });
    let answers = collect_feedback(&fb, &id, 2).await;
    assert_eq!(answers.iter().map(|f| f.seq).collect::<Vec<_>>(), [0, 1]);
    assert!(answers.iter().all(|f| f.error.is_none()), "{answers:?}");
    let expected = duet_planner::language::compile(&rec).unwrap();
    let got = wait_problem(&bs, &id, |p| p.ovcs.len() == 2).await;
    assert_eq!(got, expected);
    planner.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_planner_killed_and_restarted_mid_replay_loses_no_utterance() {
    let dir = tempfile::tempdir().unwrap();
    let net = within(T, LocalNet::start()).await.unwrap();
    let ps = within(T, net.join()).await.unwrap();
    let bs = within(T, net.join()).await.unwrap();
    let o = opts(dir.path(), "p.redb");
    let planner = start(&ps, o.clone()).await;
    let fb = feedback_sub(&bs, "bench-a").await;
    let rec = recording(4);
    let bench = bs.clone();
    // the real bench agent: it keeps publishing (and logging) while the planner is down
    let replay = tokio::spawn(async move {
        duet_edge::agent::replay(&bench, &rec, &replay_opts("k4", 40.0), |_| {}).await
    });
    // after 4 answered utterances (2 templates taught), the planner dies
    collect_feedback(&fb, "k4", 4).await;
    within(T, planner.kill()).await;
    tokio::time::sleep(Duration::from_millis(600)).await; // the bench goes on meanwhile
    let planner = start(&ps, o).await;
    let report = within(Duration::from_secs(90), replay)
        .await
        .unwrap()
        .unwrap();
    assert_eq!(report.utterances, 12);
    // every utterance was answered (some by the restarted planner, from the bench's log)
    let answered: std::collections::BTreeSet<u64> = report.feedback.iter().map(|f| f.seq).collect();
    assert_eq!(answered, (0..12).collect(), "{:?}", report.feedback);
    assert!(report.feedback.iter().all(|f| f.error.is_none()));
    let expected = duet_planner::language::compile(&recording(4)).unwrap();
    let got = wait_problem(&bs, "k4", |p| p.ovcs.len() == expected.ovcs.len()).await;
    assert_eq!(got, expected);
    let t = planner.store().latest_templates().unwrap();
    assert_eq!(
        t.keys().cloned().collect::<Vec<_>>(),
        ["glue a big bolt", "glue a small bolt"]
    );
    assert!(
        t.values().all(|t| t.version == 1),
        "a replay makes no new versions"
    );
    planner.stop().await;
}

/// A workcell as a factory network sees it: description and detected frames served, its
/// trajectories checked against the arm limits and "executed" (status Done).
async fn fake_workcell(
    s: &Session,
    file: &str,
) -> (
    Vec<duet_net::Queryable>,
    tokio::task::JoinHandle<Vec<ArmTrajectory>>,
) {
    let path = format!("{}/../workcells/{file}", env!("CARGO_MANIFEST_DIR"));
    let cell = duet_robots::Workcell::load(&path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let mut urdfs = BTreeMap::new();
    let dir = Path::new(&path).parent().unwrap().to_path_buf();
    for line in text.lines().filter(|l| l.starts_with("urdf")) {
        let rel = line.split('"').nth(1).unwrap().to_string();
        urdfs.insert(
            rel.clone(),
            std::fs::read_to_string(dir.join(&rel)).unwrap(),
        );
    }
    let name = cell.name().to_string();
    let desc = WorkcellDescription {
        workcell: name.clone(),
        config_toml: text,
        urdfs,
        arms: vec![],
    };
    let frames = DetectedFrames {
        workcell: name.clone(),
        frames: cell
            .frames()
            .iter()
            .map(|(k, iso)| {
                (
                    k.clone(),
                    duet_protocol::FrameDef {
                        parent: "world".into(),
                        pose: duet_robots::pose_from_isometry(iso),
                    },
                )
            })
            .collect(),
    };
    let dk = Key::WorkcellDescription { cell: name.clone() };
    let q1 = within(
        T,
        serve(s, dk.clone(), move |_| Ok(vec![(dk.clone(), desc.clone())])),
    )
    .await
    .unwrap();
    let fk = Key::WorkcellFrames { cell: name.clone() };
    let q2 = within(
        T,
        serve(s, fk.clone(), move |_| {
            Ok(vec![(fk.clone(), frames.clone())])
        }),
    )
    .await
    .unwrap();
    let sub = within(
        T,
        Subscriber::<ArmTrajectory>::declare(s, patterns::workcell_trajectories(&name)),
    )
    .await
    .unwrap();
    let s = s.clone();
    let task = tokio::spawn(async move {
        let at = sub.recv_timeout(Duration::from_secs(60)).await.unwrap().msg;
        let (_, arm) = cell.arm(&at.arm).unwrap();
        let limits = duet_robots::trajectory_check::TrajectoryLimits::of_arm(arm);
        let ok = duet_robots::trajectory_check::check_trajectory(&at.trajectory, &limits);
        let status = ExecutionStatus {
            workcell: name.clone(),
            plan: at.plan.clone(),
            state: if ok.is_ok() {
                ExecutionState::Done
            } else {
                ExecutionState::Rejected
            },
            message: format!("{ok:?}"),
        };
        put(&s, &Key::WorkcellStatus { cell: name.clone() }, &status)
            .await
            .unwrap();
        vec![at]
    });
    (vec![q1, q2], task)
}

async fn job_states(sub: &Subscriber<JobStatus>, id: &str) -> Vec<JobStatus> {
    let mut out: Vec<JobStatus> = Vec::new();
    loop {
        let s = within(Duration::from_secs(60), sub.recv())
            .await
            .unwrap()
            .msg;
        if s.id != id {
            continue;
        }
        let end = matches!(s.state, JobState::Done | JobState::Failed);
        out.push(s);
        if end {
            return out;
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn jobs_from_a_plain_zenoh_client_reach_done_or_fail_with_a_reason() {
    let dir = tempfile::tempdir().unwrap();
    let net = within(T, LocalNet::start()).await.unwrap();
    let ps = within(T, net.join()).await.unwrap();
    let factory = within(T, net.join()).await.unwrap();
    let ws = within(T, net.join()).await.unwrap();
    let planner = start(&ps, opts(dir.path(), "p.redb")).await;
    let (_q, cell) = fake_workcell(&ws, "cell-b.toml").await;
    let problem = duet_planner::language::compile(&recording(1)).unwrap();
    let statuses = within(
        T,
        Subscriber::<JobStatus>::declare(&factory, patterns::all_job_statuses()),
    )
    .await
    .unwrap();
    let plans = within(
        T,
        Subscriber::<PlanMessage>::declare(&factory, Key::Plan { id: "j1".into() }),
    )
    .await
    .unwrap();
    let submit = |id: &str, problem: ProblemRef, workcell: &str| Job {
        id: id.into(),
        problem,
        workcell: workcell.into(),
        time_limit: Some(5.0),
        execute: true,
        move_limit: Some(4321),
        node_limit: Some(765),
    };
    let mut submitter = within(
        T,
        Publisher::<Job>::declare(&factory, Key::JobSubmit { id: "j1".into() }),
    )
    .await
    .unwrap();
    within(T, submitter.wait_matched(T)).await.unwrap();
    within(
        T,
        submitter.put(&submit("j1", ProblemRef::Inline(problem.clone()), "cell-b")),
    )
    .await
    .unwrap();
    let states = job_states(&statuses, "j1").await;
    let seq: Vec<JobState> = states.iter().map(|s| s.state).collect();
    let last = states.last().unwrap();
    assert_eq!(last.state, JobState::Done, "{last:?}");
    for want in [
        JobState::Queued,
        JobState::Grounding,
        JobState::Solving,
        JobState::Published,
    ] {
        assert!(seq.contains(&want), "{seq:?}");
    }
    assert!(last.makespan.unwrap() > 0.0);
    // the job's work limits reached the planning function
    let want = Budget {
        time_limit: 5.0,
        move_limit: Some(4321),
        node_limit: Some(765),
    };
    assert!(
        planner::budgets().contains(&want),
        "{:?}",
        planner::budgets()
    );
    let plan = within(T, plans.recv()).await.unwrap().msg.plan;
    assert_eq!(plan.schedule.len(), 23);
    let executed = within(T, cell).await.unwrap();
    assert_eq!(executed[0].plan, "j1");
    // a late joiner gets the plan and the trajectories from the planner's queryables
    let stored: PlanMessage = within(
        T,
        get_one(
            &factory,
            &Key::Plan { id: "j1".into() },
            Duration::from_secs(2),
        ),
    )
    .await
    .unwrap();
    assert_eq!(stored.plan, plan);
    let trajs = within(
        T,
        get::<ArmTrajectory>(
            &factory,
            patterns::workcell_trajectories("cell-b"),
            Duration::from_secs(2),
        ),
    )
    .await
    .unwrap();
    assert_eq!(trajs.len(), plan.trajectories.len());

    for (id, pref, cell, needle) in [
        (
            "j2",
            ProblemRef::Stored("no-such-problem".into()),
            "cell-b",
            "no-such-problem",
        ),
        (
            "j3",
            ProblemRef::Inline(problem.clone()),
            "ghost-cell",
            "not answering",
        ),
    ] {
        let mut p = within(
            T,
            Publisher::<Job>::declare(&factory, Key::JobSubmit { id: id.into() }),
        )
        .await
        .unwrap();
        within(T, p.wait_matched(T)).await.unwrap();
        within(T, p.put(&submit(id, pref, cell))).await.unwrap();
        let states = job_states(&statuses, id).await;
        let last = states.last().unwrap();
        assert_eq!(last.state, JobState::Failed);
        assert!(last.message.contains(needle), "{}", last.message);
    }
    planner.stop().await;
}

/// A simple but real planner for the tests: every action on the first capable arm, in the
/// taught order, at its first candidate location; straight joint-space moves between IK
/// solutions, each time-scaled (time-optimal, clarabel) by `duet_planner::timescale`, with
/// dwells for the actions.
mod planner {
    use super::*;
    use duet_planner::timescale::{JointPath, Limits, Options, time_optimal};
    use duet_robots::Workcell;

    const DT: f64 = 0.05;

    /// Every budget `sequential` was called with, in this test binary.
    static BUDGETS: std::sync::Mutex<Vec<Budget>> = std::sync::Mutex::new(Vec::new());

    pub fn budgets() -> Vec<Budget> {
        BUDGETS.lock().map(|b| b.clone()).unwrap_or_default()
    }

    fn dwell(q: &[f64], t0: f64, d: f64, out: &mut Vec<duet_protocol::TrajectoryPoint>) {
        let n = (d / DT).ceil().max(1.0) as usize;
        for i in 1..=n {
            out.push(duet_protocol::TrajectoryPoint {
                t: t0 + d * i as f64 / n as f64,
                q: q.to_vec(),
                qd: vec![0.0; q.len()],
                qdd: vec![0.0; q.len()],
            });
        }
    }

    pub fn sequential(
        problem: &Problem,
        cell: &Workcell,
        budget: &Budget,
        progress: &mut dyn FnMut(f64, f64),
    ) -> Result<Plan, String> {
        if let Ok(mut b) = BUDGETS.lock() {
            b.push(*budget);
        }
        let kinds: Vec<&str> = problem
            .ovcs
            .iter()
            .flat_map(|o| o.actions.iter().map(|a| a.kind.as_str()))
            .collect();
        let arm = cell
            .arms()
            .iter()
            .find(|a| {
                kinds
                    .iter()
                    .all(|k| a.tool().capabilities.iter().any(|c| c == k))
            })
            .ok_or("no arm can do every action")?;
        let limits = Limits::new(
            arm.joint_names(),
            arm.limits().iter().map(|l| l.velocity).collect(),
            arm.limits().iter().map(|l| l.acceleration).collect(),
        )
        .map_err(|e| e.to_string())?;
        let mut q = arm.home().to_vec();
        let mut points = vec![duet_protocol::TrajectoryPoint {
            t: 0.0,
            q: q.clone(),
            qd: vec![0.0; q.len()],
            qdd: vec![0.0; q.len()],
        }];
        let mut t = 0.0;
        let mut schedule = Vec::new();
        let mut grounded = BTreeMap::new();
        let mut work = 0.0;
        let go = |to: &[f64],
                  t: &mut f64,
                  points: &mut Vec<duet_protocol::TrajectoryPoint>,
                  from: &[f64]|
         -> Result<(), String> {
            if from.iter().zip(to).all(|(a, b)| (a - b).abs() < 1e-9) {
                return Ok(());
            }
            let path = JointPath::new(vec![from.to_vec(), to.to_vec()], 0.01)
                .map_err(|e| e.to_string())?;
            let s = time_optimal(&path, &limits, &Options::default()).map_err(|e| e.to_string())?;
            let tr = s.trajectory(*t, DT).map_err(|e| e.to_string())?;
            points.extend(tr.points.into_iter().skip(1));
            *t += s.duration();
            Ok(())
        };
        for o in &problem.ovcs {
            for (i, a) in o.actions.iter().enumerate() {
                let loc = a
                    .locations
                    .first()
                    .ok_or_else(|| format!("{}: no location", o.name))?;
                let world_from_tcp = cell
                    .ground_location(problem, loc)
                    .map_err(|e| e.to_string())?;
                grounded.insert(
                    loc.clone(),
                    duet_robots::pose_from_isometry(&world_from_tcp),
                );
                let sol = arm.ik(&world_from_tcp, &q);
                let target = sol
                    .first()
                    .ok_or_else(|| format!("{loc} is out of reach of {}", arm.name()))?
                    .clone();
                go(&target, &mut t, &mut points, &q)?;
                q = target;
                let d = a.duration.map_or(2.0, |d| d[0]);
                let start = t;
                dwell(&q, t, d, &mut points);
                t += d;
                work += d;
                schedule.push(ScheduledAction {
                    ovc: o.name.clone(),
                    action: i,
                    kind: a.kind.clone(),
                    arm: arm.name().into(),
                    location: loc.clone(),
                    start,
                    end: t,
                });
            }
        }
        let home = arm.home().to_vec();
        go(&home, &mut t, &mut points, &q)?;
        let lower_bound = work / cell.arms().len() as f64;
        progress(t, lower_bound);
        let mut trajectories = BTreeMap::new();
        trajectories.insert(
            arm.name().to_string(),
            Trajectory {
                joint_names: arm.joint_names(),
                points,
            },
        );
        Ok(Plan {
            version: duet_protocol::plan::PLAN_VERSION,
            workcell: cell.name().into(),
            makespan: t,
            lower_bound,
            optimal: false,
            grounded_locations: grounded,
            schedule,
            trajectories,
            strategy: "sequential (test)".into(),
            solve_time: 0.0,
        })
    }
}
