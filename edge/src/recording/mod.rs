//! Demonstration recordings: JSONL (CONTRACTS §1) and the same content as MCAP.
//!
//! Readers check everything before returning: JSON syntax, the `type`, every field (name and
//! type, via `serde_path_to_error`), finite times ≥ 0 that never go backwards, finite poses
//! with unit quaternions, a single header on the first line. Errors name file, line and field.
//! Writers write a temporary file and rename it, so a failed write leaves nothing behind.

mod error;
mod jsonl;
mod mcap_io;
mod parse;

use std::path::{Path, PathBuf};

use duet_protocol::{Record, Recording};

pub use error::RecordingError;
pub use jsonl::{parse_jsonl, read_jsonl, record_to_json, write_jsonl, write_jsonl_to};
pub use mcap_io::{mcap_bytes, parse_mcap, read_mcap, write_mcap};
pub use parse::{RECORD_TYPES, parse_record};

/// Recording file formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// JSON Lines (`.jsonl`).
    Jsonl,
    /// MCAP (`.mcap`).
    Mcap,
}

impl Format {
    /// The format a file's extension says.
    pub fn of(path: &Path) -> Result<Format, RecordingError> {
        match path.extension().and_then(|e| e.to_str()) {
            Some("jsonl") | Some("json") => Ok(Format::Jsonl),
            Some("mcap") => Ok(Format::Mcap),
            _ => Err(RecordingError::UnknownFormat {
                path: path.to_path_buf(),
            }),
        }
    }
}

/// Reads a recording in the format its extension says.
pub fn read_recording(path: impl AsRef<Path>) -> Result<Recording, RecordingError> {
    let path = path.as_ref();
    match Format::of(path)? {
        Format::Jsonl => read_jsonl(path),
        Format::Mcap => read_mcap(path),
    }
}

/// Writes a recording in the format its extension says.
pub fn write_recording(
    recording: &Recording,
    path: impl AsRef<Path>,
) -> Result<(), RecordingError> {
    let path = path.as_ref();
    match Format::of(path)? {
        Format::Jsonl => write_jsonl(recording, path),
        Format::Mcap => write_mcap(recording, path),
    }
}

pub(crate) fn io_error(path: &Path, source: std::io::Error) -> RecordingError {
    RecordingError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Writes `path` through a temporary sibling renamed into place. Only a new path or a
/// regular file is replaced that way: a device, a pipe or a symlink is written through, as
/// renaming onto it would replace it (as root, /dev/null itself).
pub(crate) fn write_atomically(
    path: &Path,
    body: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> Result<(), RecordingError> {
    if std::fs::symlink_metadata(path).is_ok_and(|m| !m.file_type().is_file()) {
        let direct = (|| {
            let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
            body(&mut w)?;
            w.into_inner().map_err(|e| e.into_error())?;
            Ok(())
        })();
        return direct.map_err(|e| io_error(path, e));
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp{}", std::process::id()));
    let result = (|| {
        let file = std::fs::File::create(&tmp)?;
        let mut w = std::io::BufWriter::new(file);
        body(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io_error(path, e)
    })
}

/// Checks the order of records as they are read.
pub(crate) struct Validator {
    path: PathBuf,
    recording: Recording,
    last_t: f64,
    count: usize,
}

impl Validator {
    pub(crate) fn new(path: &Path) -> Self {
        Validator {
            path: path.to_path_buf(),
            recording: Recording::default(),
            last_t: 0.0,
            count: 0,
        }
    }

    pub(crate) fn push(&mut self, record: Record, line: usize) -> Result<(), RecordingError> {
        self.count += 1;
        match record {
            Record::Header(h) => {
                if self.count != 1 {
                    return Err(RecordingError::Header {
                        path: self.path.clone(),
                        line,
                        detail: "a header may only be the first line".into(),
                    });
                }
                self.recording.header = Some(h);
            }
            other => {
                if self.count == 1 {
                    return Err(RecordingError::Header {
                        path: self.path.clone(),
                        line,
                        detail: format!(
                            "the first line must be the header, found a {} record",
                            other.type_name()
                        ),
                    });
                }
                let t = other.t();
                if t < self.last_t {
                    return Err(RecordingError::TimeBackwards {
                        path: self.path.clone(),
                        line,
                        t,
                        previous: self.last_t,
                    });
                }
                self.last_t = t;
                self.recording.records.push(other);
            }
        }
        Ok(())
    }

    pub(crate) fn finish(self) -> Result<Recording, RecordingError> {
        if self.recording.header.is_none() {
            return Err(RecordingError::Header {
                path: self.path,
                line: 1,
                detail: "empty recording: no header line".into(),
            });
        }
        Ok(self.recording)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Renaming the temporary onto a symlink (or, as root, onto /dev/null) would replace
    /// it: only a regular file or a new path is replaced, anything else is written through.
    #[test]
    fn a_symlink_is_written_through_not_replaced() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("target.jsonl");
        std::fs::write(&target, "old").unwrap();
        let link = dir.path().join("link.jsonl");
        std::os::unix::fs::symlink(&target, &link).unwrap();
        write_atomically(&link, |w| std::io::Write::write_all(w, b"new")).unwrap();
        let kind = std::fs::symlink_metadata(&link).unwrap().file_type();
        assert!(kind.is_symlink(), "the symlink was replaced");
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "new");
    }
}
