//! Every message that crosses Zenoh. Each implements [`WireMessage`] with a unique kind.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::codec::WireMessage;
use crate::geometry::Pose;
use crate::plan::{Plan, Trajectory};
use crate::problem::{FrameDef, Problem, TemplateDef};
use crate::recording::Word;

/// A tracked tool pose from a bench (~60 Hz).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct ToolPose {
    /// Session the sample belongs to.
    pub session: String,
    /// Seconds since the session started.
    pub t: f64,
    /// Device name (`tool`).
    pub device: String,
    /// Frame of `pose`.
    pub parent: String,
    /// `parent_from_device`.
    pub pose: Pose,
    /// Per-device sequence number (loss detection).
    pub seq: u64,
}

/// A trigger press or release.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct TriggerEvent {
    /// Session.
    pub session: String,
    /// Seconds since the session started.
    pub t: f64,
    /// Device name.
    pub device: String,
    /// Pressed (true) or released.
    pub pressed: bool,
}

/// One utterance with its word times.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct Utterance {
    /// Session.
    pub session: String,
    /// Index of the utterance in the session (0-based).
    pub seq: u64,
    /// Seconds since the session started.
    pub t: f64,
    /// Transcript.
    pub text: String,
    /// Word times (may be empty).
    pub words: Vec<Word>,
}

/// A static frame seen at a bench.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct StaticFrame {
    /// Session.
    pub session: String,
    /// Seconds since the session started.
    pub t: f64,
    /// Frame name.
    pub name: String,
    /// Parent frame.
    pub parent: String,
    /// `parent_from_frame`.
    pub pose: Pose,
}

/// A bench starts a teaching session.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct SessionBegin {
    /// Bench name.
    pub bench: String,
    /// Session id (unique in the fleet).
    pub session: String,
    /// Root frame of the session's poses.
    pub reference_frame: String,
}

/// A bench ends a teaching session.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct SessionEnd {
    /// Bench name.
    pub bench: String,
    /// Session id.
    pub session: String,
    /// Seconds since the session started.
    pub t: f64,
    /// Utterances sent in the session (the planner checks it has all of them).
    pub utterances: u64,
}

/// The planner's answer to one utterance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct Feedback {
    /// Session.
    pub session: String,
    /// The utterance's `seq`.
    pub seq: u64,
    /// The utterance's text.
    pub text: String,
    /// Tasks understood (human-readable, one per OVC added).
    pub tasks: Vec<String>,
    /// Constraints understood (human-readable).
    pub constraints: Vec<String>,
    /// Other effects (a storage defined, a template saved).
    pub notes: Vec<String>,
    /// The error, when the utterance was rejected (nothing of it was applied).
    pub error: Option<String>,
}

/// A compiled problem, published by the planner (and stored).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct ProblemMessage {
    /// Problem id (the session it came from, or a name).
    pub id: String,
    /// The problem.
    pub problem: Problem,
}

/// A template in the fleet library.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct TemplateMessage {
    /// Template name (`glue a small bolt`).
    pub name: String,
    /// Version, increasing from 1 each time the name is taught again.
    pub version: u32,
    /// Bench it was taught at.
    pub bench: String,
    /// The template, including the location definitions its OVCs use.
    pub template: TemplateDef,
    /// Locations (and frames) the template refers to.
    pub locations: BTreeMap<String, crate::problem::LocationDef>,
}

/// What a workcell is: enough for a planner elsewhere to plan for it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct WorkcellDescription {
    /// Workcell name.
    pub workcell: String,
    /// The workcell file (TOML) as loaded by the agent.
    pub config_toml: String,
    /// Every URDF the workcell file refers to: path as written in the file → URDF text.
    pub urdfs: BTreeMap<String, String>,
    /// Arms, for display.
    pub arms: Vec<ArmSummary>,
}

/// An arm of a workcell, for display and checks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct ArmSummary {
    /// Arm name.
    pub name: String,
    /// Joint names in order.
    pub joint_names: Vec<String>,
    /// `world_from_base`.
    pub world_from_base: Pose,
    /// Home configuration (rad).
    pub home: Vec<f64>,
    /// Tool name.
    pub tool: String,
    /// What the tool can do (`glue`, `pick`, `place`).
    pub capabilities: Vec<String>,
}

/// Frames a workcell's detector reports, in the workcell's world frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct DetectedFrames {
    /// Workcell name.
    pub workcell: String,
    /// Frame name → pose (`parent` is the world frame or another detected frame).
    pub frames: BTreeMap<String, FrameDef>,
}

/// Where a job's problem comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub enum ProblemRef {
    /// A problem the planner has stored (a session id or a name).
    Stored(String),
    /// The problem itself.
    Inline(Problem),
}

