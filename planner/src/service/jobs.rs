//! Jobs from factory systems: `Job` → status `Queued → Grounding → Solving → Published →
//! Done | Failed`, each change published at `Key::JobStatus{id}` and stored. The workcell's
//! description and detected frames are fetched with `get` (a timeout), the workcell
//! re-grounded ([`super::ground`]), the injected [`Planner`] called off the async threads,
//! the plan published at `Key::Plan{id}` and one `ArmTrajectory` per arm at
//! `Key::ArmTrajectory` (all stored, served to late joiners). With `execute`, the job waits
//! for the workcell's `ExecutionStatus` of this plan: `Done`, or `Rejected`/`Fault` (failed).

use std::sync::Arc;
use std::time::Duration;

use duet_net::{Session, Subscriber, get_one, put};
use duet_protocol::Key;
use duet_protocol::messages::{
    ArmTrajectory, DetectedFrames, ExecutionState, ExecutionStatus, Job, JobState, JobStatus,
    PlanMessage, ProblemRef, WorkcellDescription,
};

use super::ground::{check_grounding, regrounded_workcell};
use super::planner::{Budget, Planner};
use super::store::Store;

/// What a job run needs.
#[derive(Clone)]
pub struct JobContext {
    /// The zenoh session.
    pub session: Session,
    /// The store.
    pub store: Arc<Store>,
    /// The planning function.
    pub planner: Arc<dyn Planner>,
    /// Timeout of the workcell queries.
    pub fetch_timeout: Duration,
    /// Solver time limit when the job gives none (s).
    pub default_time_limit: f64,
    /// How long to wait for the workcell to finish executing.
    pub execute_timeout: Duration,
}

struct Reporter<'a> {
    ctx: &'a JobContext,
    id: String,
    makespan: Option<f64>,
    lower_bound: Option<f64>,
}

impl Reporter<'_> {
    async fn status(&self, state: JobState, message: impl Into<String>) {
        let s = JobStatus {
            id: self.id.clone(),
            state,
            makespan: self.makespan,
            lower_bound: self.lower_bound,
            message: message.into(),
        };
        if let Err(e) = self.ctx.store.put_job_status(&s) {
            tracing::error!(job = %self.id, error = %e, "cannot store the job status");
        }
        let key = Key::JobStatus {
            id: self.id.clone(),
        };
        if let Err(e) = put(&self.ctx.session, &key, &s).await {
            tracing::warn!(job = %self.id, error = %e, "cannot publish the job status");
        }
    }
}

/// Runs one job to its end (Done or Failed); every outcome is a published status.
pub async fn run_job(ctx: JobContext, job: Job) {
    let mut r = Reporter {
        ctx: &ctx,
        id: job.id.clone(),
        makespan: None,
        lower_bound: None,
    };
    match job_steps(&mut r, &job).await {
        Ok(msg) => r.status(JobState::Done, msg).await,
        Err(msg) => {
            tracing::warn!(job = %job.id, error = %msg, "job failed");
            r.status(JobState::Failed, msg).await
        }
    }
}

