//! Agents that start late or restart: a late agent fetches the stored plan; a restarted one
//! re-runs neither a finished nor an interrupted plan.

use super::*;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_late_agent_fetches_the_stored_plan() {
    let net = within(TEST_TIMEOUT, LocalNet::start()).await.unwrap();
    let cell = cell();
    let planner = within(TEST_TIMEOUT, net.join()).await.unwrap();
    // the planner stores the plan and serves it; nobody is subscribed yet
    let store = LatestStore::new();
    for p in plan_parts(&cell, "p-late", &[0.2, 0.2, 0.2], 1.0) {
        let key = Key::ArmTrajectory {
            cell: CELL.into(),
            arm: p.arm.clone(),
        };
        duet_net::put(&planner, &key, &p).await.unwrap();
        store.insert(key, &p).unwrap();
    }
    let _q = within(
        TEST_TIMEOUT,
        store.serve(&planner, patterns::workcell_trajectories(CELL)),
    )
    .await
    .unwrap();
    let (drivers, controls) = sims(&cell);
    let mut agent = start_agent(&net, cell.clone(), drivers).await;
    let done = agent
        .wait_for(TEST_TIMEOUT, |s| {
            s.plan == "p-late"
                && matches!(
                    s.state,
                    ExecutionState::Done | ExecutionState::Rejected | ExecutionState::Fault
                )
        })
        .await
        .expect("a final status");
    assert_eq!(done.state, ExecutionState::Done, "{done:?}");
    for ctl in controls.values() {
        assert!(ctl.commands() > 50);
    }
    // and the description and frames are served to whoever asks
    let d: duet_protocol::messages::WorkcellDescription = within(
        TEST_TIMEOUT,
        duet_net::get_one(
            &planner,
            &Key::WorkcellDescription { cell: CELL.into() },
            TEST_TIMEOUT,
        ),
    )
    .await
    .unwrap();
    assert_eq!(d.arms.len(), 2);
    assert!(d.urdfs.contains_key("arm3.urdf"));
    let f: duet_protocol::messages::DetectedFrames = within(
        TEST_TIMEOUT,
        duet_net::get_one(
            &planner,
            &Key::WorkcellFrames { cell: CELL.into() },
            TEST_TIMEOUT,
        ),
    )
    .await
    .unwrap();
    assert!(f.frames.contains_key("workpiece"));
    let alive = within(
        TEST_TIMEOUT,
        duet_net::alive(
            &planner,
            Key::WorkcellAlive { cell: CELL.into() },
            TEST_TIMEOUT,
        ),
    )
    .await
    .unwrap();
    assert_eq!(alive.len(), 1);
    agent.shutdown().await;
}

/// The status of `plan` once it is final, from the agent's handle.

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_restarted_agent_reruns_neither_a_finished_nor_an_interrupted_plan() {
    let net = within(TEST_TIMEOUT, LocalNet::start()).await.unwrap();
    let cell = cell();
    let state = tempfile::tempdir().unwrap();
    // tolerant of a loaded test machine: only the kill below may end p-cut
    let opts = AgentOptions {
        state_dir: Some(state.path().to_path_buf()),
        stall_timeout: Duration::from_secs(2),
        tracking_tolerance: 0.5,
        ..AgentOptions::default()
    };
    // the planner side: the plan stays served (a restarted agent fetches it again)
    let planner = within(TEST_TIMEOUT, net.join()).await.unwrap();
    let store = LatestStore::new();
    let _q = within(
        TEST_TIMEOUT,
        store.serve(&planner, patterns::workcell_trajectories(CELL)),
    )
    .await
    .unwrap();
    let stored = |plan: &str, duration: f64| {
        for p in plan_parts(&cell, plan, &[0.2, 0.2, 0.2], duration) {
            let key = Key::ArmTrajectory {
                cell: CELL.into(),
                arm: p.arm.clone(),
            };
            store.insert(key, &p).unwrap();
        }
    };
    stored("p-once", 1.0);
    let (drivers, _) = sims(&cell);
    let mut a = start_agent_with(&net, cell.clone(), drivers, opts.clone()).await;
    assert_eq!(final_of(&mut a, "p-once").await.state, ExecutionState::Done);
    a.shutdown().await;

    // restarted with the same state dir: the finished plan is still served but not re-run
    let (drivers, controls) = sims(&cell);
    let mut b = start_agent_with(&net, cell.clone(), drivers, opts.clone()).await;
    tokio::time::sleep(Duration::from_millis(800)).await;
    for (arm, ctl) in &controls {
        assert_eq!(ctl.commands(), 0, "arm {arm} re-ran p-once");
    }
    assert_eq!(b.status().state, ExecutionState::Idle, "{:?}", b.status());

    // a plan cut short by a crash is not resumed by the next agent either
    stored("p-cut", 3.0);
    let parts = plan_parts(&cell, "p-cut", &[0.2, 0.2, 0.2], 3.0);
    publish_parts(&planner, &parts).await;
    b.wait_for(TEST_TIMEOUT, |s| {
        s.plan == "p-cut" && s.state == ExecutionState::Executing
    })
    .await
    .expect("p-cut executing");
    tokio::time::sleep(Duration::from_millis(300)).await;
    assert_eq!(
        b.status().state,
        ExecutionState::Executing,
        "{:?}",
        b.status()
    );
    within(TEST_TIMEOUT, b.kill()).await;
    let before = serde_json_record(state.path());
    assert!(before.started.contains("p-cut"), "{before:?}");
    let (drivers, controls) = sims(&cell);
    let mut c = start_agent_with(&net, cell.clone(), drivers, opts).await;
    let last = final_of(&mut c, "p-cut").await;
    assert_eq!(last.state, ExecutionState::Fault, "{last:?}");
    assert!(last.message.contains("interrupted"), "{}", last.message);
    tokio::time::sleep(Duration::from_millis(500)).await;
    for (arm, ctl) in &controls {
        assert_eq!(ctl.commands(), 0, "arm {arm} re-ran p-cut");
    }
    let record: duet_workcell::PlanRecord = serde_json_record(state.path());
    assert_eq!(record.ended.get("p-once"), Some(&ExecutionState::Done));
    assert_eq!(record.ended.get("p-cut"), Some(&ExecutionState::Fault));
    assert!(record.started.is_empty());
    c.shutdown().await;
}

fn serde_json_record(dir: &std::path::Path) -> duet_workcell::PlanRecord {
    let text = std::fs::read_to_string(dir.join(format!("{CELL}.plans.json"))).unwrap();
    serde_json::from_str(&text).unwrap()
}
