//! What the service serves to late joiners: its stored problems, the templates' latest
//! versions, plans, per-arm trajectories and job statuses.

use std::sync::Arc;

use duet_net::{Queryable, Session, serve};
use duet_protocol::Key;
use duet_protocol::keys::patterns;
use duet_protocol::messages::{
    ArmTrajectory, JobStatus, PlanMessage, ProblemMessage, TemplateMessage,
};

use super::error::ServiceError;
use super::store::Store;

/// Declares the service's queryables (kept alive by the returned handles).
pub(super) async fn declare_queryables(
    session: &Session,
    store: &Arc<Store>,
) -> Result<Vec<Queryable>, ServiceError> {
    let s = Arc::clone(store);
    let problems = serve(session, patterns::all_problems(), move |_| {
        let ps = s.problems().map_err(|e| e.to_string())?;
        Ok(ps
            .into_iter()
            .map(|p: ProblemMessage| (Key::Problem { id: p.id.clone() }, p))
            .collect())
    })
    .await?;
    let s = Arc::clone(store);
    let templates = serve(session, patterns::all_templates(), move |_| {
        let ts = s.latest_templates().map_err(|e| e.to_string())?;
        Ok(ts
            .into_values()
            .map(|t: TemplateMessage| {
                (
                    Key::Template {
                        name: t.name.clone(),
                    },
                    t,
                )
            })
            .collect())
    })
    .await?;
    let s = Arc::clone(store);
    let plans = serve(session, patterns::all_plans(), move |_| {
        let ps = s.plans().map_err(|e| e.to_string())?;
        Ok(ps
            .into_iter()
            .map(|p: PlanMessage| (Key::Plan { id: p.id.clone() }, p))
            .collect())
    })
    .await?;
    let s = Arc::clone(store);
    let trajectories = serve(session, patterns::all_trajectories(), move |_| {
        let ts = s.trajectories().map_err(|e| e.to_string())?;
        Ok(ts
            .into_iter()
            .map(|t: ArmTrajectory| {
                (
                    Key::ArmTrajectory {
                        cell: t.workcell.clone(),
                        arm: t.arm.clone(),
                    },
                    t,
                )
            })
            .collect())
    })
    .await?;
    let s = Arc::clone(store);
    let statuses = serve(session, patterns::all_job_statuses(), move |_| {
        let ss = s.job_statuses().map_err(|e| e.to_string())?;
        Ok(ss
            .into_iter()
            .map(|j: JobStatus| (Key::JobStatus { id: j.id.clone() }, j))
            .collect())
    })
    .await?;
    Ok(vec![problems, templates, plans, trajectories, statuses])
}
