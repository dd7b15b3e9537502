//! Key expressions, defined once. Every key Duet publishes on or queries is built by
//! [`Key`]'s `Display` and parsed back by [`Key::parse`] from the same table; nothing else in
//! the code formats a key.
//!
//! ```text
//! duet/bench/{bench}/session                     SessionBegin / SessionEnd
//! duet/bench/{bench}/pose/{device}               ToolPose
//! duet/bench/{bench}/button/{device}             TriggerEvent
//! duet/bench/{bench}/speech                      Utterance
//! duet/bench/{bench}/frame/{name}                StaticFrame
//! duet/bench/{bench}/feedback                    Feedback         (also served: what was given)
//! duet/bench/{bench}/log                         SessionLog       (queryable: recovery)
//! duet/problem/{id}                              ProblemMessage   (stored, queryable)
//! duet/template/{name}                           TemplateMessage  (stored, queryable)
//! duet/workcell/{cell}/description               WorkcellDescription (queryable)
//! duet/workcell/{cell}/frames                    DetectedFrames      (queryable)
//! duet/workcell/{cell}/alive                     liveliness token
//! duet/workcell/{cell}/arm/{arm}/trajectory      ArmTrajectory    (stored, queryable)
//! duet/workcell/{cell}/arm/{arm}/joint_state     JointState
//! duet/workcell/{cell}/status                    ExecutionStatus
//! duet/job/{id}/submit                           Job
//! duet/job/{id}/status                           JobStatus
//! duet/plan/{id}                                 PlanMessage      (stored, queryable)
//! duet/planner/{planner}/alive                   liveliness token of a planner instance
//! ```
//! Names are free text: characters outside `[A-Za-z0-9._-]` are percent-encoded in a chunk
//! (`glue a small bolt` → `glue%20a%20small%20bolt`), so a name can never inject `/`, `*`,
//! `$`, `?` or `#` into a key.

use std::fmt;

use thiserror::Error;

/// Root of every Duet key.
pub const ROOT: &str = "duet";

/// A key expression a Duet message lives at.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
#[allow(missing_docs)]
pub enum Key {
    BenchSession { bench: String },
    BenchPose { bench: String, device: String },
    BenchButton { bench: String, device: String },
    BenchSpeech { bench: String },
    BenchFrame { bench: String, name: String },
    BenchFeedback { bench: String },
    BenchLog { bench: String },
    Problem { id: String },
    Template { name: String },
    WorkcellDescription { cell: String },
    WorkcellFrames { cell: String },
    WorkcellAlive { cell: String },
    ArmTrajectory { cell: String, arm: String },
    ArmJointState { cell: String, arm: String },
    WorkcellStatus { cell: String },
    JobSubmit { id: String },
    JobStatus { id: String },
    Plan { id: String },
    PlannerAlive { planner: String },
}

/// A key that does not parse as any Duet key.
#[derive(Debug, Error, PartialEq, Eq)]
#[non_exhaustive]
pub enum KeyError {
    /// Does not match any pattern of the table.
    #[error("key `{key}` is not a Duet key expression")]
    Unknown {
        /// The key.
        key: String,
    },
    /// A chunk with a bad percent-escape.
    #[error("key `{key}`: chunk `{chunk}` has a malformed percent-escape")]
    BadEscape {
        /// The key.
        key: String,
        /// The chunk.
        chunk: String,
    },
}

