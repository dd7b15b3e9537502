//! [`WorkcellAgent::start`]: declares the agent's network presence and spawns its loop.

use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;
use std::time::{Duration, Instant};

use duet_net::{
    LatestStore, LivelinessWatch, Publisher, Queryable, Session, Subscriber, Token, get, serve,
};
use duet_protocol::Key;
use duet_protocol::keys::patterns;
use duet_protocol::messages::{
    ArmTrajectory, DetectedFrames, ExecutionState, ExecutionStatus, JointState, WorkcellDescription,
};
use tokio::sync::{oneshot, watch};
use tokio::time::MissedTickBehavior;

use crate::agent::error::AgentError;
use crate::agent::exec::{Execution, Monitor, Step, stop_all};
use crate::agent::state::StateFile;
use crate::cell::CellConfig;
use crate::driver::{ArmDriver, ArmState, Limited};
use crate::verify::VerifyOptions;

/// How the agent runs. [`AgentOptions::default`] documents the defaults.
#[derive(Debug, Clone)]
pub struct AgentOptions {
    /// Control (and joint-state publishing) rate while executing: 250 Hz.
    pub control_rate_hz: f64,
    /// Joint-state publishing rate while idle: 10 Hz.
    pub idle_rate_hz: f64,
    /// The agreed start is this long after a plan is accepted: 200 ms.
    pub start_delay: Duration,
    /// Checks of a received plan before anything moves (start tolerance 0.01 rad,
    /// collisions sampled every 5 ms on the common clock, arms touching = collision).
    pub verify: VerifyOptions,
    /// Largest tracking error while executing before a fault (rad): 0.1.
    pub tracking_tolerance: f64,
    /// A driver whose state does not advance for this long is stalled: 100 ms.
    pub stall_timeout: Duration,
    /// Time after the last sample for the arms to settle: 2 s.
    pub settle_timeout: Duration,
    /// How long to wait for stored trajectories at start: 1 s.
    pub fetch_timeout: Duration,
    /// Folder of the agent's record of started and ended plans (`<cell>.plans.json`), so
    /// a restarted agent never re-runs one; `None` (the default): kept in memory only.
    pub state_dir: Option<PathBuf>,
}

impl Default for AgentOptions {
    fn default() -> Self {
        AgentOptions {
            control_rate_hz: 250.0,
            idle_rate_hz: 10.0,
            start_delay: Duration::from_millis(200),
            verify: VerifyOptions::default(),
            tracking_tolerance: 0.1,
            stall_timeout: Duration::from_millis(100),
            settle_timeout: Duration::from_secs(2),
            fetch_timeout: Duration::from_secs(1),
            state_dir: None,
        }
    }
}

/// The workcell agent (see the module docs).
pub struct WorkcellAgent;

/// A running agent: read its latest status, wait for a state, shut it down.
pub struct AgentHandle {
    task: tokio::task::JoinHandle<()>,
    shutdown: Option<oneshot::Sender<()>>,
    status: watch::Receiver<ExecutionStatus>,
}

impl AgentHandle {
    /// The latest status the agent published.
    pub fn status(&self) -> ExecutionStatus {
        self.status.borrow().clone()
    }

    /// Waits until a status satisfies `pred` (checked on the current one first); `None`
    /// after `timeout` or when the agent ended.
    pub async fn wait_for(
        &mut self,
        timeout: Duration,
        pred: impl Fn(&ExecutionStatus) -> bool,
    ) -> Option<ExecutionStatus> {
        let fut = async {
            loop {
                {
                    let s = self.status.borrow_and_update();
                    if pred(&s) {
                        return Some(s.clone());
                    }
                }
                if self.status.changed().await.is_err() {
                    return None;
                }
            }
        };
        tokio::time::timeout(timeout, fut).await.ok().flatten()
    }

    /// Stops every arm and ends the agent (its token and queryables vanish).
    pub async fn shutdown(mut self) {
        if let Some(tx) = self.shutdown.take() {
            let _ = tx.send(());
        }
        let _ = (&mut self.task).await;
    }

    /// Ends the agent at once, without stopping the arms or publishing anything (what a
    /// crash does; for tests of restarts).
    pub async fn kill(mut self) {
        // the shutdown sender outlives the task: dropping it first would be a clean stop
        let keep = self.shutdown.take();
        self.task.abort();
        let _ = (&mut self.task).await;
        drop(keep);
    }

