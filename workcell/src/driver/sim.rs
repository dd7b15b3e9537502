//! [`SimArm`]: a simulated arm that integrates the streamed set-points in real time, with
//! faults a test can inject through its [`SimControl`].
//!
//! Model, per joint, every `state()`/`command()` call advances the simulation to now:
//! `qd = clamp(qd_ff + gain · (q_target(τ) − q), ±v_max)`, `q += qd · dt` (a velocity-limited
//! first-order tracker: it follows a smooth trajectory closely and lags a jump). Like a
//! real controller's interpolator, until the next command arrives the target follows the
//! command's preview (cubic Hermite between its points, velocities linear), and after the
//! preview's last point it is extrapolated along that point's velocity for at most
//! [`EXTRAPOLATE`]; so a late control tick does not make the arm leave its trajectory.

use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Instant;

use crate::driver::{ArmDriver, ArmState, DriverError, JointCommand};

/// Position gain of the simulated tracker (1/s).
const GAIN: f64 = 40.0;
/// Largest integration step (s): GAIN · SUB_STEP = 0.04, far inside Euler's stability bound.
const SUB_STEP: f64 = 0.001;

/// Longest a set-point is extrapolated along its velocity (simulated seconds).
const EXTRAPOLATE: f64 = 0.25;

/// A fault to inject into a running [`SimArm`].
#[derive(Debug, Clone, PartialEq)]
pub enum SimFault {
    /// The next command fails with this controller fault (and the arm stops).
    Error(String),
    /// The controller stops reporting: `state()` keeps returning the same stamp, and the
    /// arm stops where it is (a stalled stream).
    Freeze,
    /// The arm stops tracking (brakes engaged): it holds position whatever is commanded.
    Stuck,
}

#[derive(Debug)]
struct Inner {
    name: String,
    joint_names: Vec<String>,
    q: Vec<f64>,
    qd: Vec<f64>,
    target: Option<JointCommand>,
    /// Simulated time the target was commanded.
    target_t: f64,
    v_max: Vec<f64>,
    epoch: Instant,
    /// Simulated seconds per wall-clock second.
    rate: f64,
    last: f64,
    fault: Option<SimFault>,
    stopped: bool,
    commands: u64,
    stops: u64,
}

impl Inner {
    fn advance(&mut self) {
        let now = self.epoch.elapsed().as_secs_f64() * self.rate;
        if matches!(self.fault, Some(SimFault::Freeze)) {
            // time stands still for the outside world
            self.qd.iter_mut().for_each(|v| *v = 0.0);
            return;
        }
        let dt = (now - self.last).max(0.0);
        self.last = now;
        let hold = self.stopped || matches!(self.fault, Some(SimFault::Stuck | SimFault::Error(_)));
        // Explicit Euler is only stable for GAIN · h < 2; a caller that polls rarely (a
        // stalled loop, a test that sleeps) must not make the arm overshoot its target, so
        // integrate in sub-steps of at most SUB_STEP.
        let steps = (dt / SUB_STEP).ceil().max(1.0) as usize;
        let h = dt / steps as f64;
        let t0 = now - dt;
        for i in 0..steps {
            let tau = (t0 + (i + 1) as f64 * h - self.target_t).max(0.0);
            for j in 0..self.q.len() {
                let v = match (&self.target, hold) {
                    (Some(t), false) => {
                        let (goal, ff) = target_at(t, j, tau);
                        let v = ff + GAIN * (goal - self.q[j]);
                        v.clamp(-self.v_max[j], self.v_max[j])
                    }
                    _ => 0.0,
                };
                self.qd[j] = v;
                self.q[j] += v * h;
            }
        }
    }
}

/// Target position and feed-forward velocity of joint `j`, `tau` arm seconds after the
/// command `cmd` (see the module docs).
fn target_at(cmd: &JointCommand, j: usize, tau: f64) -> (f64, f64) {
    let (mut t0, mut q0, mut v0) = (0.0, cmd.q[j], cmd.qd[j]);
    for p in &cmd.preview {
        let (Some(&q1), Some(&v1)) = (p.q.get(j), p.qd.get(j)) else {
            break;
        };
        let h = p.dt - t0;
        if h.is_nan() || h <= 0.0 {
            break;
        }
        if tau < p.dt {
            let s = (tau - t0) / h;
            let (s2, s3) = (s * s, s * s * s);
            let q = (2.0 * s3 - 3.0 * s2 + 1.0) * q0
                + (s3 - 2.0 * s2 + s) * h * v0
                + (-2.0 * s3 + 3.0 * s2) * q1
                + (s3 - s2) * h * v1;
            return (q, (1.0 - s) * v0 + s * v1);
        }
        (t0, q0, v0) = (p.dt, q1, v1);
    }
    (q0 + v0 * (tau - t0).min(EXTRAPOLATE), v0)
}

/// A simulated arm (see the module docs).
pub struct SimArm {
    inner: Arc<Mutex<Inner>>,
    joint_names: Vec<String>,
}

