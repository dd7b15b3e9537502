//! The workcell agent over real zenoh sessions on loopback (a timeout on every await):
//! a 2-arm plan executed with joint states ≥ 100 Hz, a plan over the limits rejected
//! without moving, a fault stopping both arms, a stalled controller and a lost planner
//! link stopping both arms (a test token, and the real planner service), a late-started
//! agent fetching the stored plan, a plan whose arms collide rejected with the time, and a
//! restarted agent that re-runs neither a finished nor an interrupted plan.
#![allow(clippy::unwrap_used)] // test helpers outside #[test] fns

// `faults.rs`: faults stopping both arms; `restart.rs`: late and restarted agents.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use duet_net::testing::{TEST_TIMEOUT, within};
use duet_net::{LatestStore, LocalNet, Publisher, Session, Subscriber, Token};
use duet_planner::service::{NoPlanner, PlannerService, ServiceOptions};
use duet_protocol::keys::patterns;
use duet_protocol::messages::{ArmTrajectory, ExecutionState, ExecutionStatus, JointState};
use duet_protocol::{Key, Trajectory, TrajectoryPoint};
use duet_workcell::driver::{ArmDriver, SimArm, SimControl, SimFault};
use duet_workcell::{AgentHandle, AgentOptions, CellConfig, WorkcellAgent, load_cell};

const CELL: &str = "cell-t";

fn cell() -> CellConfig {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/cell-t.toml");
    load_cell(&p).unwrap()
}

/// Simulated arms at home, with their controls.
fn sims(
    cell: &CellConfig,
) -> (
    BTreeMap<String, Box<dyn ArmDriver>>,
    BTreeMap<String, SimControl>,
) {
    let mut drivers: BTreeMap<String, Box<dyn ArmDriver>> = BTreeMap::new();
    let mut controls = BTreeMap::new();
    for arm in &cell.arms {
        let v_max = arm.limits.iter().map(|l| l.v_max).collect();
        let (sim, ctl) = SimArm::new(&arm.name, arm.joint_names.clone(), arm.home.clone(), v_max);
        drivers.insert(arm.name.clone(), Box::new(sim));
        controls.insert(arm.name.clone(), ctl);
    }
    (drivers, controls)
}

/// A smooth move from `q0` by `delta` over `duration` and back, sampled every 20 ms.
fn move_and_back(names: &[String], q0: &[f64], delta: &[f64], duration: f64) -> Trajectory {
    let steps = (duration / 0.02).round() as usize;
    let points = (0..=steps)
        .map(|i| {
            let t = i as f64 * 0.02;
            let phase = 2.0 * std::f64::consts::PI * t / duration;
            // s(t) = (1 - cos)/2 goes 0 → 1 → 0
            let s = (1.0 - phase.cos()) / 2.0;
            let sd = phase.sin() * std::f64::consts::PI / duration;
            TrajectoryPoint {
                t,
                q: q0.iter().zip(delta).map(|(q, d)| q + d * s).collect(),
                qd: delta.iter().map(|d| d * sd).collect(),
                qdd: vec![],
            }
        })
        .collect();
    Trajectory {
        joint_names: names.to_vec(),
        points,
    }
}

fn plan_parts(cell: &CellConfig, plan: &str, delta: &[f64], duration: f64) -> Vec<ArmTrajectory> {
    let arms: Vec<String> = cell.arms.iter().map(|a| a.name.clone()).collect();
    cell.arms
        .iter()
        .map(|a| ArmTrajectory {
            plan: plan.into(),
            workcell: CELL.into(),
            arm: a.name.clone(),
            arms: arms.clone(),
            trajectory: move_and_back(&a.joint_names, &a.home, delta, duration),
        })
        .collect()
}

async fn publish_parts(session: &Session, parts: &[ArmTrajectory]) {
    for p in parts {
        let key = Key::ArmTrajectory {
            cell: CELL.into(),
            arm: p.arm.clone(),
        };
        let mut publisher = within(TEST_TIMEOUT, Publisher::declare(session, key))
            .await
            .unwrap();
        within(TEST_TIMEOUT, publisher.wait_matched(TEST_TIMEOUT))
            .await
            .unwrap();
        within(TEST_TIMEOUT, publisher.put(p)).await.unwrap();
    }
}

async fn start_agent(
    net: &LocalNet,
    cell: CellConfig,
    drivers: BTreeMap<String, Box<dyn ArmDriver>>,
) -> AgentHandle {
    start_agent_with(net, cell, drivers, AgentOptions::default()).await
}

async fn start_agent_with(
    net: &LocalNet,
    cell: CellConfig,
    drivers: BTreeMap<String, Box<dyn ArmDriver>>,
    opts: AgentOptions,
) -> AgentHandle {
    let session = within(TEST_TIMEOUT, net.join()).await.unwrap();
    within(
        TEST_TIMEOUT,
        WorkcellAgent::start(&session, cell, drivers, opts),
    )
    .await
    .unwrap()
}

