//! duet-net over real zenoh sessions on loopback (a timeout on every await).
#![allow(clippy::unwrap_used)]

use std::time::Duration;

use duet_net::testing::{TEST_TIMEOUT, within};
use duet_net::{
    LatestStore, LivelinessWatch, LocalNet, Mode, Publisher, Subscriber, Token, alive, get,
    get_one, serve,
};
use duet_protocol::keys::patterns;
use duet_protocol::messages::{AnyMessage, SessionBegin, SessionEnd, TriggerEvent};
use duet_protocol::{Key, Pose, messages::DetectedFrames};

fn trigger(i: u64) -> TriggerEvent {
    TriggerEvent {
        session: "s1".into(),
        t: i as f64,
        device: "tool".into(),
        pressed: i % 2 == 0,
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn typed_round_trip_and_bad_payload_is_counted_not_fatal() {
    let net = within(TEST_TIMEOUT, LocalNet::start()).await.unwrap();
    let a = within(TEST_TIMEOUT, net.join_as(Mode::Peer)).await.unwrap();
    let b = within(TEST_TIMEOUT, net.join()).await.unwrap();
    let key = Key::BenchButton {
        bench: "bench a".into(),
        device: "tool".into(),
    };
    let sub = within(TEST_TIMEOUT, Subscriber::<TriggerEvent>::declare(&b, &key))
        .await
        .unwrap();
    let mut publisher = within(TEST_TIMEOUT, Publisher::declare(&a, key.clone()))
        .await
        .unwrap();
    within(TEST_TIMEOUT, publisher.wait_matched(TEST_TIMEOUT))
        .await
        .unwrap();
    // garbage first, then a wrong kind, then the real thing
    within(TEST_TIMEOUT, a.put(key.to_string(), b"garbage".to_vec()))
        .await
        .unwrap();
    let wrong = SessionEnd {
        bench: "x".into(),
        session: "s".into(),
        t: 0.0,
        utterances: 0,
    };
    within(TEST_TIMEOUT, duet_net::put(&a, &key, &wrong))
        .await
        .unwrap();
    for i in 0..20 {
        within(TEST_TIMEOUT, publisher.put(&trigger(i)))
            .await
            .unwrap();
    }
    for i in 0..20 {
        let got = within(TEST_TIMEOUT, sub.recv()).await.unwrap();
        assert_eq!(got.key, key);
        assert_eq!(got.msg, trigger(i));
    }
    assert_eq!(sub.decode_errors(), 2);
    assert_eq!(sub.stats().received(), 20);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn any_subscriber_dispatches_session_messages() {
    let net = within(TEST_TIMEOUT, LocalNet::start()).await.unwrap();
    let a = within(TEST_TIMEOUT, net.join()).await.unwrap();
    let sub = within(
        TEST_TIMEOUT,
        Subscriber::declare_any(net.hub(), patterns::bench("bench-a")),
    )
    .await
    .unwrap();
    let key = Key::BenchSession {
        bench: "bench-a".into(),
    };
    let mut begin = within(TEST_TIMEOUT, Publisher::declare(&a, key.clone()))
        .await
        .unwrap();
    within(TEST_TIMEOUT, begin.wait_matched(TEST_TIMEOUT))
        .await
        .unwrap();
    let msg = SessionBegin {
        bench: "bench-a".into(),
        session: "s1".into(),
        reference_frame: "bench".into(),
    };
    within(TEST_TIMEOUT, begin.put(&msg)).await.unwrap();
    let got = within(TEST_TIMEOUT, sub.recv()).await.unwrap();
    assert_eq!(got.msg, AnyMessage::SessionBegin(msg));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn queries_store_and_liveliness() {
    let _ = tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .try_init();
    let net = within(TEST_TIMEOUT, LocalNet::start()).await.unwrap();
    let server = within(TEST_TIMEOUT, net.join()).await.unwrap();
    let client = within(TEST_TIMEOUT, net.join()).await.unwrap();
    let cell = "cell b";
    let key = Key::WorkcellFrames { cell: cell.into() };
    let frames = DetectedFrames {
        workcell: cell.into(),
        frames: Default::default(),
    };
    let f2 = frames.clone();
    let k2 = key.clone();
    let _q = within(
        TEST_TIMEOUT,
        serve(&server, &key, move |_| Ok(vec![(k2.clone(), f2.clone())])),
    )
    .await
    .unwrap();
    let got: DetectedFrames = within(TEST_TIMEOUT, get_one(&client, &key, TEST_TIMEOUT))
        .await
        .unwrap();
    assert_eq!(got, frames);

    // nothing serves the description: NoReply, quickly
    let missing = Key::WorkcellDescription { cell: cell.into() };
    let e = within(
        TEST_TIMEOUT,
        get_one::<DetectedFrames>(&client, &missing, Duration::from_millis(300)),
    )
    .await
    .unwrap_err();
    assert!(matches!(e, duet_net::NetError::NoReply { .. }), "{e}");

    // an error reply comes back as ReplyError
    let bad = Key::Problem { id: "p".into() };
    let _qe = within(
        TEST_TIMEOUT,
        serve::<DetectedFrames, _>(&server, &bad, |_| Err("no such problem `p`".into())),
    )
    .await
    .unwrap();
    let e = within(
        TEST_TIMEOUT,
        get_one::<DetectedFrames>(&client, &bad, TEST_TIMEOUT),
    )
    .await
    .unwrap_err();
    assert!(e.to_string().contains("no such problem"), "{e}");

    // a store answers a wildcard with each key it holds
    let store = LatestStore::new();
    let _s = within(
        TEST_TIMEOUT,
        store.serve(&server, patterns::workcell_joint_states("c")),
    )
    .await
    .unwrap();
    for arm in ["left", "right"] {
        let k = Key::ArmJointState {
            cell: "c".into(),
            arm: arm.into(),
        };
        store
            .insert(
                k,
                &DetectedFrames {
                    workcell: arm.into(),
                    frames: Default::default(),
                },
            )
            .unwrap();
    }
    let mut all: Vec<_> = within(
        TEST_TIMEOUT,
        get::<DetectedFrames>(&client, patterns::workcell_joint_states("c"), TEST_TIMEOUT),
    )
    .await
    .unwrap()
    .into_iter()
    .map(|r| r.msg.workcell)
    .collect();
    all.sort();
    assert_eq!(all, vec!["left".to_string(), "right".to_string()]);

    // liveliness
    let alive_key = Key::PlannerAlive {
        planner: "p1".into(),
    };
    let watch = within(
        TEST_TIMEOUT,
        LivelinessWatch::declare(&client, patterns::all_planners_alive()),
    )
    .await
    .unwrap();
    let token = within(TEST_TIMEOUT, Token::declare(&server, alive_key.clone()))
        .await
        .unwrap();
    let ev = within(TEST_TIMEOUT, watch.recv()).await.unwrap();
    assert!(ev.alive);
    assert_eq!(ev.key, alive_key);
    // a one-off query may race the token's propagation: ask until it is seen
    let mut now = Vec::new();
    for _ in 0..50 {
        now = within(
            TEST_TIMEOUT,
            alive(
                &client,
                patterns::all_planners_alive(),
                Duration::from_millis(500),
            ),
        )
        .await
        .unwrap();
        if !now.is_empty() {
            break;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    assert_eq!(now, vec![alive_key.clone()]);
    drop(token);
    let ev = within(TEST_TIMEOUT, watch.recv()).await.unwrap();
    assert!(!ev.alive);
    let _ = Pose::IDENTITY;
}
