//! Faults that stop both arms: a driver fault, a stuck arm, a stalled controller stream, and
//! a lost planner link (a test token, and the real planner service).

use super::*;

async fn fault_case(
    fault: impl FnOnce(&BTreeMap<String, SimControl>, &mut Option<Token>),
    plan: &str,
    expect: &str,
) {
    let net = within(TEST_TIMEOUT, LocalNet::start()).await.unwrap();
    let cell = cell();
    let (drivers, controls) = sims(&cell);
    let client = within(TEST_TIMEOUT, net.join()).await.unwrap();
    let mut planner_token = Some(
        within(
            TEST_TIMEOUT,
            Token::declare(
                &client,
                Key::PlannerAlive {
                    planner: "test".into(),
                },
            ),
        )
        .await
        .unwrap(),
    );
    let status = status_subscriber(&client).await;
    let _agent = start_agent(&net, cell.clone(), drivers).await;
    // let the agent see the planner's token before the plan
    tokio::time::sleep(Duration::from_millis(200)).await;
    let parts = plan_parts(&cell, plan, &[0.5, 0.4, -0.4], 3.0);
    publish_parts(&client, &parts).await;
    loop {
        let s = within(TEST_TIMEOUT, status.recv()).await.unwrap().msg;
        if s.plan == plan && s.state == ExecutionState::Executing {
            break;
        }
        assert!(
            !matches!(s.state, ExecutionState::Rejected | ExecutionState::Fault),
            "{s:?}"
        );
    }
    tokio::time::sleep(Duration::from_millis(400)).await;
    let t_fault = Instant::now();
    fault(&controls, &mut planner_token);
    let (_, last) = final_status(&status, plan).await;
    assert_eq!(last.state, ExecutionState::Fault, "{last:?}");
    assert!(last.message.contains(expect), "{}", last.message);
    assert!(
        last.message.contains("all arms stopped"),
        "{}",
        last.message
    );
    assert!(
        t_fault.elapsed() < Duration::from_secs(2),
        "fault took {:?}",
        t_fault.elapsed()
    );
    for (arm, ctl) in &controls {
        assert!(ctl.stops() >= 1, "arm {arm} not stopped");
        assert!(ctl.is_stopped(), "arm {arm} commanded after the stop");
        let q = ctl.q();
        tokio::time::sleep(Duration::from_millis(100)).await;
        assert_eq!(ctl.q(), q, "arm {arm} still moving");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_driver_fault_stops_both_arms() {
    fault_case(
        |c, _| c["left"].inject(SimFault::Error("joint a2 overcurrent".into())),
        "p-fault",
        "overcurrent",
    )
    .await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_stuck_arm_stops_both_arms() {
    fault_case(
        |c, _| c["right"].inject(SimFault::Stuck),
        "p-stuck",
        "tracking error",
    )
    .await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_stalled_controller_stream_stops_both_arms() {
    fault_case(
        |c, _| c["right"].inject(SimFault::Freeze),
        "p-freeze",
        "stalled",
    )
    .await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn losing_the_planner_link_stops_both_arms() {
    fault_case(|_, token| drop(token.take()), "p-link", "lost link").await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn losing_the_real_planner_service_stops_both_arms() {
    let net = within(TEST_TIMEOUT, LocalNet::start()).await.unwrap();
    let cell = cell();
    let dir = tempfile::tempdir().unwrap();
    let ps = within(TEST_TIMEOUT, net.join()).await.unwrap();
    let planner = within(
        TEST_TIMEOUT,
        PlannerService::start(
            &ps,
            ServiceOptions::new(dir.path().join("p.redb")),
            Arc::new(NoPlanner),
        ),
    )
    .await
    .unwrap();
    let (drivers, controls) = sims(&cell);
    let mut agent = start_agent(&net, cell.clone(), drivers).await;
    // the agent sees the planner's token
    let client = within(TEST_TIMEOUT, net.join()).await.unwrap();
    let alive = within(
        TEST_TIMEOUT,
        duet_net::alive(&client, patterns::all_planners_alive(), TEST_TIMEOUT),
    )
    .await
    .unwrap();
    assert_eq!(alive.len(), 1, "the planner service declares its token");
    tokio::time::sleep(Duration::from_millis(200)).await;
    publish_parts(&client, &plan_parts(&cell, "p-svc", &[0.5, 0.4, -0.4], 3.0)).await;
    agent
        .wait_for(TEST_TIMEOUT, |s| {
            s.plan == "p-svc" && s.state == ExecutionState::Executing
        })
        .await
        .expect("executing");
    tokio::time::sleep(Duration::from_millis(300)).await;
    let t_kill = Instant::now();
    within(TEST_TIMEOUT, planner.kill()).await;
    let last = final_of(&mut agent, "p-svc").await;
    assert_eq!(last.state, ExecutionState::Fault, "{last:?}");
    assert!(
        last.message.contains("lost link") && last.message.contains("planner"),
        "{}",
        last.message
    );
    assert!(
        t_kill.elapsed() < Duration::from_secs(2),
        "{:?}",
        t_kill.elapsed()
    );
    for (arm, ctl) in &controls {
        assert!(ctl.is_stopped(), "arm {arm} not stopped");
    }
    agent.shutdown().await;
}