    /// True when the agent's loop has ended.
    pub fn is_finished(&self) -> bool {
        self.task.is_finished()
    }
}

impl Drop for AgentHandle {
    fn drop(&mut self) {
        if let Some(tx) = self.shutdown.take() {
            let _ = tx.send(());
        }
    }
}

struct Presence {
    _token: Token,
    _description: Queryable,
    _frames: Queryable,
    _status_q: Queryable,
}

pub(super) struct Agent {
    /// Keeps the session open as long as the agent runs (the caller may drop its handle).
    pub(super) _session: Session,
    pub(super) cell: CellConfig,
    pub(super) opts: AgentOptions,
    pub(super) drivers: BTreeMap<String, Limited<Box<dyn ArmDriver>>>,
    pub(super) joint_pubs: BTreeMap<String, Publisher<JointState>>,
    pub(super) status_pub: Publisher<ExecutionStatus>,
    pub(super) status_store: LatestStore,
    pub(super) status_tx: watch::Sender<ExecutionStatus>,
    pub(super) pending: BTreeMap<String, BTreeMap<String, ArmTrajectory>>,
    pub(super) finished: BTreeSet<String>,
    pub(super) state: StateFile,
    pub(super) exec: Option<Execution>,
    pub(super) planners: BTreeSet<Key>,
    pub(super) epoch: Instant,
    pub(super) clock_rate: f64,
}

impl WorkcellAgent {
    /// Starts the agent for `cell` with one driver per arm (each is wrapped in the
    /// [`Limited`] safety wrapper with the arm's limits). Returns once the agent is visible
    /// on the network and has fetched the stored trajectories.
    pub async fn start(
        session: &Session,
        cell: CellConfig,
        drivers: BTreeMap<String, Box<dyn ArmDriver>>,
        opts: AgentOptions,
    ) -> Result<AgentHandle, AgentError> {
        let mut limited = BTreeMap::new();
        let mut drivers = drivers;
        for arm in &cell.arms {
            let Some(d) = drivers.remove(&arm.name) else {
                return Err(AgentError::Drivers {
                    arm: arm.name.clone(),
                    detail: "no driver for this arm".into(),
                });
            };
            if d.joint_names() != arm.joint_names.as_slice() {
                return Err(AgentError::Drivers {
                    arm: arm.name.clone(),
                    detail: format!(
                        "driver joints {:?}, the workcell file says {:?}",
                        d.joint_names(),
                        arm.joint_names
                    ),
                });
            }
            limited.insert(
                arm.name.clone(),
                Limited::new(&arm.name, d, arm.limits.clone())?,
            );
        }
        // one clock for the whole cell: every arm at the same rate (1 for real hardware)
        let clock_rate = limited
            .values()
            .map(|d| d.clock_rate())
            .next()
            .unwrap_or(1.0);
        if let Some((arm, d)) = limited.iter().find(|(_, d)| {
            d.clock_rate() != clock_rate || !d.clock_rate().is_finite() || d.clock_rate() <= 0.0
        }) {
            return Err(AgentError::Drivers {
                arm: arm.clone(),
                detail: format!(
                    "driver clock rate {} differs from the cell's {clock_rate} (all arms must share one clock)",
                    d.clock_rate()
                ),
            });
        }
        if let Some(extra) = drivers.keys().next() {
            return Err(AgentError::Drivers {
                arm: extra.clone(),
                detail: format!("not an arm of workcell `{}`", cell.name),
            });
        }
        let name = cell.name.clone();
        let state = StateFile::open(opts.state_dir.as_deref(), &name)?;
        let description: WorkcellDescription = cell.description();
        let frames: DetectedFrames = cell.detected_frames();
        let dk = Key::WorkcellDescription { cell: name.clone() };
        let fk = Key::WorkcellFrames { cell: name.clone() };
        let (dk2, fk2) = (dk.clone(), fk.clone());
        let status_store = LatestStore::new();
        let presence = Presence {
            _description: serve(session, &dk, move |_| {
                Ok(vec![(dk2.clone(), description.clone())])
            })
            .await?,
            _frames: serve(session, &fk, move |_| {
                Ok(vec![(fk2.clone(), frames.clone())])
            })
            .await?,
            _status_q: status_store
                .serve(session, Key::WorkcellStatus { cell: name.clone() })
                .await?,
            _token: Token::declare(session, Key::WorkcellAlive { cell: name.clone() }).await?,
        };
        let trajectories =
            Subscriber::<ArmTrajectory>::declare(session, patterns::workcell_trajectories(&name))
                .await?;
        let planners = LivelinessWatch::declare(session, patterns::all_planners_alive()).await?;
        let mut joint_pubs = BTreeMap::new();
        for arm in &cell.arms {
            let key = Key::ArmJointState {
                cell: name.clone(),
                arm: arm.name.clone(),
            };
            joint_pubs.insert(arm.name.clone(), Publisher::declare(session, key).await?);
        }
        let status_pub =
            Publisher::declare(session, Key::WorkcellStatus { cell: name.clone() }).await?;
        let idle = ExecutionStatus {
            workcell: name.clone(),
            plan: String::new(),
            state: ExecutionState::Idle,
            message: "ready for a plan".into(),
        };
        status_store.insert(Key::WorkcellStatus { cell: name.clone() }, &idle)?;
        let (status_tx, status_rx) = watch::channel(idle);
        // late joiner: plans stored before this agent started
        let stored = get::<ArmTrajectory>(
            session,
            patterns::workcell_trajectories(&name),
            opts.fetch_timeout,
        )
        .await?;
        tracing::info!(workcell = %name, stored = stored.len(), arms = cell.arms.len(), "workcell agent up");
        let mut agent = Agent {
            _session: session.clone(),
            cell,
            opts,
            drivers: limited,
            joint_pubs,
            status_pub,
            status_store,
            status_tx,
            pending: BTreeMap::new(),
            finished: BTreeSet::new(),
            state,
            exec: None,
            planners: BTreeSet::new(),
            epoch: Instant::now(),
            clock_rate,
        };
        let (shutdown_tx, shutdown_rx) = oneshot::channel();
        let task = tokio::spawn(async move {
            agent.restored().await;
            for r in stored {
                agent.on_part(r.key, r.msg).await;
            }
            agent.run(trajectories, planners, shutdown_rx).await;
            drop(presence);
        });
        Ok(AgentHandle {
            task,
            shutdown: Some(shutdown_tx),
            status: status_rx,
        })
    }
}

