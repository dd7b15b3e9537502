//! JSON Lines recordings (CONTRACTS §1).

use std::io::{BufRead, Write};
use std::path::Path;

use duet_protocol::{Record, Recording};

use super::{RecordingError, Validator, io_error, parse::parse_record, write_atomically};

/// Reads a JSONL recording from text (`path` is only used in errors).
pub fn parse_jsonl(text: &str, path: &Path) -> Result<Recording, RecordingError> {
    let mut v = Validator::new(path);
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let record = parse_record(line, path, i + 1)?;
        v.push(record, i + 1)?;
    }
    v.finish()
}

/// Reads a JSONL recording from a file.
pub fn read_jsonl(path: impl AsRef<Path>) -> Result<Recording, RecordingError> {
    let path = path.as_ref();
    let file = std::fs::File::open(path).map_err(|e| io_error(path, e))?;
    let mut v = Validator::new(path);
    for (i, line) in std::io::BufReader::new(file).lines().enumerate() {
        let line = line.map_err(|e| io_error(path, e))?;
        if line.trim().is_empty() {
            continue;
        }
        let record = parse_record(&line, path, i + 1)?;
        v.push(record, i + 1)?;
    }
    v.finish()
}

/// One record as a JSON line (no newline).
pub fn record_to_json(record: &Record) -> String {
    // Serialising these plain data types cannot fail (no maps with non-string keys).
    serde_json::to_string(record).unwrap_or_default()
}

/// Writes a recording as JSONL to any writer: the header first, then every record.
pub fn write_jsonl_to(recording: &Recording, mut out: impl Write) -> std::io::Result<()> {
    if let Some(h) = &recording.header {
        writeln!(out, "{}", record_to_json(&Record::Header(h.clone())))?;
    }
    for r in &recording.records {
        writeln!(out, "{}", record_to_json(r))?;
    }
    out.flush()
}

/// Writes a recording as a JSONL file, atomically (a temporary file renamed into place).
pub fn write_jsonl(recording: &Recording, path: impl AsRef<Path>) -> Result<(), RecordingError> {
    let path = path.as_ref();
    write_atomically(path, |f| write_jsonl_to(recording, f))
}
