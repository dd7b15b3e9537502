//! Recovery: a planner held up while a bench floods it, the lost end of a session, a
//! planner killed and restarted mid-replay.

use super::*;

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

/// A bench agent that missed the answers (it came late, restarted, or its link dropped
/// them) fetches the feedback the planner already gave instead of waiting for answers that
/// will not come again.
#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_bench_agent_that_missed_the_answers_fetches_them_from_the_planner() {
    use duet_edge::agent::FeedbackLog;
    let dir = tempfile::tempdir().unwrap();
    let net = within(T, LocalNet::start()).await.unwrap();
    let ps = within(T, net.join()).await.unwrap();
    let bs = within(T, net.join()).await.unwrap();
    let planner = start(&ps, opts(dir.path(), "p.redb")).await;
    let rec = small_recording(
        "bench-a",
        &[(0.5, 0.0), (0.6, 0.1)],
        &["glue a point here", "glue a point here"],
    );
    let report = replay(&bs, &rec, "late", 50.0).await;
    let mut given: Vec<Feedback> = report.feedback.clone();
    given.sort_by_key(|f| f.seq);
    assert_eq!(given.len(), 2, "{given:?}");
    // another agent (a new session, as after a restart) follows the same teaching session
    let later = within(T, net.join()).await.unwrap();
    let mut log = within(T, FeedbackLog::follow(&later, "bench-a", "late"))
        .await
        .unwrap();
    let mut got = within(T, log.wait_all(2, Duration::from_secs(10))).await;
    got.sort_by_key(|f| f.seq);
    assert_eq!(got, given);
    planner.stop().await;
}
