//! Jobs from a plain Zenoh client, against a fake workcell and a simple real planner.

use super::*;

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