/// A job from a factory system: plan this problem for that workcell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct Job {
    /// Job id, chosen by the submitter (unique).
    pub id: String,
    /// The problem.
    pub problem: ProblemRef,
    /// Target workcell.
    pub workcell: String,
    /// Solver time limit (seconds); `None` for the planner's default.
    pub time_limit: Option<f64>,
    /// Execute the plan once published (otherwise plan only).
    pub execute: bool,
    /// Work limit of the local search (moves). With `node_limit` too, the solver stops on
    /// work done, not on the clock (`time_limit` is then ignored), so the same job gives
    /// the same plan on any machine, however loaded.
    pub move_limit: Option<u64>,
    /// Work limit of the branch and bound (nodes); see `move_limit`.
    pub node_limit: Option<u64>,
}

/// A job's state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub enum JobState {
    /// Accepted, waiting.
    Queued,
    /// Fetching the workcell and re-grounding.
    Grounding,
    /// Solving (see `progress`).
    Solving,
    /// Plan published; waiting for execution.
    Published,
    /// Executed (or planned, when not executing).
    Done,
    /// Failed; `message` says why.
    Failed,
}

/// Status of a job, published on every change.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct JobStatus {
    /// Job id.
    pub id: String,
    /// State.
    pub state: JobState,
    /// Best makespan so far.
    pub makespan: Option<f64>,
    /// Best lower bound so far.
    pub lower_bound: Option<f64>,
    /// Human-readable detail (the error when failed).
    pub message: String,
}

/// A plan published for a workcell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct PlanMessage {
    /// Plan id (the job id).
    pub id: String,
    /// The plan.
    pub plan: Plan,
}

/// One arm's part of a plan, as its workcell agent receives it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct ArmTrajectory {
    /// Plan id.
    pub plan: String,
    /// Workcell it is for.
    pub workcell: String,
    /// Arm it is for.
    pub arm: String,
    /// Arms taking part in the plan (the agent starts when it holds all of them).
    pub arms: Vec<String>,
    /// The trajectory, times from the plan's common start.
    pub trajectory: Trajectory,
}

/// A joint state sample from a workcell (≥ 100 Hz while executing).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct JointState {
    /// Workcell.
    pub workcell: String,
    /// Arm.
    pub arm: String,
    /// Seconds since the plan's start (or since the agent started when idle).
    pub t: f64,
    /// Positions (rad).
    pub q: Vec<f64>,
    /// Velocities (rad/s).
    pub qd: Vec<f64>,
}

/// Execution state of a workcell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub enum ExecutionState {
    /// Nothing to do.
    Idle,
    /// Checking a received plan.
    Verifying,
    /// Plan accepted, waiting for all arms' trajectories or the start time.
    Ready,
    /// Moving.
    Executing,
    /// Plan finished.
    Done,
    /// Plan refused before moving (see `message`).
    Rejected,
    /// Stopped on a fault (see `message`).
    Fault,
}

/// Execution status of a workcell, published on every change.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct ExecutionStatus {
    /// Workcell.
    pub workcell: String,
    /// Plan id (empty when idle).
    pub plan: String,
    /// State.
    pub state: ExecutionState,
    /// Detail.
    pub message: String,
}

/// What a bench published in one session so far, served on its `log` key so a planner that
/// was down (or saw a gap in `seq`) can recover the messages it missed. Each list is in
/// publication order.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct SessionLog {
    /// Bench name.
    pub bench: String,
    /// Session id.
    pub session: String,
    /// The session's begin message.
    pub begin: Option<SessionBegin>,
    /// Static frames.
    pub frames: Vec<StaticFrame>,
    /// Tool poses (every device).
    pub poses: Vec<ToolPose>,
    /// Trigger events.
    pub buttons: Vec<TriggerEvent>,
    /// Utterances.
    pub utterances: Vec<Utterance>,
    /// The session's end message, once sent.
    pub end: Option<SessionEnd>,
}

macro_rules! wire {
    ($($ty:ident = $kind:literal),* $(,)?) => {
        $(impl WireMessage for $ty {
            const KIND: u16 = $kind;
            const NAME: &'static str = stringify!($ty);
        })*
        /// Every message kind: `(kind, name)`, for diagnostics and the fuzz target.
        pub const KINDS: &[(u16, &str)] = &[$(($kind, stringify!($ty))),*];

        /// Any wire message, decoded by its kind.
        #[derive(Debug, Clone, PartialEq)]
        #[allow(missing_docs)]
        pub enum AnyMessage { $($ty($ty)),* }

        impl AnyMessage {
            /// Decodes any message, dispatching on the envelope's kind.
            pub fn decode(bytes: &[u8]) -> Result<AnyMessage, crate::codec::CodecError> {
                let (kind, _) = crate::codec::peek_kind(bytes)?;
                match kind {
                    $($kind => crate::codec::decode::<$ty>(bytes).map(AnyMessage::$ty),)*
                    other => Err(crate::codec::CodecError::UnknownKind { kind: other }),
                }
            }
        }
    };
}

