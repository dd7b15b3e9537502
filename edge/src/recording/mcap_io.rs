//! MCAP recordings: the same content as the JSONL form, one channel per record type
//! (topic `/header`, `/frame`, `/pose`, `/button`, `/speech`), JSON message encoding, each
//! message's data being exactly the record's JSON line. Log times are the records' `t` in
//! nanoseconds; messages are written in recording order, so reading back is lossless.

use std::collections::BTreeMap;
use std::path::Path;

use duet_protocol::{Record, Recording};

use super::parse::{RECORD_TYPES, parse_record};
use super::{RecordingError, Validator, io_error, jsonl::record_to_json, write_atomically};

fn mcap_err(path: &Path, e: impl std::fmt::Display) -> RecordingError {
    RecordingError::Mcap {
        path: path.to_path_buf(),
        detail: e.to_string(),
    }
}

/// Encodes a recording as MCAP bytes.
pub fn mcap_bytes(recording: &Recording) -> Result<Vec<u8>, mcap::McapError> {
    let mut cursor = std::io::Cursor::new(Vec::new());
    {
        let opts = mcap::WriteOptions::new()
            .compression(None)
            .profile("duet")
            .library(concat!("duet-edge ", env!("CARGO_PKG_VERSION")));
        let mut w = opts.create(&mut cursor)?;
        let mut channels = BTreeMap::new();
        for kind in RECORD_TYPES {
            let schema = w.add_schema(
                &format!("duet.{kind}"),
                "jsonschema",
                b"{\"type\":\"object\"}",
            )?;
            let id = w.add_channel(schema, &format!("/{kind}"), "json", &BTreeMap::new())?;
            channels.insert(kind, id);
        }
        let header = recording.header.clone().map(Record::Header);
        for (seq, r) in header.iter().chain(recording.records.iter()).enumerate() {
            let time = (r.t() * 1e9).round() as u64;
            let channel_id = channels.get(r.type_name()).copied().unwrap_or_default();
            w.write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id,
                    sequence: seq as u32,
                    log_time: time,
                    publish_time: time,
                },
                record_to_json(r).as_bytes(),
            )?;
        }
        w.finish()?;
    }
    Ok(cursor.into_inner())
}

/// Writes a recording as an MCAP file, atomically.
pub fn write_mcap(recording: &Recording, path: impl AsRef<Path>) -> Result<(), RecordingError> {
    let path = path.as_ref();
    let bytes = mcap_bytes(recording).map_err(|e| mcap_err(path, e))?;
    write_atomically(path, |mut f| std::io::Write::write_all(&mut f, &bytes))
}

/// Reads an MCAP recording from bytes (`path` is only used in errors). Errors give the
/// message's 1-based index in place of a line number.
pub fn parse_mcap(bytes: &[u8], path: &Path) -> Result<Recording, RecordingError> {
    let mut v = Validator::new(path);
    let stream = mcap::MessageStream::new(bytes).map_err(|e| mcap_err(path, e))?;
    for (i, msg) in stream.enumerate() {
        let msg = msg.map_err(|e| mcap_err(path, e))?;
        let n = i + 1;
        if msg.channel.message_encoding != "json" {
            return Err(mcap_err(
                path,
                format!(
                    "message {n} on `{}` has encoding `{}`, expected json",
                    msg.channel.topic, msg.channel.message_encoding
                ),
            ));
        }
        let text = std::str::from_utf8(&msg.data)
            .map_err(|e| mcap_err(path, format!("message {n} is not UTF-8: {e}")))?;
        let record = parse_record(text, path, n)?;
        let expected_topic = format!("/{}", record.type_name());
        if msg.channel.topic != expected_topic {
            return Err(mcap_err(
                path,
                format!(
                    "message {n}: a {} record on channel `{}`",
                    record.type_name(),
                    msg.channel.topic
                ),
            ));
        }
        v.push(record, n)?;
    }
    v.finish()
}

/// Reads an MCAP recording file.
pub fn read_mcap(path: impl AsRef<Path>) -> Result<Recording, RecordingError> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|e| io_error(path, e))?;
    parse_mcap(&bytes, path)
}
