//! One execution: every arm of the plan follows its trajectory from one agreed start
//! instant; [`Execution::step`] runs one control tick.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use duet_protocol::Trajectory;

use crate::driver::{ArmDriver, ArmState, JointCommand};
use crate::sample::{end_time, sample};

/// Thresholds of the execution monitor.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Monitor {
    pub tracking_tolerance: f64,
    pub stall_timeout: Duration,
    pub settle_timeout: Duration,
}

/// What a tick found.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Step {
    /// Before the start instant.
    Waiting,
    /// Moving.
    Running,
    /// Every arm reached its last sample.
    Done,
    /// Something is wrong: stop everything.
    Fault(String),
}

pub(crate) struct Execution {
    pub plan: String,
    pub start: Instant,
    pub parts: BTreeMap<String, Trajectory>,
    pub end_t: f64,
    pub announced: bool,
    /// Planner tokens alive when the plan was accepted (a lost link is all of them gone).
    pub planners_at_start: usize,
    /// Plan seconds per wall-clock second (the drivers' [`ArmDriver::clock_rate`]).
    pub clock_rate: f64,
    /// Speed limit per joint of each arm of the plan (rad/s), for the feed-forward clamp.
    v_max: BTreeMap<String, Vec<f64>>,
    stamps: BTreeMap<String, (f64, Instant)>,
}

impl Execution {
    pub fn new(
        plan: String,
        start: Instant,
        parts: BTreeMap<String, Trajectory>,
        planners: usize,
        clock_rate: f64,
        v_max: BTreeMap<String, Vec<f64>>,
    ) -> Self {
        let end_t = parts.values().map(end_time).fold(0.0, f64::max);
        Execution {
            plan,
            start,
            parts,
            end_t,
            announced: false,
            planners_at_start: planners,
            clock_rate,
            v_max,
            stamps: BTreeMap::new(),
        }
    }

    /// Plan seconds since the agreed start (negative before it), at the drivers' clock rate.
    pub fn t(&self, now: Instant) -> f64 {
        let wall = if now >= self.start {
            now.duration_since(self.start).as_secs_f64()
        } else {
            -self.start.duration_since(now).as_secs_f64()
        };
        wall * self.clock_rate
    }

    /// One control tick: read every arm, check it, command the plan's arms. `states`
    /// receives each arm's measured state (for publishing).
    pub fn step<D: ArmDriver>(
        &mut self,
        drivers: &mut BTreeMap<String, D>,
        monitor: &Monitor,
        now: Instant,
        states: &mut Vec<(String, ArmState)>,
    ) -> Step {
        let t = self.t(now);
        let mut all_settled = true;
        for (arm, driver) in drivers.iter_mut() {
            let state = match driver.state() {
                Ok(s) => s,
                Err(e) => return Step::Fault(e.to_string()),
            };
            // a stalled stream: the controller stopped reporting
            match self.stamps.get(arm) {
                Some((stamp, since)) if *stamp == state.stamp => {
                    if now.duration_since(*since) > monitor.stall_timeout {
                        return Step::Fault(format!(
                            "arm `{arm}`: no new state for {} ms (stalled controller stream)",
                            now.duration_since(*since).as_millis()
                        ));
                    }
                }
                _ => {
                    self.stamps.insert(arm.clone(), (state.stamp, now));
                }
            }
            if let Some(traj) = self.parts.get(arm) {
                let (q_des, qd_des) = sample(traj, t.max(0.0));
                let err = state
                    .q
                    .iter()
                    .zip(&q_des)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                if err > monitor.tracking_tolerance {
                    return Step::Fault(format!(
                        "arm `{arm}`: tracking error {err:.4} rad at t={t:.3} (tolerance {})",
                        monitor.tracking_tolerance
                    ));
                }
                let final_q = &traj.points[traj.points.len() - 1].q;
                let final_err = state
                    .q
                    .iter()
                    .zip(final_q)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                if t >= 0.0 {
                    // the cubic between two in-limit samples can overshoot the speed limit
                    // by a fraction of a percent (the verification bounds it): the
                    // feed-forward is clamped, the position set-point is what is tracked
                    let mut qd = qd_des;
                    if let Some(v) = self.v_max.get(arm) {
                        for (x, m) in qd.iter_mut().zip(v) {
                            *x = x.clamp(-m, *m);
                        }
                    }
                    let cmd = JointCommand { q: q_des, qd };
                    if let Err(e) = driver.command(&cmd) {
                        return Step::Fault(e.to_string());
                    }
                }
                if t < self.end_t || final_err > monitor.tracking_tolerance / 10.0 {
                    all_settled = false;
                }
            }
            states.push((arm.clone(), state));
        }
        if t < 0.0 {
            return Step::Waiting;
        }
        if all_settled {
            return Step::Done;
        }
        if t > self.end_t + monitor.settle_timeout.as_secs_f64() {
            return Step::Fault(format!(
                "arms did not settle at their last samples within {:?} of the end",
                monitor.settle_timeout
            ));
        }
        Step::Running
    }
}

/// Stops every arm; failures are logged (a stop is attempted on every arm regardless).
pub(crate) fn stop_all<D: ArmDriver>(drivers: &mut BTreeMap<String, D>) {
    for (arm, d) in drivers.iter_mut() {
        if let Err(e) = d.stop() {
            tracing::error!(%arm, error = %e, "stop failed");
        }
    }
}