/// The test's side of a [`SimArm`]: inject faults, read the true state, count calls.
#[derive(Clone)]
pub struct SimControl {
    inner: Arc<Mutex<Inner>>,
}

fn lock(m: &Mutex<Inner>) -> MutexGuard<'_, Inner> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

impl SimArm {
    /// Runs the simulation `rate` simulated seconds per wall-clock second (a time-lapse;
    /// speeds stay within `v_max` in simulated time, stamps stay monotonic). Non-positive or non-finite rates are
    /// ignored (the clock stays at 1).
    pub fn with_clock_rate(self, rate: f64) -> SimArm {
        if rate.is_finite() && rate > 0.0 {
            let mut s = lock(&self.inner);
            s.advance();
            // the simulated clock restarts at the time reached so far
            s.epoch = Instant::now() - std::time::Duration::from_secs_f64(s.last / rate);
            s.rate = rate;
        }
        self
    }

    /// An arm named `name` at `q0`, with per-joint speed limits `v_max` (rad/s).
    pub fn new(
        name: &str,
        joint_names: Vec<String>,
        q0: Vec<f64>,
        v_max: Vec<f64>,
    ) -> (SimArm, SimControl) {
        let n = joint_names.len();
        let inner = Arc::new(Mutex::new(Inner {
            name: name.to_string(),
            joint_names: joint_names.clone(),
            qd: vec![0.0; n],
            q: q0,
            target: None,
            target_t: 0.0,
            v_max,
            epoch: Instant::now(),
            rate: 1.0,
            last: 0.0,
            fault: None,
            stopped: false,
            commands: 0,
            stops: 0,
        }));
        (
            SimArm {
                inner: Arc::clone(&inner),
                joint_names,
            },
            SimControl { inner },
        )
    }
}

impl ArmDriver for SimArm {
    fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    fn state(&mut self) -> Result<ArmState, DriverError> {
        let mut s = lock(&self.inner);
        s.advance();
        Ok(ArmState {
            q: s.q.clone(),
            qd: s.qd.clone(),
            stamp: s.last,
        })
    }

    fn command(&mut self, cmd: &JointCommand) -> Result<(), DriverError> {
        let mut s = lock(&self.inner);
        s.advance();
        if cmd.q.len() != s.q.len() || cmd.qd.len() != s.q.len() {
            return Err(DriverError::Dimension {
                arm: s.name.clone(),
                got: cmd.q.len().min(cmd.qd.len()),
                expected: s.q.len(),
            });
        }
        if let Some(SimFault::Error(detail)) = &s.fault {
            return Err(DriverError::Fault {
                arm: s.name.clone(),
                detail: detail.clone(),
            });
        }
        s.stopped = false;
        s.commands += 1;
        s.target = Some(cmd.clone());
        s.target_t = s.last;
        Ok(())
    }

    fn stop(&mut self) -> Result<(), DriverError> {
        let mut s = lock(&self.inner);
        s.advance();
        s.stopped = true;
        s.stops += 1;
        s.target = None;
        s.qd.iter_mut().for_each(|v| *v = 0.0);
        Ok(())
    }

    fn clock_rate(&self) -> f64 {
        lock(&self.inner).rate
    }
}

impl SimControl {
    /// Injects a fault (takes effect at the next call).
    pub fn inject(&self, fault: SimFault) {
        let mut s = lock(&self.inner);
        s.advance();
        s.fault = Some(fault);
    }

    /// Clears the fault.
    pub fn clear(&self) {
        let mut s = lock(&self.inner);
        s.fault = None;
        s.last = s.epoch.elapsed().as_secs_f64() * s.rate;
    }

    /// The simulated joint positions now.
    pub fn q(&self) -> Vec<f64> {
        let mut s = lock(&self.inner);
        s.advance();
        s.q.clone()
    }

    /// Commands accepted so far.
    pub fn commands(&self) -> u64 {
        lock(&self.inner).commands
    }

    /// Stops received so far.
    pub fn stops(&self) -> u64 {
        lock(&self.inner).stops
    }

    /// True when the arm was stopped and not commanded since.
    pub fn is_stopped(&self) -> bool {
        lock(&self.inner).stopped
    }

