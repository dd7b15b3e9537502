//! Accepting a plan: its arms' trajectories are collected until every arm of the plan has
//! its own, then checked against the cell (off the async workers) and recorded before
//! anything moves. A plan that fails any step is rejected with the reason, and no arm moves.

use std::collections::{BTreeMap, BTreeSet};
use std::time::Instant;

use duet_protocol::Key;
use duet_protocol::messages::{ArmTrajectory, ExecutionState};

use crate::agent::exec::Execution;
use crate::agent::run::Agent;
use crate::driver::ArmDriver;
use crate::verify::verify_plan;

impl Agent {
    /// One arm's trajectory of a plan arrived on `key`.
    pub(super) async fn on_part(&mut self, key: Key, part: ArmTrajectory) {
        let plan = part.plan.clone();
        if self.finished.contains(&plan) || self.state.knows(&plan) {
            tracing::debug!(%plan, arm = %part.arm, "plan already handled; ignoring");
            return;
        }
        if let Key::ArmTrajectory { arm, .. } = &key {
            if *arm != part.arm {
                self.finished.insert(plan.clone());
                self.status(
                    &plan,
                    ExecutionState::Rejected,
                    format!(
                        "trajectory for arm `{}` arrived on the key of arm `{arm}`",
                        part.arm
                    ),
                )
                .await;
                return;
            }
        }
        if let Some(exec) = &self.exec {
            if exec.plan == plan {
                return;
            }
            let busy = exec.plan.clone();
            self.status(
                &plan,
                ExecutionState::Rejected,
                format!("busy executing plan `{busy}`"),
            )
            .await;
            return;
        }
        let needed: BTreeSet<String> = part.arms.iter().cloned().collect();
        let parts = self.pending.entry(plan.clone()).or_default();
        parts.insert(part.arm.clone(), part);
        let have: BTreeSet<String> = parts.keys().cloned().collect();
        if !needed.is_subset(&have) {
            tracing::info!(%plan, have = ?have, needed = ?needed, "waiting for the other arms' trajectories");
            return;
        }
        let parts = self.pending.remove(&plan).unwrap_or_default();
        self.status(
            &plan,
            ExecutionState::Verifying,
            format!("checking {} trajectories", parts.len()),
        )
        .await;
        let mut current = BTreeMap::new();
        for (arm, d) in self.drivers.iter_mut() {
            match d.state() {
                Ok(s) => {
                    current.insert(arm.clone(), s.q);
                }
                Err(e) => {
                    self.finished.insert(plan.clone());
                    self.status(
                        &plan,
                        ExecutionState::Rejected,
                        format!("cannot read the arm state: {e}"),
                    )
                    .await;
                    return;
                }
            }
        }
        // the checks sample the whole motion: off the async workers
        let (cell, opts) = (self.cell.clone(), self.opts.verify);
        let (plan_id, checked) = (plan.clone(), parts.clone());
        let verdict = tokio::task::spawn_blocking(move || {
            verify_plan(&cell, &plan_id, &checked, &current, &opts)
        })
        .await;
        let rejection = match verdict {
            Ok(Ok(())) => None,
            Ok(Err(r)) => Some(r.to_string()),
            Err(e) => Some(format!("plan `{plan}`: the verification failed: {e}")),
        };
        if let Some(message) = rejection {
            self.finished.insert(plan.clone());
            self.status(&plan, ExecutionState::Rejected, message).await;
            return;
        }
        if let Err(e) = self.state.started(&plan) {
            self.finished.insert(plan.clone());
            self.status(
                &plan,
                ExecutionState::Rejected,
                format!("cannot record the plan before moving: {e}"),
            )
            .await;
            return;
        }
        let start = Instant::now() + self.opts.start_delay;
        let arms: Vec<String> = parts.keys().cloned().collect();
        let trajs = parts.into_iter().map(|(a, p)| (a, p.trajectory)).collect();
        let v_max = arms
            .iter()
            .filter_map(|a| {
                let cfg = self.cell.arm(a)?;
                Some((a.clone(), cfg.limits.iter().map(|l| l.v_max).collect()))
            })
            .collect();
        let exec = Execution::new(
            plan.clone(),
            start,
            trajs,
            self.planners.len(),
            self.clock_rate,
            v_max,
        );
        let msg = format!(
            "verified; arms {arms:?} start together in {} ms, {:.2} s of motion",
            self.opts.start_delay.as_millis(),
            exec.end_t
        );
        self.exec = Some(exec);
        self.status(&plan, ExecutionState::Ready, msg).await;
    }
}