impl Agent {
    async fn run(
        &mut self,
        trajectories: Subscriber<ArmTrajectory>,
        planners: LivelinessWatch,
        mut shutdown: oneshot::Receiver<()>,
    ) {
        let period = Duration::from_secs_f64(1.0 / self.opts.control_rate_hz.max(1.0));
        let idle_every = (self.opts.control_rate_hz / self.opts.idle_rate_hz.max(0.1))
            .round()
            .max(1.0) as u64;
        let mut tick = tokio::time::interval(period);
        tick.set_missed_tick_behavior(MissedTickBehavior::Skip);
        let mut n: u64 = 0;
        let mut planners_open = true;
        loop {
            tokio::select! {
                _ = &mut shutdown => break,
                r = trajectories.recv() => match r {
                    Ok(r) => self.on_part(r.key, r.msg).await,
                    Err(e) => { tracing::error!(error = %e, "trajectory subscriber closed"); break; }
                },
                ev = planners.recv(), if planners_open => match ev {
                    Ok(ev) => self.on_planner(ev.key, ev.alive).await,
                    Err(_) => planners_open = false,
                },
                _ = tick.tick() => {
                    n += 1;
                    if self.exec.is_some() {
                        self.on_tick().await;
                    } else if n % idle_every == 0 {
                        self.publish_idle_states().await;
                    }
                }
            }
        }
        stop_all(&mut self.drivers);
        if let Some(exec) = self.exec.take() {
            let plan = exec.plan.clone();
            self.status(
                &plan,
                ExecutionState::Fault,
                "agent shut down during execution: all arms stopped".into(),
            )
            .await;
        }
    }