    /// Joint names.
    pub fn joint_names(&self) -> Vec<String> {
        lock(&self.inner).joint_names.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arm() -> (SimArm, SimControl) {
        SimArm::new(
            "a",
            vec!["j1".into(), "j2".into()],
            vec![0.0, 0.0],
            vec![1.0, 1.0],
        )
    }

    #[test]
    fn tracks_a_target_within_speed_limits() {
        let (mut a, c) = arm();
        a.command(&JointCommand {
            q: vec![0.05, -0.05],
            qd: vec![0.0, 0.0],
            preview: Vec::new(),
        })
        .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(300));
        let s = a.state().unwrap();
        assert!((s.q[0] - 0.05).abs() < 1e-3, "{:?}", s.q);
        assert!((s.q[1] + 0.05).abs() < 1e-3, "{:?}", s.q);
        assert_eq!(c.commands(), 1);
        // a far target is reached no faster than v_max
        a.command(&JointCommand {
            q: vec![10.0, 0.0],
            qd: vec![0.0, 0.0],
            preview: Vec::new(),
        })
        .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(100));
        let s = a.state().unwrap();
        assert!(s.q[0] < 0.05 + 1.0 * 0.2, "{:?}", s.q);
    }

    #[test]
    fn a_late_tick_does_not_make_the_arm_fall_behind() {
        // moving at 0.5 rad/s, the next set-point is 100 ms late: the arm keeps going
        let (mut a, _c) = arm();
        a.command(&JointCommand {
            q: vec![0.0, 0.0],
            qd: vec![0.5, 0.0],
            preview: Vec::new(),
        })
        .unwrap();
        let t0 = a.state().unwrap().stamp;
        std::thread::sleep(std::time::Duration::from_millis(100));
        let s = a.state().unwrap();
        let expected = 0.5 * (s.stamp - t0);
        assert!(
            (s.q[0] - expected).abs() < 0.01,
            "q {} expected {expected}",
            s.q[0]
        );
    }

    #[test]
    fn a_late_tick_follows_the_preview_around_a_turn() {
        // the set-point turns back at 50 ms; the next command comes 150 ms later
        let (mut a, _c) = arm();
        let point = |dt: f64, q: f64, qd: f64| crate::driver::PreviewPoint {
            dt,
            q: vec![q, 0.0],
            qd: vec![qd, 0.0],
        };
        a.command(&JointCommand {
            q: vec![0.0, 0.0],
            qd: vec![0.5, 0.0],
            preview: vec![
                point(0.05, 0.0125, 0.0),
                point(0.1, 0.0, -0.5),
                point(1.0, -0.45, -0.5),
            ],
        })
        .unwrap();
        let t0 = a.state().unwrap().stamp;
        std::thread::sleep(std::time::Duration::from_millis(150));
        let s = a.state().unwrap();
        let tau = s.stamp - t0;
        // on the preview's last segment: q = -0.5 (tau - 0.1); extrapolation of the first
        // set-point would have gone the other way, to +0.075
        let expected = -0.5 * (tau - 0.1);
        assert!(tau > 0.1 && tau < 1.0, "slept {tau} s");
        assert!(
            (s.q[0] - expected).abs() < 0.01,
            "q {} expected {expected}",
            s.q[0]
        );
    }

    #[test]
    fn a_time_lapse_arm_moves_in_its_own_time_within_its_own_speed_limits() {
        let (a, _c) = arm();
        let mut a = a.with_clock_rate(10.0);
        assert_eq!(a.clock_rate(), 10.0);
        let s0 = a.state().unwrap();
        a.command(&JointCommand {
            q: vec![10.0, 0.0],
            qd: vec![0.0, 0.0],
            preview: Vec::new(),
        })
        .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(100));
        let s = a.state().unwrap();
        let sim_dt = s.stamp - s0.stamp;
        // 100 ms of wall time is about 1 s of simulated time
        assert!(sim_dt > 0.9, "{sim_dt}");
        // and the arm moved no faster than v_max = 1 rad/s in simulated time
        assert!(s.q[0] <= 1.0 * sim_dt + 1e-9, "{} after {sim_dt}", s.q[0]);
        assert!(s.q[0] > 0.8, "{}", s.q[0]);
        // a bad rate is ignored
        let (b, _) = arm();
        assert_eq!(b.with_clock_rate(f64::NAN).clock_rate(), 1.0);
    }

    #[test]
    fn faults_fail_commands_freeze_stamps_and_stop_holds() {
        let (mut a, c) = arm();
        c.inject(SimFault::Error("overcurrent".into()));
        let e = a
            .command(&JointCommand {
                q: vec![0.0, 0.0],
                qd: vec![0.0, 0.0],
                preview: Vec::new(),
            })
            .unwrap_err();
        assert!(e.to_string().contains("overcurrent"));
        c.clear();
        c.inject(SimFault::Freeze);
        let s1 = a.state().unwrap().stamp;
        std::thread::sleep(std::time::Duration::from_millis(20));
        assert_eq!(a.state().unwrap().stamp, s1);
        c.clear();
        a.command(&JointCommand {
            q: vec![1.0, 1.0],
            qd: vec![0.0, 0.0],
            preview: Vec::new(),
        })
        .unwrap();
        a.stop().unwrap();
        let q = c.q();
        std::thread::sleep(std::time::Duration::from_millis(30));
        assert_eq!(c.q(), q, "a stopped arm holds");
        assert!(c.is_stopped());
        let e = a
            .command(&JointCommand {
                q: vec![1.0],
                qd: vec![0.0],
                preview: Vec::new(),
            })
            .unwrap_err();
        assert!(matches!(
            e,
            DriverError::Dimension {
                got: 1,
                expected: 2,
                ..
            }
        ));
    }
}