async fn job_steps(r: &mut Reporter<'_>, job: &Job) -> Result<String, String> {
    let ctx = r.ctx;
    if let Err(e) = ctx.store.put_job(job) {
        tracing::error!(job = %job.id, error = %e, "cannot store the job");
    }
    r.status(JobState::Queued, "accepted").await;
    let problem = match &job.problem {
        ProblemRef::Inline(p) => p.clone(),
        ProblemRef::Stored(id) => match ctx.store.problem(id) {
            Ok(Some(p)) => p.problem,
            Ok(None) => {
                let known: Vec<String> = ctx
                    .store
                    .problems()
                    .map(|ps| ps.into_iter().map(|p| p.id).collect())
                    .unwrap_or_default();
                return Err(format!(
                    "unknown problem id {id:?} (stored problems: {known:?})"
                ));
            }
            Err(e) => return Err(format!("cannot read problem {id:?}: {e}")),
        },
    };
    r.status(
        JobState::Grounding,
        format!("fetching workcell {}", job.workcell),
    )
    .await;
    let cell = &job.workcell;
    let t = ctx.fetch_timeout;
    let desc: WorkcellDescription = get_one(
        &ctx.session,
        &Key::WorkcellDescription { cell: cell.clone() },
        t,
    )
    .await
    .map_err(|e| format!("workcell {cell:?} is not answering (description): {e}"))?;
    let frames: DetectedFrames =
        get_one(&ctx.session, &Key::WorkcellFrames { cell: cell.clone() }, t)
            .await
            .map_err(|e| format!("workcell {cell:?} is not answering (detected frames): {e}"))?;
    let workcell = regrounded_workcell(&desc, &frames)?;
    check_grounding(&problem, &workcell)?;
    r.status(JobState::Solving, format!("planning for {cell}"))
        .await;
    let budget = Budget {
        time_limit: job.time_limit.unwrap_or(ctx.default_time_limit),
        move_limit: job.move_limit,
        node_limit: job.node_limit,
    };
    let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel::<(f64, f64)>();
    let planner = Arc::clone(&ctx.planner);
    let solving = tokio::task::spawn_blocking(move || {
        let mut progress = |m: f64, lb: f64| {
            let _ = tx.send((m, lb));
        };
        planner.plan(&problem, &workcell, &budget, &mut progress)
    });
    tokio::pin!(solving);
    let plan = loop {
        tokio::select! {
            done = &mut solving => break done.map_err(|e| format!("the planner panicked: {e}"))?,
            Some((m, lb)) = rx.recv() => {
                r.makespan = Some(m);
                r.lower_bound = Some(lb);
                r.status(JobState::Solving, "improving").await;
            }
        }
    };
    let plan = plan.map_err(|e| format!("planning error: {e}"))?;
    r.makespan = Some(plan.makespan);
    r.lower_bound = Some(plan.lower_bound);
    let msg = PlanMessage {
        id: job.id.clone(),
        plan: plan.clone(),
    };
    ctx.store
        .put_plan(&msg)
        .map_err(|e| format!("cannot store the plan: {e}"))?;
    let status_sub = if job.execute {
        Some(
            Subscriber::<ExecutionStatus>::declare(
                &ctx.session,
                Key::WorkcellStatus { cell: cell.clone() },
            )
            .await
            .map_err(|e| e.to_string())?,
        )
    } else {
        None
    };
    put(&ctx.session, &Key::Plan { id: job.id.clone() }, &msg)
        .await
        .map_err(|e| e.to_string())?;
    let arms: Vec<String> = plan.trajectories.keys().cloned().collect();
    for (arm, trajectory) in &plan.trajectories {
        let key = Key::ArmTrajectory {
            cell: cell.clone(),
            arm: arm.clone(),
        };
        let at = ArmTrajectory {
            plan: job.id.clone(),
            workcell: cell.clone(),
            arm: arm.clone(),
            arms: arms.clone(),
            trajectory: trajectory.clone(),
        };
        ctx.store
            .put_trajectory(&key.to_string(), &at)
            .map_err(|e| format!("cannot store the trajectory of {arm}: {e}"))?;
        put(&ctx.session, &key, &at)
            .await
            .map_err(|e| e.to_string())?;
    }
    let summary = format!(
        "makespan {:.2} s (lower bound {:.2} s), {} actions on {:?}",
        plan.makespan,
        plan.lower_bound,
        plan.schedule.len(),
        arms
    );
    r.status(JobState::Published, summary.clone()).await;
    let Some(sub) = status_sub else {
        return Ok(summary);
    };
    let deadline = tokio::time::Instant::now() + ctx.execute_timeout;
    loop {
        let left = deadline.saturating_duration_since(tokio::time::Instant::now());
        let s = sub
            .recv_timeout(left)
            .await
            .map_err(|_| {
                format!(
                    "workcell {cell:?} did not finish executing within {:?}",
                    ctx.execute_timeout
                )
            })?
            .msg;
        if s.plan != job.id {
            continue;
        }
        match s.state {
            ExecutionState::Done => return Ok(format!("executed; {summary}")),
            ExecutionState::Rejected | ExecutionState::Fault => {
                return Err(format!("workcell {cell:?} {:?}: {}", s.state, s.message));
            }
            _ => {}
        }
    }
}
