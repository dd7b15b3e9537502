//! Arm hardware behind a trait: [`ArmDriver`] is what a real controller (KUKA FRI, a ROS
//! bridge) implements; [`SimArm`] is the simulated arm used until then; [`Limited`] is the
//! safety wrapper that sits between the agent and any driver.
//!
//! The agent streams one [`JointCommand`] per control tick (a point of the trajectory,
//! interpolated at the tick's time, with a short preview of the points after it) and reads
//! the [`ArmState`] back. A driver whose state
//! `stamp` stops advancing is a stalled stream: the agent stops every arm.

mod limiter;
mod sim;

use thiserror::Error;

pub use limiter::{JointLimit, Limited};
pub use sim::{SimArm, SimControl, SimFault};

/// Measured state of an arm.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmState {
    /// Joint positions (rad), in the driver's joint order.
    pub q: Vec<f64>,
    /// Joint velocities (rad/s).
    pub qd: Vec<f64>,
    /// Driver time of the measurement (seconds, monotonic); it advances while the arm's
    /// controller is alive.
    pub stamp: f64,
}

/// One set-point of a streamed trajectory, with a preview of the ones after it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct JointCommand {
    /// Target positions (rad).
    pub q: Vec<f64>,
    /// Feed-forward velocities (rad/s).
    pub qd: Vec<f64>,
    /// The trajectory's next set-points, `dt` ascending. A driver with an interpolator (a
    /// ROS trajectory controller, [`SimArm`]) follows them should the next command be late,
    /// instead of extrapolating from this one; a hard real-time stream that takes one
    /// set-point per cycle may ignore them. Empty: no preview.
    pub preview: Vec<PreviewPoint>,
}

/// A set-point `dt` seconds of the arm's time after the [`JointCommand`] it belongs to.
#[derive(Debug, Clone, PartialEq)]
pub struct PreviewPoint {
    /// Arm seconds after the command (> 0).
    pub dt: f64,
    /// Target positions (rad).
    pub q: Vec<f64>,
    /// Feed-forward velocities (rad/s).
    pub qd: Vec<f64>,
}

/// Hardware (or simulated) arm. Calls come from one control loop at the control rate; none
/// may block for long.
pub trait ArmDriver: Send {
    /// Joint names, in the order of every vector this driver takes and returns.
    fn joint_names(&self) -> &[String];
    /// The latest measured state.
    fn state(&mut self) -> Result<ArmState, DriverError>;
    /// Streams one set-point (the arm tracks it until the next one).
    fn command(&mut self, cmd: &JointCommand) -> Result<(), DriverError>;
    /// Stops now and holds the current position. Must succeed whenever possible, even after
    /// another call failed.
    fn stop(&mut self) -> Result<(), DriverError>;
    /// Seconds of the arm's time per wall-clock second: 1 for real hardware (the default).
    /// A simulated arm may run faster ([`SimArm::with_clock_rate`]) so a long plan executes
    /// as a time-lapse; the agent then advances the plan's clock at the same rate and the
    /// safety wrapper measures speeds in the arm's time.
    fn clock_rate(&self) -> f64 {
        1.0
    }
}

/// Boxed drivers are drivers (the agent holds `Box<dyn ArmDriver>`).
impl<D: ArmDriver + ?Sized> ArmDriver for Box<D> {
    fn joint_names(&self) -> &[String] {
        (**self).joint_names()
    }
    fn state(&mut self) -> Result<ArmState, DriverError> {
        (**self).state()
    }
    fn command(&mut self, cmd: &JointCommand) -> Result<(), DriverError> {
        (**self).command(cmd)
    }
    fn stop(&mut self) -> Result<(), DriverError> {
        (**self).stop()
    }
    fn clock_rate(&self) -> f64 {
        (**self).clock_rate()
    }
}

/// What a driver (or the safety wrapper) refused or reported.
#[derive(Debug, Clone, Error, PartialEq)]
#[non_exhaustive]
pub enum DriverError {
    /// The controller reported a fault.
    #[error("arm `{arm}`: controller fault: {detail}")]
    Fault {
        /// Arm name.
        arm: String,
        /// What the controller said.
        detail: String,
    },
    /// A command with the wrong number of joints.
    #[error("arm `{arm}`: command has {got} joints, the arm has {expected}")]
    Dimension {
        /// Arm name.
        arm: String,
        /// Joints in the command.
        got: usize,
        /// Joints of the arm.
        expected: usize,
    },
    /// A commanded position outside the joint's limits.
    #[error("arm `{arm}`: joint `{joint}` commanded to {q:.4} rad, outside [{min:.4}, {max:.4}]")]
    PositionLimit {
        /// Arm name.
        arm: String,
        /// Joint name.
        joint: String,
        /// Commanded position.
        q: f64,
        /// Lower limit.
        min: f64,
        /// Upper limit.
        max: f64,
    },
    /// A velocity beyond the joint's limit (commanded or measured).
    #[error("arm `{arm}`: joint `{joint}` at {qd:.4} rad/s, limit {max:.4}")]
    VelocityLimit {
        /// Arm name.
        arm: String,
        /// Joint name.
        joint: String,
        /// Velocity.
        qd: f64,
        /// Limit.
        max: f64,
    },
    /// A preview point not after the one before it.
    #[error("arm `{arm}`: preview point at dt={dt} s is not after the point before it")]
    Preview {
        /// Arm name.
        arm: String,
        /// The offending point's time offset.
        dt: f64,
    },
    /// A non-finite number in a command.
    #[error("arm `{arm}`: joint `{joint}` command is not a finite number")]
    NotFinite {
        /// Arm name.
        arm: String,
        /// Joint name.
        joint: String,
    },
}