/// Percent-encodes a name into one key chunk.
pub fn encode_chunk(name: &str) -> String {
    let mut out = String::with_capacity(name.len());
    for b in name.bytes() {
        if b.is_ascii_alphanumeric() || matches!(b, b'.' | b'_' | b'-') {
            out.push(b as char);
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    if out.is_empty() {
        // An empty chunk is not a valid key expression; a bare `%` never comes out of the
        // escaping above (every `%` is followed by two hex digits).
        out.push('%');
    }
    out
}

/// Decodes a chunk written by [`encode_chunk`].
pub fn decode_chunk(chunk: &str) -> Option<String> {
    if chunk == "%" {
        return Some(String::new());
    }
    let bytes = chunk.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = chunk.get(i + 1..i + 3)?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

impl fmt::Display for Key {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let e = encode_chunk;
        match self {
            Key::BenchSession { bench } => write!(f, "{ROOT}/bench/{}/session", e(bench)),
            Key::BenchPose { bench, device } => {
                write!(f, "{ROOT}/bench/{}/pose/{}", e(bench), e(device))
            }
            Key::BenchButton { bench, device } => {
                write!(f, "{ROOT}/bench/{}/button/{}", e(bench), e(device))
            }
            Key::BenchSpeech { bench } => write!(f, "{ROOT}/bench/{}/speech", e(bench)),
            Key::BenchFrame { bench, name } => {
                write!(f, "{ROOT}/bench/{}/frame/{}", e(bench), e(name))
            }
            Key::BenchFeedback { bench } => write!(f, "{ROOT}/bench/{}/feedback", e(bench)),
            Key::BenchLog { bench } => write!(f, "{ROOT}/bench/{}/log", e(bench)),
            Key::Problem { id } => write!(f, "{ROOT}/problem/{}", e(id)),
            Key::Template { name } => write!(f, "{ROOT}/template/{}", e(name)),
            Key::WorkcellDescription { cell } => {
                write!(f, "{ROOT}/workcell/{}/description", e(cell))
            }
            Key::WorkcellFrames { cell } => write!(f, "{ROOT}/workcell/{}/frames", e(cell)),
            Key::WorkcellAlive { cell } => write!(f, "{ROOT}/workcell/{}/alive", e(cell)),
            Key::ArmTrajectory { cell, arm } => {
                write!(f, "{ROOT}/workcell/{}/arm/{}/trajectory", e(cell), e(arm))
            }
            Key::ArmJointState { cell, arm } => {
                write!(f, "{ROOT}/workcell/{}/arm/{}/joint_state", e(cell), e(arm))
            }
            Key::WorkcellStatus { cell } => write!(f, "{ROOT}/workcell/{}/status", e(cell)),
            Key::JobSubmit { id } => write!(f, "{ROOT}/job/{}/submit", e(id)),
            Key::JobStatus { id } => write!(f, "{ROOT}/job/{}/status", e(id)),
            Key::Plan { id } => write!(f, "{ROOT}/plan/{}", e(id)),
            Key::PlannerAlive { planner } => write!(f, "{ROOT}/planner/{}/alive", e(planner)),
        }
    }
}

impl Key {
    /// Parses a key produced by `Display` back into its variant.
    pub fn parse(key: &str) -> Result<Key, KeyError> {
        let unknown = || KeyError::Unknown {
            key: key.to_string(),
        };
        let chunks: Vec<&str> = key.split('/').collect();
        if chunks.first() != Some(&ROOT) {
            return Err(unknown());
        }
        let mut names = Vec::new();
        let d = |c: &str, names: &mut Vec<String>| -> Result<(), KeyError> {
            names.push(decode_chunk(c).ok_or_else(|| KeyError::BadEscape {
                key: key.to_string(),
                chunk: c.to_string(),
            })?);
            Ok(())
        };
        let parsed = match chunks[1..] {
            ["bench", b, "session"] => {
                d(b, &mut names)?;
                Key::BenchSession {
                    bench: names.remove(0),
                }
            }
            ["bench", b, "pose", dev] => {
                d(b, &mut names)?;
                d(dev, &mut names)?;
                Key::BenchPose {
                    bench: names.remove(0),
                    device: names.remove(0),
                }
            }
            ["bench", b, "button", dev] => {
                d(b, &mut names)?;
                d(dev, &mut names)?;
                Key::BenchButton {
                    bench: names.remove(0),
                    device: names.remove(0),
                }
            }
            ["bench", b, "speech"] => {
                d(b, &mut names)?;
                Key::BenchSpeech {
                    bench: names.remove(0),
                }
            }
            ["bench", b, "frame", n] => {
                d(b, &mut names)?;
                d(n, &mut names)?;
                Key::BenchFrame {
                    bench: names.remove(0),
                    name: names.remove(0),
                }
            }
            ["bench", b, "feedback"] => {
                d(b, &mut names)?;
                Key::BenchFeedback {
                    bench: names.remove(0),
                }
            }
            ["bench", b, "log"] => {
                d(b, &mut names)?;
                Key::BenchLog {
                    bench: names.remove(0),
                }
            }
            ["problem", id] => {
                d(id, &mut names)?;
                Key::Problem {
                    id: names.remove(0),
                }
            }
            ["template", n] => {
                d(n, &mut names)?;
                Key::Template {
                    name: names.remove(0),
                }
            }
            ["workcell", c, "description"] => {
                d(c, &mut names)?;
                Key::WorkcellDescription {
                    cell: names.remove(0),
                }
            }
            ["workcell", c, "frames"] => {
                d(c, &mut names)?;
                Key::WorkcellFrames {
                    cell: names.remove(0),
                }
            }
            ["workcell", c, "alive"] => {
                d(c, &mut names)?;
                Key::WorkcellAlive {
                    cell: names.remove(0),
                }
            }
            ["workcell", c, "arm", a, "trajectory"] => {
                d(c, &mut names)?;
                d(a, &mut names)?;
                Key::ArmTrajectory {
                    cell: names.remove(0),
                    arm: names.remove(0),
                }
            }
            ["workcell", c, "arm", a, "joint_state"] => {
                d(c, &mut names)?;
                d(a, &mut names)?;
                Key::ArmJointState {
                    cell: names.remove(0),
                    arm: names.remove(0),
                }
            }
            ["workcell", c, "status"] => {
                d(c, &mut names)?;
                Key::WorkcellStatus {
                    cell: names.remove(0),
                }
            }
            ["job", id, "submit"] => {
                d(id, &mut names)?;
                Key::JobSubmit {
                    id: names.remove(0),
                }
            }
            ["job", id, "status"] => {
                d(id, &mut names)?;
                Key::JobStatus {
                    id: names.remove(0),
                }
            }
            ["plan", id] => {
                d(id, &mut names)?;
                Key::Plan {
                    id: names.remove(0),
                }
            }
            ["planner", p, "alive"] => {
                d(p, &mut names)?;
                Key::PlannerAlive {
                    planner: names.remove(0),
                }
            }
            _ => return Err(unknown()),
        };
        Ok(parsed)
    }
}

/// Wildcard subscriptions, built from the same table.
pub mod patterns {
    use super::{ROOT, encode_chunk};

    /// Everything one bench publishes.
    pub fn bench(bench: &str) -> String {
        format!("{ROOT}/bench/{}/**", encode_chunk(bench))
    }
    /// Everything every bench publishes (the planner follows all benches).
    pub fn all_benches() -> String {
        format!("{ROOT}/bench/*/**")
    }
    /// Every bench's feedback (the planner serves what it answered here).
    pub fn all_feedback() -> String {
        format!("{ROOT}/bench/*/feedback")
    }
    /// Every template of the fleet library.
    pub fn all_templates() -> String {
        format!("{ROOT}/template/*")
    }
    /// Every stored problem.
    pub fn all_problems() -> String {
        format!("{ROOT}/problem/*")
    }
    /// Every job submission.
    pub fn all_job_submissions() -> String {
        format!("{ROOT}/job/*/submit")
    }
    /// The trajectories of every arm of one workcell.
    pub fn workcell_trajectories(cell: &str) -> String {
        format!("{ROOT}/workcell/{}/arm/*/trajectory", encode_chunk(cell))
    }
    /// The liveliness tokens of every planner instance.
    pub fn all_planners_alive() -> String {
        format!("{ROOT}/planner/*/alive")
    }
    /// Every stored plan.
    pub fn all_plans() -> String {
        format!("{ROOT}/plan/*")
    }
    /// The trajectories of every arm of every workcell.
    pub fn all_trajectories() -> String {
        format!("{ROOT}/workcell/*/arm/*/trajectory")
    }
    /// Every job's status.
    pub fn all_job_statuses() -> String {
        format!("{ROOT}/job/*/status")
    }
    /// Joint states of every arm of one workcell.
    pub fn workcell_joint_states(cell: &str) -> String {
        format!("{ROOT}/workcell/{}/arm/*/joint_state", encode_chunk(cell))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use proptest::test_runner::{Config, RngSeed};

    proptest! {
        #![proptest_config(Config { cases: 512, rng_seed: RngSeed::Fixed(42), failure_persistence: None, ..Config::default() })]
        #[test]
        fn every_key_parses_back(key in any::<Key>()) {
            let text = key.to_string();
            prop_assert!(!text.contains("//") && !text.contains('*') && !text.contains('$')
                && !text.contains('?') && !text.contains('#') && !text.contains(' '), "{}", text);
            prop_assert_eq!(Key::parse(&text), Ok(key));
        }

        #[test]
        fn chunks_round_trip(name in ".*") {
            prop_assert_eq!(decode_chunk(&encode_chunk(&name)), Some(name));
        }
    }

    #[test]
    fn template_names_are_escaped() {
        let k = Key::Template {
            name: "glue a small bolt".into(),
        };
        assert_eq!(k.to_string(), "duet/template/glue%20a%20small%20bolt");
        assert_eq!(
            Key::BenchLog {
                bench: "bench a".into()
            }
            .to_string(),
            "duet/bench/bench%20a/log"
        );
        assert!(matches!(
            Key::parse("duet/nothing/here"),
            Err(KeyError::Unknown { .. })
        ));
        assert!(matches!(
            Key::parse("duet/template/%zz"),
            Err(KeyError::BadEscape { .. })
        ));
    }
}
