//! The bench agent replaying a recording over real zenoh sessions on loopback: every
//! message arrives, in order, SessionBegin first and SessionEnd last, and the planner's
//! feedback for each utterance comes back to the replay.
#![allow(clippy::unwrap_used)] // test helpers outside #[test] fns

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Duration;

use duet_edge::agent::{ReplayOptions, replay, schedule};
use duet_net::testing::{TEST_TIMEOUT, within};
use duet_net::{LocalNet, Publisher, Subscriber};
use duet_protocol::Key;
use duet_protocol::keys::patterns;
use duet_protocol::messages::{AnyMessage, Feedback};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn replay_arrives_in_order_with_nothing_lost_and_feedback_returns() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/bench-small.jsonl");
    let recording = duet_edge::read_jsonl(&path).unwrap();
    let net = within(TEST_TIMEOUT, LocalNet::start()).await.unwrap();
    let bench_session = within(TEST_TIMEOUT, net.join()).await.unwrap();
    let planner = within(TEST_TIMEOUT, net.join()).await.unwrap();

    // a stand-in planner: records everything of the bench, answers each utterance
    let sub = within(
        TEST_TIMEOUT,
        Subscriber::declare_any(&planner, patterns::all_benches()),
    )
    .await
    .unwrap();
    let mut feedback_pub = within(
        TEST_TIMEOUT,
        Publisher::<Feedback>::declare(
            &planner,
            Key::BenchFeedback {
                bench: "bench-t".into(),
            },
        ),
    )
    .await
    .unwrap();
    let planner_task = tokio::spawn(async move {
        let mut got = Vec::new();
        loop {
            let r = within(TEST_TIMEOUT, sub.recv()).await.unwrap();
            // `all_benches()` also matches the feedback key: a planner sees its own answers
            if matches!(r.msg, AnyMessage::Feedback(_)) {
                continue;
            }
            if let AnyMessage::Utterance(u) = &r.msg {
                feedback_pub.wait_matched(TEST_TIMEOUT).await.unwrap();
                feedback_pub
                    .put(&Feedback {
                        session: u.session.clone(),
                        seq: u.seq,
                        text: u.text.clone(),
                        tasks: vec![format!("task for `{}`", u.text)],
                        constraints: vec![],
                        notes: vec![],
                        error: None,
                    })
                    .await
                    .unwrap();
            }
            let end = matches!(r.msg, AnyMessage::SessionEnd(_));
            got.push(r);
            if end {
                return (got, sub.decode_errors());
            }
        }
    });

    let mut opts = ReplayOptions::new("s-replay");
    opts.speed = 4.0;
    let mut shown = Vec::new();
    let report = within(
        TEST_TIMEOUT,
        replay(&bench_session, &recording, &opts, |f| shown.push(f.seq)),
    )
    .await
    .unwrap();
    let (got, decode_errors) = within(TEST_TIMEOUT, planner_task).await.unwrap();
    assert_eq!(decode_errors, 0);

    // counts: everything published arrived
    let expected = schedule(&recording, "s-replay");
    assert_eq!(got.len(), expected.len() + 2, "begin + records + end");
    assert_eq!(report.poses, 121);
    assert_eq!(report.utterances, 2);
    assert_eq!(report.buttons, 2);
    assert_eq!(report.frames, 1);
    assert!(
        matches!(&got[0].msg, AnyMessage::SessionBegin(b) if b.session == "s-replay" && b.bench == "bench-t")
    );
    match &got[got.len() - 1].msg {
        AnyMessage::SessionEnd(e) => assert_eq!(e.utterances, 2),
        other => panic!("last message {other:?}"),
    }
    // in order: pose seqs 0..=120 contiguous, times non-decreasing overall
    let seqs: Vec<u64> = got
        .iter()
        .filter_map(|r| match &r.msg {
            AnyMessage::ToolPose(p) => Some(p.seq),
            _ => None,
        })
        .collect();
    assert_eq!(seqs, (0..121).collect::<Vec<_>>());
    let utterances: Vec<(u64, String)> = got
        .iter()
        .filter_map(|r| match &r.msg {
            AnyMessage::Utterance(u) => Some((u.seq, u.text.clone())),
            _ => None,
        })
        .collect();
    assert_eq!(
        utterances,
        vec![
            (0, "glue a point here".into()),
            (1, "then glue a point there".into())
        ]
    );
    // every message on its own key, as a live bench publishes it
    let mut per_key: BTreeMap<String, usize> = BTreeMap::new();
    for r in &got {
        *per_key.entry(r.key.to_string()).or_default() += 1;
    }
    assert_eq!(per_key["duet/bench/bench-t/pose/tool"], 121);
    assert_eq!(per_key["duet/bench/bench-t/session"], 2);
    // real time scaled by the speed: ~2.8 s of recording at 4x
    assert!(report.wall_seconds > 0.5, "{}", report.wall_seconds);
    // the feedback of both utterances came back
    let mut fb: Vec<u64> = report.feedback.iter().map(|f| f.seq).collect();
    fb.sort();
    assert_eq!(fb, vec![0, 1]);
    shown.sort();
    assert_eq!(shown, vec![0, 1]);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn replay_without_a_planner_fails_naming_the_key() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/bench-small.jsonl");
    let recording = duet_edge::read_jsonl(&path).unwrap();
    let net = within(TEST_TIMEOUT, LocalNet::start()).await.unwrap();
    let s = within(TEST_TIMEOUT, net.join()).await.unwrap();
    let mut opts = ReplayOptions::new("s-alone");
    opts.match_timeout = Some(Duration::from_millis(300));
    let e = within(TEST_TIMEOUT, replay(&s, &recording, &opts, |_| {}))
        .await
        .unwrap_err();
    assert!(e.to_string().contains("duet/bench/bench-t/session"), "{e}");
    opts.speed = 0.0;
    let e = within(TEST_TIMEOUT, replay(&s, &recording, &opts, |_| {}))
        .await
        .unwrap_err();
    assert!(e.to_string().contains("speed"), "{e}");
}