/// Waits for a final status of `plan` on the status key.
async fn final_status(
    sub: &Subscriber<ExecutionStatus>,
    plan: &str,
) -> (Vec<ExecutionState>, ExecutionStatus) {
    let mut seen = Vec::new();
    loop {
        let s = within(TEST_TIMEOUT, sub.recv()).await.unwrap().msg;
        if s.plan != plan {
            continue;
        }
        seen.push(s.state);
        if matches!(
            s.state,
            ExecutionState::Done | ExecutionState::Rejected | ExecutionState::Fault
        ) {
            return (seen, s);
        }
    }
}

/// A subscriber to the test cell's execution statuses.
async fn status_subscriber(client: &Session) -> Subscriber<ExecutionStatus> {
    within(
        TEST_TIMEOUT,
        Subscriber::<ExecutionStatus>::declare(client, Key::WorkcellStatus { cell: CELL.into() }),
    )
    .await
    .unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn two_arm_plan_runs_to_done_with_joint_states_over_100_hz() {
    let net = within(TEST_TIMEOUT, LocalNet::start()).await.unwrap();
    let cell = cell();
    let (drivers, controls) = sims(&cell);
    let client = within(TEST_TIMEOUT, net.join()).await.unwrap();
    let status = status_subscriber(&client).await;
    let joints = within(
        TEST_TIMEOUT,
        Subscriber::<JointState>::declare(&client, patterns::workcell_joint_states(CELL)),
    )
    .await
    .unwrap();
    let _agent = start_agent(&net, cell.clone(), drivers).await;

    let parts = plan_parts(&cell, "p-ok", &[0.4, -0.3, 0.3], 1.5);
    publish_parts(&client, &parts).await;
    let (seen, last) = final_status(&status, "p-ok").await;
    assert_eq!(last.state, ExecutionState::Done, "{last:?}");
    assert_eq!(
        seen,
        vec![
            ExecutionState::Verifying,
            ExecutionState::Ready,
            ExecutionState::Executing,
            ExecutionState::Done
        ]
    );

    // joint states while executing: t in [0, 1.5], per arm
    let mut per_arm: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    while let Some(r) = joints.try_recv() {
        if r.msg.t >= 0.0 && r.msg.t <= 1.5 {
            per_arm.entry(r.msg.arm.clone()).or_default().push(r.msg.t);
        }
    }
    for arm in ["left", "right"] {
        let ts = per_arm.get(arm).cloned().unwrap_or_default();
        assert!(
            ts.len() >= 150,
            "arm {arm}: {} joint states in 1.5 s of motion (need ≥ 100 Hz)",
            ts.len()
        );
        let span = ts.last().unwrap() - ts.first().unwrap();
        let rate = (ts.len() - 1) as f64 / span;
        assert!(rate >= 100.0, "arm {arm}: {rate:.1} Hz");
    }
    // both arms are back home (move and back)
    for (arm, ctl) in &controls {
        let home = &cell.arm(arm).unwrap().home;
        for (q, h) in ctl.q().iter().zip(home) {
            assert!((q - h).abs() < 0.01, "arm {arm}: {q} vs home {h}");
        }
        assert!(
            ctl.commands() > 100,
            "arm {arm}: {} commands",
            ctl.commands()
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_plan_over_the_limits_is_rejected_without_moving() {
    let net = within(TEST_TIMEOUT, LocalNet::start()).await.unwrap();
    let cell = cell();
    let (drivers, controls) = sims(&cell);
    let client = within(TEST_TIMEOUT, net.join()).await.unwrap();
    let status = status_subscriber(&client).await;
    let _agent = start_agent(&net, cell.clone(), drivers).await;
    // a2 has limit 2.0 rad; home 0.3 + 1.9 = 2.2
    let parts = plan_parts(&cell, "p-limit", &[0.0, 1.9, 0.0], 6.0);
    publish_parts(&client, &parts).await;
    let (_, last) = final_status(&status, "p-limit").await;
    assert_eq!(last.state, ExecutionState::Rejected, "{last:?}");
    assert!(
        last.message.contains("a2") && last.message.contains("outside"),
        "{}",
        last.message
    );
    for (arm, ctl) in &controls {
        assert_eq!(ctl.commands(), 0, "arm {arm} was commanded");
        assert_eq!(&ctl.q(), &cell.arm(arm).unwrap().home, "arm {arm} moved");
    }

    // a plan for another workcell is rejected too
    let mut other = plan_parts(&cell, "p-other", &[0.1, 0.0, 0.0], 1.0);
    for p in &mut other {
        p.workcell = "cell-b".into();
    }
    publish_parts(&client, &other).await;
    let (_, last) = final_status(&status, "p-other").await;
    assert_eq!(last.state, ExecutionState::Rejected);
    assert!(last.message.contains("cell-b"), "{}", last.message);

    // and one that does not start where the arms are
    let mut off = plan_parts(&cell, "p-off", &[0.1, 0.0, 0.0], 1.0);
    for p in &mut off {
        for pt in &mut p.trajectory.points {
            pt.q[0] += 0.2;
        }
    }
    publish_parts(&client, &off).await;
    let (_, last) = final_status(&status, "p-off").await;
    assert_eq!(last.state, ExecutionState::Rejected);
    assert!(
        last.message.contains("starts with joint `a1`"),
        "{}",
        last.message
    );
    for ctl in controls.values() {
        assert_eq!(ctl.commands(), 0);
    }
}

async fn final_of(agent: &mut AgentHandle, plan: &str) -> ExecutionStatus {
    let found = agent
        .wait_for(TEST_TIMEOUT, |s| {
            s.plan == plan
                && matches!(
                    s.state,
                    ExecutionState::Done | ExecutionState::Rejected | ExecutionState::Fault
                )
        })
        .await;
    found.unwrap_or_else(|| panic!("no final status of {plan}; last {:?}", agent.status()))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_plan_whose_arms_collide_is_rejected_naming_the_arms_and_the_time() {
    let net = within(TEST_TIMEOUT, LocalNet::start()).await.unwrap();
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../workcells/cell-b.toml");
    let cell = load_cell(&path).unwrap();
    let model = cell.model().clone();
    let (left, right) = (cell.arm("left").unwrap(), cell.arm("right").unwrap());
    // both arms turn A1 towards each other by θ: find the first θ (1 mrad steps) where
    // they touch, by the robots crate's distance
    let turned = |home: &[f64], a1: f64| {
        let mut q = home.to_vec();
        q[0] += a1;
        q
    };
    let theta_c = (0..1500)
        .map(|i| i as f64 * 0.001)
        .find(|th| {
            model.arm_clearance(0, &turned(&left.home, -th), 1, &turned(&right.home, *th)) <= 0.0
        })
        .expect("the arms meet within 1.5 rad");
    // turning at 0.8 rad/s they meet at t_c
    let w = 0.8;
    let t_c = theta_c / w;
    let duration = (theta_c + 0.2) / w;
    let traj = |arm: &duet_workcell::ArmConfig, sign: f64| {
        let steps = (duration / 0.02).ceil() as usize;
        Trajectory {
            joint_names: arm.joint_names.clone(),
            points: (0..=steps)
                .map(|i| {
                    let t = i as f64 * 0.02;
                    let mut qd = vec![0.0; arm.home.len()];
                    qd[0] = sign * w;
                    TrajectoryPoint {
                        t,
                        q: turned(&arm.home, sign * w * t),
                        qd,
                        qdd: vec![],
                    }
                })
                .collect(),
        }
    };
    let arms = vec!["left".to_string(), "right".to_string()];
    let parts: Vec<ArmTrajectory> = [(left, -1.0), (right, 1.0)]
        .into_iter()
        .map(|(a, sign)| ArmTrajectory {
            plan: "p-clash".into(),
            workcell: "cell-b".into(),
            arm: a.name.clone(),
            arms: arms.clone(),
            trajectory: traj(a, sign),
        })
        .collect();
    let (drivers, controls) = sims(&cell);
    let mut agent = start_agent(&net, cell.clone(), drivers).await;
    let client = within(TEST_TIMEOUT, net.join()).await.unwrap();
    for p in &parts {
        let key = Key::ArmTrajectory {
            cell: "cell-b".into(),
            arm: p.arm.clone(),
        };
        let mut publisher = within(TEST_TIMEOUT, Publisher::declare(&client, key))
            .await
            .unwrap();
        within(TEST_TIMEOUT, publisher.wait_matched(TEST_TIMEOUT))
            .await
            .unwrap();
        within(TEST_TIMEOUT, publisher.put(p)).await.unwrap();
    }
    let last = final_of(&mut agent, "p-clash").await;
    assert_eq!(last.state, ExecutionState::Rejected, "{last:?}");
    let m = &last.message;
    assert!(m.contains("arms `left` and `right` collide at t="), "{m}");
    let t: f64 = m
        .split("at t=")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|x| x.parse().ok())
        .unwrap();
    // sampled every 5 ms on the common clock: the first sample at or after the contact
    assert!(
        t >= t_c - 1e-3 && t <= t_c + 0.005 + 1e-3,
        "t={t} contact at {t_c:.4}: {m}"
    );
    for (arm, ctl) in &controls {
        assert_eq!(ctl.commands(), 0, "arm {arm} was commanded");
        assert_eq!(&ctl.q(), &cell.arm(arm).unwrap().home, "arm {arm} moved");
    }
    agent.shutdown().await;
}

mod faults;
mod restart;
