//! Typed pub/sub between two sessions over TCP on loopback: one listens, the other
//! connects to it directly (no router), multicast scouting off, a timeout on every await.
#![allow(clippy::unwrap_used)] // test helpers outside #[test] fns

use duet_net::testing::{TEST_TIMEOUT, within};
use duet_net::{Mode, NetConfig, Publisher, Subscriber, free_port, open, wait_connected};
use duet_protocol::messages::ToolPose;
use duet_protocol::{Key, Pose};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn typed_round_trip_over_tcp_between_two_peers() {
    let endpoint = format!("tcp/127.0.0.1:{}", free_port().unwrap());
    let a = within(
        TEST_TIMEOUT,
        open(&NetConfig::loopback(
            Mode::Peer,
            vec![endpoint.clone()],
            vec![],
        )),
    )
    .await
    .unwrap();
    let b = within(
        TEST_TIMEOUT,
        open(&NetConfig::loopback(
            Mode::Peer,
            vec![],
            vec![endpoint.clone()],
        )),
    )
    .await
    .unwrap();
    within(TEST_TIMEOUT, wait_connected(&b, &endpoint, TEST_TIMEOUT))
        .await
        .unwrap();

    let key = Key::BenchPose {
        bench: "bench-a".into(),
        device: "tool".into(),
    };
    let sub = within(TEST_TIMEOUT, Subscriber::<ToolPose>::declare(&a, &key))
        .await
        .unwrap();
    let mut publisher = within(
        TEST_TIMEOUT,
        Publisher::<ToolPose>::declare(&b, key.clone()),
    )
    .await
    .unwrap();
    within(TEST_TIMEOUT, publisher.wait_matched(TEST_TIMEOUT))
        .await
        .unwrap();
    let sent: Vec<ToolPose> = (0..500)
        .map(|i| ToolPose {
            session: "s1".into(),
            t: i as f64 / 60.0,
            device: "tool".into(),
            parent: "bench".into(),
            pose: Pose::from_xyz_yaw([0.5, 0.01 * i as f64, 0.03], 0.001 * i as f64),
            seq: i,
        })
        .collect();
    for m in &sent {
        within(TEST_TIMEOUT, publisher.put(m)).await.unwrap();
    }
    for m in &sent {
        let got = within(TEST_TIMEOUT, sub.recv()).await.unwrap();
        assert_eq!(got.key, key);
        assert_eq!(&got.msg, m);
    }
    assert_eq!(sub.decode_errors(), 0);
}

/// A queryable that answers with several messages on one key (a bench log holds one
/// `SessionLog` per session, all at `Key::BenchLog{bench}`): `get` returns every one of
/// them, across the hub, not just the latest per key.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_get_returns_every_reply_even_on_one_key() {
    use duet_net::{LocalNet, get, serve};
    use duet_protocol::messages::SessionLog;
    let net = within(TEST_TIMEOUT, LocalNet::start()).await.unwrap();
    let server = within(TEST_TIMEOUT, net.join()).await.unwrap();
    let client = within(TEST_TIMEOUT, net.join()).await.unwrap();
    let key = Key::BenchLog {
        bench: "bench-a".into(),
    };
    let served = key.clone();
    let _q = within(
        TEST_TIMEOUT,
        serve(&server, key.clone(), move |_| {
            Ok((0..5)
                .map(|i| {
                    let log = SessionLog {
                        bench: "bench-a".into(),
                        session: format!("s{i}"),
                        ..SessionLog::default()
                    };
                    (served.clone(), log)
                })
                .collect())
        }),
    )
    .await
    .unwrap();
    // the queryable's declaration reaches the client's side of the hub
    let deadline = std::time::Instant::now() + TEST_TIMEOUT;
    let sessions = loop {
        let got = get::<SessionLog>(&client, key.clone(), std::time::Duration::from_secs(2))
            .await
            .unwrap();
        if !got.is_empty() || std::time::Instant::now() > deadline {
            break got;
        }
    };
    let mut names: Vec<String> = sessions.into_iter().map(|r| r.msg.session).collect();
    names.sort();
    assert_eq!(names, ["s0", "s1", "s2", "s3", "s4"]);
}
