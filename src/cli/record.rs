//! `duet record inspect|convert`.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;

use clap::Subcommand;
use duet_protocol::{Record, Recording};

use super::{CliError, CliResult};

#[derive(Debug, Subcommand)]
pub enum RecordCommand {
    /// Print duration, counts by type, frames, utterances and trigger presses.
    Inspect {
        /// A `.jsonl` or `.mcap` recording.
        file: PathBuf,
    },
    /// Convert between JSONL and MCAP (by the files' extensions).
    Convert {
        /// Input recording.
        input: PathBuf,
        /// Output recording (written atomically).
        output: PathBuf,
    },
}

pub fn run(cmd: RecordCommand) -> CliResult {
    match cmd {
        RecordCommand::Inspect { file } => {
            let rec = duet_edge::read_recording(&file).map_err(CliError::input)?;
            print!("{}", inspect(&rec));
            Ok(())
        }
        RecordCommand::Convert { input, output } => {
            duet_edge::recording::Format::of(&output).map_err(CliError::input)?;
            let rec = duet_edge::read_recording(&input).map_err(CliError::input)?;
            duet_edge::write_recording(&rec, &output)
                .map_err(|e| CliError::from(anyhow::Error::new(e)))?;
            println!(
                "{} → {}: {} records",
                input.display(),
                output.display(),
                rec.records.len() + 1
            );
            Ok(())
        }
    }
}

/// The human-readable summary of a recording.
pub fn inspect(rec: &Recording) -> String {
    let mut out = String::new();
    if let Some(h) = &rec.header {
        let _ = writeln!(
            out,
            "bench: {} (reference frame `{}`, format version {})",
            h.bench, h.reference_frame, h.version
        );
    }
    let _ = writeln!(out, "duration: {:.3} s", rec.duration());
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    for r in &rec.records {
        *counts.entry(r.type_name()).or_default() += 1;
    }
    let poses = counts.get("pose").copied().unwrap_or(0);
    let rate = if rec.duration() > 0.0 {
        poses as f64 / rec.duration()
    } else {
        0.0
    };
    let _ = writeln!(out, "pose: {poses} samples ({rate:.1} Hz)");
    let presses = rec
        .records
        .iter()
        .filter(|r| matches!(r, Record::Button(b) if b.pressed))
        .count();
    let _ = writeln!(
        out,
        "button: {} events ({presses} presses)",
        counts.get("button").copied().unwrap_or(0)
    );
    let _ = writeln!(
        out,
        "speech: {} utterances",
        counts.get("speech").copied().unwrap_or(0)
    );
    let _ = writeln!(
        out,
        "frame: {} frames",
        counts.get("frame").copied().unwrap_or(0)
    );
    let _ = writeln!(out, "frames:");
    for r in &rec.records {
        if let Record::Frame(f) = r {
            let _ = writeln!(
                out,
                "  {} in {}: p = [{:.3}, {:.3}, {:.3}], q = [{:.3}, {:.3}, {:.3}, {:.3}]",
                f.name,
                f.parent,
                f.pose.p[0],
                f.pose.p[1],
                f.pose.p[2],
                f.pose.q[0],
                f.pose.q[1],
                f.pose.q[2],
                f.pose.q[3]
            );
        }
    }
    let _ = writeln!(out, "utterances:");
    for r in &rec.records {
        if let Record::Speech(s) = r {
            let end = s.words.last().map(|w| w.t1).unwrap_or(s.t);
            let _ = writeln!(out, "  [{:8.3} – {:8.3}] {}", s.t, end, s.text);
        }
    }
    let _ = writeln!(out, "trigger presses:");
    let mut pressed_at: BTreeMap<&str, f64> = BTreeMap::new();
    for r in &rec.records {
        if let Record::Button(b) = r {
            if b.pressed {
                pressed_at.insert(&b.device, b.t);
            } else if let Some(t0) = pressed_at.remove(b.device.as_str()) {
                let _ = writeln!(out, "  {:8.3} {} (held {:.2} s)", t0, b.device, b.t - t0);
            }
        }
    }
    for (device, t0) in pressed_at {
        let _ = writeln!(out, "  {t0:8.3} {device} (never released)");
    }
    out
}