    pub(super) async fn status(&mut self, plan: &str, state: ExecutionState, message: String) {
        let terminal = matches!(
            state,
            ExecutionState::Done | ExecutionState::Fault | ExecutionState::Rejected
        );
        if terminal && self.state.record.started.contains(plan) {
            if let Err(e) = self.state.ended(plan, state) {
                tracing::error!(plan, error = %e, "cannot record how the plan ended");
            }
        }
        let s = ExecutionStatus {
            workcell: self.cell.name.clone(),
            plan: plan.to_string(),
            state,
            message,
        };
        match state {
            ExecutionState::Fault | ExecutionState::Rejected => {
                tracing::warn!(plan, ?state, message = %s.message, "execution status")
            }
            _ => tracing::info!(plan, ?state, message = %s.message, "execution status"),
        }
        let key = Key::WorkcellStatus {
            cell: self.cell.name.clone(),
        };
        if let Err(e) = self.status_store.insert(key, &s) {
            tracing::error!(error = %e, "cannot store status");
        }
        if let Err(e) = self.status_pub.put(&s).await {
            tracing::error!(error = %e, "cannot publish status");
        }
        self.status_tx.send_replace(s);
    }

    /// After a restart: every plan that was moving when the agent died is reported as
    /// interrupted (and recorded as ended); none is run again.
    async fn restored(&mut self) {
        let interrupted: Vec<String> = self.state.record.started.iter().cloned().collect();
        for plan in interrupted {
            self.status(
                &plan,
                ExecutionState::Fault,
                "interrupted: the agent restarted while this plan was executing; it is not run again (plan anew from where the arms are)".into(),
            )
            .await;
        }
        if !self.state.record.ended.is_empty() {
            tracing::info!(
                plans = self.state.record.ended.len(),
                "plans already handled before the restart"
            );
        }
    }

    async fn on_planner(&mut self, key: Key, alive: bool) {
        if alive {
            self.planners.insert(key);
            return;
        }
        self.planners.remove(&key);
        let lost =
            matches!(&self.exec, Some(e) if e.planners_at_start > 0 && self.planners.is_empty());
        if lost {
            self.fault(format!(
                "lost link: planner token `{key}` vanished and no planner is alive"
            ))
            .await;
        }
    }

    async fn fault(&mut self, message: String) {
        stop_all(&mut self.drivers);
        if let Some(exec) = self.exec.take() {
            self.finished.insert(exec.plan.clone());
            self.status(
                &exec.plan,
                ExecutionState::Fault,
                format!("{message}; all arms stopped"),
            )
            .await;
        }
    }

    async fn on_tick(&mut self) {
        let Some(exec) = self.exec.as_mut() else {
            return;
        };
        let monitor = Monitor {
            tracking_tolerance: self.opts.tracking_tolerance,
            stall_timeout: self.opts.stall_timeout,
            settle_timeout: self.opts.settle_timeout,
        };
        let now = Instant::now();
        let mut states = Vec::with_capacity(self.drivers.len());
        let step = exec.step(&mut self.drivers, &monitor, now, &mut states);
        let t = exec.t(now);
        let announce = step == Step::Running && !exec.announced;
        if announce {
            exec.announced = true;
        }
        let plan = exec.plan.clone();
        self.publish_states(t, states).await;
        match step {
            Step::Waiting => {}
            Step::Running => {
                if announce {
                    self.status(&plan, ExecutionState::Executing, "moving".into())
                        .await;
                }
            }
            Step::Done => {
                stop_all(&mut self.drivers);
                let end = self.exec.take().map(|e| e.end_t).unwrap_or(0.0);
                self.finished.insert(plan.clone());
                self.status(
                    &plan,
                    ExecutionState::Done,
                    format!("done: {end:.2} s of motion"),
                )
                .await;
            }
            Step::Fault(m) => self.fault(m).await,
        }
    }

    async fn publish_idle_states(&mut self) {
        let t = self.epoch.elapsed().as_secs_f64();
        let mut states = Vec::with_capacity(self.drivers.len());
        for (arm, d) in self.drivers.iter_mut() {
            match d.state() {
                Ok(s) => states.push((arm.clone(), s)),
                Err(e) => tracing::warn!(%arm, error = %e, "cannot read the arm state"),
            }
        }
        self.publish_states(t, states).await;
    }

    async fn publish_states(&mut self, t: f64, states: Vec<(String, ArmState)>) {
        for (arm, s) in states {
            if let Some(p) = self.joint_pubs.get_mut(&arm) {
                let msg = JointState {
                    workcell: self.cell.name.clone(),
                    arm,
                    t,
                    q: s.q,
                    qd: s.qd,
                };
                if let Err(e) = p.put(&msg).await {
                    tracing::warn!(error = %e, "cannot publish a joint state");
                }
            }
        }
    }
}
