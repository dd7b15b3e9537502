//! One execution: every arm of the plan follows its trajectory from one agreed start
//! instant; [`Execution::step`] runs one control tick.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use duet_protocol::Trajectory;

use crate::driver::{ArmDriver, ArmState, JointCommand, PreviewPoint};
use crate::sample::{end_time, sample};

/// How far ahead each command previews the trajectory, in wall-clock seconds: a control
/// tick up to this late leaves an interpolating driver on its trajectory (in a 10x
/// time-lapse that is 10 s of the arm's time). A loaded machine starves the control loop
/// for a few hundred milliseconds at times; 0.25 s was not enough under a parallel build.
const PREVIEW_WALL: f64 = 1.0;
/// Spacing of the preview points in the arm's time (the trajectory's own sample spacing
/// at most), and their largest number.
const PREVIEW_STEP: f64 = 0.05;
const PREVIEW_POINTS: usize = 256;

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
                    let v_max = self.v_max.get(arm);
                    let clamp = |mut qd: Vec<f64>| {
                        if let Some(v) = v_max {
                            for (x, m) in qd.iter_mut().zip(v) {
                                *x = x.clamp(-m, *m);
                            }
                        }
                        qd
                    };
                    let cmd = JointCommand {
                        q: q_des,
                        qd: clamp(qd_des),
                        preview: preview(traj, t, self.clock_rate, self.end_t)
                            .map(|(dt, q, qd)| PreviewPoint {
                                dt,
                                q,
                                qd: clamp(qd),
                            })
                            .collect(),
                    };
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

/// The preview of `traj` after plan time `t`: `(dt, q, qd)` points at most
/// [`PREVIEW_STEP`] apart (wider only when [`PREVIEW_POINTS`] would not cover the horizon,
/// above a 12.8x time-lapse) over [`PREVIEW_WALL`] of wall-clock time, up to the plan's end.
fn preview(
    traj: &Trajectory,
    t: f64,
    clock_rate: f64,
    end_t: f64,
) -> impl Iterator<Item = (f64, Vec<f64>, Vec<f64>)> + '_ {
    let horizon = (PREVIEW_WALL * clock_rate).min(end_t - t).max(0.0);
    let n = ((horizon / PREVIEW_STEP).ceil() as usize).min(PREVIEW_POINTS);
    let step = if n > 0 { horizon / n as f64 } else { 0.0 };
    (1..=n).map(move |k| {
        let dt = k as f64 * step;
        let (q, qd) = sample(traj, t.max(0.0) + dt);
        (dt, q, qd)
    })
}

/// Stops every arm; failures are logged (a stop is attempted on every arm regardless).
pub(crate) fn stop_all<D: ArmDriver>(drivers: &mut BTreeMap<String, D>) {
    for (arm, d) in drivers.iter_mut() {
        if let Err(e) = d.stop() {
            tracing::error!(%arm, error = %e, "stop failed");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::driver::SimArm;
    use duet_protocol::TrajectoryPoint;

    /// One joint on `q = A (1 − cos ωt)`: 1.5 rad/s and 4.5 rad/s² at the peaks, sampled
    /// 0.05 s apart, 4 s long.
    fn curve() -> Trajectory {
        let (a, w) = (0.5, 3.0);
        let points = (0..=80)
            .map(|k| {
                let t = k as f64 * 0.05;
                TrajectoryPoint {
                    t,
                    q: vec![a * (1.0 - (w * t).cos())],
                    qd: vec![a * w * (w * t).sin()],
                    qdd: vec![a * w * w * (w * t).cos()],
                }
            })
            .collect();
        Trajectory {
            joint_names: vec!["j1".into()],
            points,
        }
    }

    /// Runs [`curve`] at a 10x time-lapse on a simulated arm (tracking tolerance 0.05 rad),
    /// sleeping `pause(n)` ms after the `n`-th control tick; panics on a fault.
    fn run_with_pauses(pause: impl Fn(u32) -> u64) {
        let rate = 10.0;
        let (arm, _ctl) = SimArm::new("left", vec!["j1".into()], vec![0.0], vec![2.0]);
        let mut drivers = BTreeMap::from([("left".to_string(), arm.with_clock_rate(rate))]);
        let parts = BTreeMap::from([("left".to_string(), curve())]);
        let start = Instant::now();
        let mut exec = Execution::new(
            "p".into(),
            start,
            parts,
            1,
            rate,
            BTreeMap::from([("left".to_string(), vec![2.0])]),
        );
        let monitor = Monitor {
            tracking_tolerance: 0.05,
            stall_timeout: Duration::from_secs(5),
            settle_timeout: Duration::from_secs(5),
        };
        let mut n = 0u32;
        loop {
            let mut states = Vec::new();
            match exec.step(&mut drivers, &monitor, Instant::now(), &mut states) {
                Step::Done => break,
                Step::Fault(m) => panic!("{m}"),
                Step::Waiting | Step::Running => {}
            }
            n += 1;
            std::thread::sleep(Duration::from_millis(pause(n)));
            assert!(start.elapsed() < Duration::from_secs(5), "never finished");
        }
    }

    #[test]
    fn a_control_loop_starved_for_300_ms_in_a_time_lapse_stays_on_the_trajectory() {
        // CI failure (tests/processes.rs under a parallel build): `tracking error 0.1109 rad
        // at t=58.768` at a 10x time-lapse. A tick 300 ms late is 3 s of the arm's time,
        // past a 0.25 s wall-clock preview: the arm extrapolated, then held, and left the
        // curve. The preview now covers a second of wall-clock time.
        // The third tick is 300 ms late: the curve's 0.3..3.3 s pass without a command.
        run_with_pauses(|n| if n == 3 { 300 } else { 4 });
    }

    #[test]
    fn late_control_ticks_in_a_time_lapse_do_not_fault_the_tracking() {
        // CI failure: at a 10x time-lapse a control tick 30 ms late is 0.3 s of the arm's
        // time; an arm that only extrapolated its last set-point drifted off the curve
        // (0.102 rad at t = 43.6 s of showcase 1). The command's preview of the next
        // set-points keeps it on the trajectory.
        // Every fifth tick is 30 ms late (0.3 s of the arm's time).
        run_with_pauses(|n| if n % 5 == 0 { 30 } else { 4 });
    }
}