wire! {
    ToolPose = 1,
    TriggerEvent = 2,
    Utterance = 3,
    StaticFrame = 4,
    SessionBegin = 5,
    SessionEnd = 6,
    Feedback = 7,
    ProblemMessage = 8,
    TemplateMessage = 9,
    WorkcellDescription = 10,
    DetectedFrames = 11,
    Job = 12,
    JobStatus = 13,
    PlanMessage = 14,
    ArmTrajectory = 15,
    JointState = 16,
    ExecutionStatus = 17,
    SessionLog = 18,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::{decode, encode};
    use proptest::prelude::*;
    use proptest::test_runner::{Config, RngSeed};

    fn config() -> Config {
        Config {
            cases: 64,
            rng_seed: RngSeed::Fixed(0xD0E7),
            failure_persistence: None,
            ..Config::default()
        }
    }

    /// encode → decode → encode gives the same bytes (byte equality also covers NaN).
    fn round_trip<T: WireMessage + std::fmt::Debug>(msg: &T) -> Result<(), TestCaseError> {
        let bytes = encode(msg).map_err(|e| TestCaseError::fail(e.to_string()))?;
        let back: T =
            decode(&bytes).map_err(|e| TestCaseError::fail(format!("{}: {e}", T::NAME)))?;
        let again = encode(&back).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert_eq!(&bytes, &again, "{} does not round-trip", T::NAME);
        // AnyMessage dispatches on the kind and gets the same value.
        let any = AnyMessage::decode(&bytes).map_err(|e| TestCaseError::fail(e.to_string()))?;
        let shown = format!("{any:?}");
        prop_assert_eq!(shown.split('(').next(), Some(T::NAME));
        Ok(())
    }

    macro_rules! round_trips {
        ($($name:ident: $ty:ty),* $(,)?) => {
            proptest! {
                #![proptest_config(config())]
                $(#[test] fn $name(msg in any::<$ty>()) { round_trip(&msg)?; })*
            }
        };
    }

    round_trips! {
        tool_pose: ToolPose,
        trigger_event: TriggerEvent,
        utterance: Utterance,
        static_frame: StaticFrame,
        session_begin: SessionBegin,
        session_end: SessionEnd,
        feedback: Feedback,
        problem_message: ProblemMessage,
        template_message: TemplateMessage,
        workcell_description: WorkcellDescription,
        detected_frames: DetectedFrames,
        job: Job,
        job_status: JobStatus,
        plan_message: PlanMessage,
        arm_trajectory: ArmTrajectory,
        joint_state: JointState,
        execution_status: ExecutionStatus,
        session_log: SessionLog,
    }

    proptest! {
        #![proptest_config(Config { cases: 2048, ..config() })]
        /// Decoding arbitrary bytes never panics (the fuzz target's body, run on stable).
        #[test]
        fn decoding_garbage_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..256)) {
            let _ = AnyMessage::decode(&bytes);
            let mut framed = b"DU\x01".to_vec();
            framed.extend_from_slice(&bytes);
            let _ = AnyMessage::decode(&framed);
        }
    }

    #[test]
    fn kinds_are_unique() {
        let mut kinds: Vec<u16> = KINDS.iter().map(|(k, _)| *k).collect();
        kinds.sort_unstable();
        kinds.dedup();
        assert_eq!(kinds.len(), KINDS.len());
    }

    #[test]
    fn envelope_errors_name_what_they_found() {
        let msg = JobStatus {
            id: "j1".into(),
            state: JobState::Solving,
            makespan: Some(30.0),
            lower_bound: None,
            message: String::new(),
        };
        let mut bytes = encode(&msg).unwrap();
        assert_eq!(
            decode::<Job>(&bytes).unwrap_err().to_string(),
            "expected a Job message (kind 12), got kind 13"
        );
        bytes[2] = 9;
        assert_eq!(
            decode::<JobStatus>(&bytes).unwrap_err().to_string(),
            "unknown envelope version 9 (this build reads versions 1 to 2)"
        );
        bytes[2] = 1;
        bytes[3] = 0xEE;
        assert_eq!(
            AnyMessage::decode(&bytes).unwrap_err().to_string(),
            "unknown message kind 238"
        );
        assert!(matches!(
            decode::<JobStatus>(&bytes[..3]),
            Err(crate::CodecError::Truncated { len: 3 })
        ));
        let mut long = encode(&msg).unwrap();
        long.push(0);
        assert!(
            decode::<JobStatus>(&long)
                .unwrap_err()
                .to_string()
                .contains("1 trailing bytes")
        );
    }
}
