//! The demonstration recording (CONTRACTS §1): one [`Record`] per JSON line.
//!
//! Reading files (with errors naming file, line and field) is `duet-edge`'s job; these are
//! the record types themselves, shared with the planner.

use serde::{Deserialize, Serialize};

use crate::geometry::Pose;

/// Version of the recording format written by this crate.
pub const RECORDING_VERSION: u32 = 1;

/// One line of a recording.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
#[serde(tag = "type", rename_all = "lowercase")]
pub enum Record {
    /// The first line.
    Header(Header),
    /// A static frame seen at the bench.
    Frame(FrameRecord),
    /// A tracked tool pose (~60 Hz).
    Pose(PoseRecord),
    /// A trigger press or release.
    Button(ButtonRecord),
    /// One utterance from speech-to-text.
    Speech(SpeechRecord),
}

/// The recording's header line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct Header {
    /// Format version.
    pub version: u32,
    /// The bench it was recorded at.
    pub bench: String,
    /// Root frame of every pose in the recording.
    pub reference_frame: String,
}

/// A static frame: its pose in `parent`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct FrameRecord {
    /// Seconds since the recording started.
    pub t: f64,
    /// Frame name (`workpiece`, …).
    pub name: String,
    /// Parent frame name.
    pub parent: String,
    /// `parent_from_frame`.
    pub pose: Pose,
}

/// A pose of a tracked device.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct PoseRecord {
    /// Seconds since the recording started.
    pub t: f64,
    /// Tracked device (`tool`).
    pub device: String,
    /// Frame the pose is in.
    pub parent: String,
    /// `parent_from_device`.
    pub pose: Pose,
}

/// A trigger press or release.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct ButtonRecord {
    /// Seconds since the recording started.
    pub t: f64,
    /// Device whose trigger it is.
    pub device: String,
    /// True on press, false on release.
    pub pressed: bool,
}

/// One utterance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct SpeechRecord {
    /// Seconds since the recording started (start of the utterance).
    pub t: f64,
    /// The transcript.
    pub text: String,
    /// Word timings, when the recogniser gave them.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub words: Vec<Word>,
}

/// A word and its time span.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct Word {
    /// The word as recognised.
    pub w: String,
    /// Start (seconds since the recording started).
    pub t0: f64,
    /// End.
    pub t1: f64,
}

impl Record {
    /// The record's `type` as it appears in the file.
    pub fn type_name(&self) -> &'static str {
        match self {
            Record::Header(_) => "header",
            Record::Frame(_) => "frame",
            Record::Pose(_) => "pose",
            Record::Button(_) => "button",
            Record::Speech(_) => "speech",
        }
    }

    /// The record's time (`0` for the header).
    pub fn t(&self) -> f64 {
        match self {
            Record::Header(_) => 0.0,
            Record::Frame(r) => r.t,
            Record::Pose(r) => r.t,
            Record::Button(r) => r.t,
            Record::Speech(r) => r.t,
        }
    }
}

/// A whole recording in memory: the header and the records after it, in file order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Recording {
    /// The header line.
    pub header: Option<Header>,
    /// Every record after the header.
    pub records: Vec<Record>,
}

impl Recording {
    /// Duration: the time of the last record.
    pub fn duration(&self) -> f64 {
        self.records.iter().map(Record::t).fold(0.0, f64::max)
    }

    /// Utterances with words: the given word times, or the words spread evenly over the
    /// utterance when the recogniser gave none (`seconds_per_word` each).
    pub fn utterances(&self, seconds_per_word: f64) -> Vec<SpeechRecord> {
        self.records
            .iter()
            .filter_map(|r| match r {
                Record::Speech(s) => Some(s.with_word_times(seconds_per_word)),
                _ => None,
            })
            .collect()
    }
}

impl SpeechRecord {
    /// This utterance with word times filled in: kept when present, otherwise one word every
    /// `seconds_per_word` from `t`.
    pub fn with_word_times(&self, seconds_per_word: f64) -> SpeechRecord {
        if !self.words.is_empty() {
            return self.clone();
        }
        let words = self
            .text
            .split_whitespace()
            .enumerate()
            .map(|(i, w)| Word {
                w: w.to_string(),
                t0: self.t + i as f64 * seconds_per_word,
                t1: self.t + (i + 1) as f64 * seconds_per_word,
            })
            .collect();
        SpeechRecord {
            words,
            ..self.clone()
        }
    }
}
