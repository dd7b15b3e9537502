//! Parsing one record from JSON text, with errors that name the field.

use std::path::Path;

use duet_protocol::Pose;
use duet_protocol::recording::{
    ButtonRecord, FrameRecord, Header, PoseRecord, Record, SpeechRecord,
};
use serde::de::DeserializeOwned;

use super::RecordingError;

/// The record types of CONTRACTS §1.
pub const RECORD_TYPES: [&str; 5] = ["header", "frame", "pose", "button", "speech"];

fn typed<T: DeserializeOwned>(
    value: serde_json::Value,
    path: &Path,
    line: usize,
    kind: &str,
) -> Result<T, RecordingError> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let field = e.path().to_string();
        let inner = e.into_inner().to_string();
        // serde_json appends " at line 1 column N" for the value's position; drop it.
        let detail = match inner.find(" at line ") {
            Some(i) => inner[..i].to_string(),
            None => inner,
        };
        RecordingError::BadField {
            path: path.to_path_buf(),
            line,
            kind: kind.to_string(),
            field: if field == "." {
                "(record)".into()
            } else {
                field
            },
            detail,
        }
    })
}

fn bad(path: &Path, line: usize, kind: &str, field: &str, detail: String) -> RecordingError {
    RecordingError::BadField {
        path: path.to_path_buf(),
        line,
        kind: kind.to_string(),
        field: field.to_string(),
        detail,
    }
}

fn check_t(t: f64, path: &Path, line: usize, kind: &str) -> Result<(), RecordingError> {
    if !t.is_finite() || t < 0.0 {
        return Err(bad(path, line, kind, "t", format!("{t} is not a time ≥ 0")));
    }
    Ok(())
}

fn check_pose(pose: &Pose, path: &Path, line: usize, kind: &str) -> Result<(), RecordingError> {
    pose.validate()
        .map_err(|d| bad(path, line, kind, "pose", d))
}

/// Parses one line of a recording. `path` and `line` are only used in errors.
pub fn parse_record(text: &str, path: &Path, line: usize) -> Result<Record, RecordingError> {
    let value: serde_json::Value =
        serde_json::from_str(text).map_err(|e| RecordingError::BadJson {
            path: path.to_path_buf(),
            line,
            detail: e.to_string(),
        })?;
    let kind = match value.get("type") {
        Some(serde_json::Value::String(s)) => s.clone(),
        Some(other) => {
            return Err(RecordingError::BadType {
                path: path.to_path_buf(),
                line,
                detail: format!("field `type` must be a string, found {other}"),
            });
        }
        None => {
            return Err(RecordingError::BadType {
                path: path.to_path_buf(),
                line,
                detail: "missing field `type`".into(),
            });
        }
    };
    let record = match kind.as_str() {
        "header" => Record::Header(typed::<Header>(value, path, line, &kind)?),
        "frame" => {
            let r: FrameRecord = typed(value, path, line, &kind)?;
            check_t(r.t, path, line, &kind)?;
            check_pose(&r.pose, path, line, &kind)?;
            Record::Frame(r)
        }
        "pose" => {
            let r: PoseRecord = typed(value, path, line, &kind)?;
            check_t(r.t, path, line, &kind)?;
            check_pose(&r.pose, path, line, &kind)?;
            Record::Pose(r)
        }
        "button" => {
            let r: ButtonRecord = typed(value, path, line, &kind)?;
            check_t(r.t, path, line, &kind)?;
            Record::Button(r)
        }
        "speech" => {
            let r: SpeechRecord = typed(value, path, line, &kind)?;
            check_t(r.t, path, line, &kind)?;
            if r.text.trim().is_empty() {
                return Err(bad(path, line, &kind, "text", "empty utterance".into()));
            }
            for (i, w) in r.words.iter().enumerate() {
                if !(w.t0.is_finite() && w.t1.is_finite()) || w.t1 < w.t0 {
                    return Err(bad(
                        path,
                        line,
                        &kind,
                        &format!("words[{i}]"),
                        format!("word `{}` has times t0 = {}, t1 = {}", w.w, w.t0, w.t1),
                    ));
                }
            }
            Record::Speech(r)
        }
        other => {
            return Err(RecordingError::BadType {
                path: path.to_path_buf(),
                line,
                detail: format!(
                    "unknown record type `{other}` (expected one of {})",
                    RECORD_TYPES.join(", ")
                ),
            });
        }
    };
    Ok(record)
}
