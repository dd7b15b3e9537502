//! `duet compile`, `duet check` and `duet showcase`: the teaching language on files.
//!
//! Bad input (an unreadable recording, an utterance that does not compile, an invalid
//! problem file) exits with code 2, the error on stderr and nothing written.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::Context as _;
use clap::{Args, ValueEnum};
use duet_planner::language::{Language, SessionOptions, compile_with, ovc_text, showcases};

use super::{CliError, CliResult};

/// Output format of `duet compile`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// The problem JSON of CONTRACTS §2.
    Json,
    /// The editable `.ovc` text form.
    Ovc,
}

/// `duet compile REC`.
#[derive(Debug, Args)]
pub struct CompileArgs {
    /// A `.jsonl` or `.mcap` demonstration recording.
    pub recording: PathBuf,
    /// Output format.
    #[arg(long, value_enum, default_value = "json")]
    pub format: Format,
    /// Write here (atomically) instead of standard output.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// A directory with `lexicon.toml` and `grammar.cfg` to use instead of the built-in ones.
    #[arg(long)]
    pub lexicon: Option<PathBuf>,
}

/// `duet check FILE`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// A problem as `.ovc` text or JSON.
    pub file: PathBuf,
}

/// `duet showcase N`.
#[derive(Debug, Args)]
pub struct ShowcaseArgs {
    /// Which of the paper's showcases (1–4).
    #[arg(value_parser = clap::value_parser!(u32).range(1..=4))]
    pub number: u32,
    /// The recording to write (`.jsonl` or `.mcap`).
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `duet compile`.
pub fn compile(args: CompileArgs) -> CliResult {
    let lang = match &args.lexicon {
        Some(dir) => Language::load(dir).map_err(CliError::input)?,
        None => Language::builtin(),
    };
    let rec = duet_edge::read_recording(&args.recording).map_err(CliError::input)?;
    let session = compile_with(&rec, Arc::new(lang), SessionOptions::default()).map_err(|e| {
        CliError::input(anyhow::Error::new(e).context(args.recording.display().to_string()))
    })?;
    let problem = session.problem();
    let text = match args.format {
        Format::Json => {
            serde_json::to_string_pretty(&problem).context("serialising the problem")? + "\n"
        }
        Format::Ovc => ovc_text::to_text(&problem),
    };
    match &args.out {
        Some(path) => write_atomically(path, text.as_bytes())?,
        None => std::io::stdout()
            .write_all(text.as_bytes())
            .context("writing standard output")?,
    }
    Ok(())
}

/// Runs `duet check`.
pub fn check(args: CheckArgs) -> CliResult {
    let file = args.file.display().to_string();
    let text = std::fs::read_to_string(&args.file)
        .with_context(|| format!("reading {file}"))
        .map_err(CliError::input)?;
    let p = ovc_text::read_checked(&text, &file).map_err(CliError::input)?;
    println!(
        "{file}: ok ({} OVCs, {} constraints, {} locations, {} storages, {} templates)",
        p.ovcs.len(),
        p.constraints.len(),
        p.locations.len(),
        p.storages.len(),
        p.templates.len()
    );
    Ok(())
}

/// Runs `duet showcase`.
pub fn showcase(args: ShowcaseArgs) -> CliResult {
    duet_edge::recording::Format::of(&args.out).map_err(CliError::input)?;
    let rec = showcases::showcase(args.number);
    duet_edge::write_recording(&rec, &args.out)
        .map_err(|e| CliError::from(anyhow::Error::new(e)))?;
    println!(
        "showcase {} → {} ({:.1} s, {} records)",
        args.number,
        args.out.display(),
        rec.duration(),
        rec.records.len() + 1
    );
    Ok(())
}

/// Writes `path` through a temporary sibling renamed into place, so a failed write leaves
/// no partial file. Only a new path or a regular file is replaced that way: a device, a pipe
/// or a symlink (`--out /dev/null`) is written through, as renaming onto it would replace
/// it (as root, /dev/null itself).
pub(super) fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), CliError> {
    if std::fs::symlink_metadata(path).is_ok_and(|m| !m.file_type().is_file()) {
        return std::fs::write(path, bytes).map_err(|e| {
            CliError::from(anyhow::Error::new(e).context(format!("writing {}", path.display())))
        });
    }
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let result = std::fs::write(&tmp, bytes).and_then(|()| std::fs::rename(&tmp, path));
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(CliError::from(
            anyhow::Error::new(e).context(format!("writing {}", path.display())),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `--out /dev/null` as root once replaced /dev/null with a regular file (the temporary
    /// file was renamed onto it), and every later reader of /dev/null read what had been
    /// written there. Only a regular file (or a new path) is replaced; anything else, here a
    /// symlink, is written through.
    #[test]
    fn only_a_regular_file_is_replaced_by_the_atomic_write() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("target.json");
        std::fs::write(&target, "old").unwrap();
        let link = dir.path().join("link.json");
        std::os::unix::fs::symlink(&target, &link).unwrap();
        write_atomically(&link, b"new").unwrap();
        assert!(
            std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink(),
            "the symlink was replaced"
        );
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "new");
        let plain = dir.path().join("plain.json");
        write_atomically(&plain, b"one").unwrap();
        write_atomically(&plain, b"two").unwrap();
        assert_eq!(std::fs::read_to_string(&plain).unwrap(), "two");
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            3,
            "no temporary left"
        );
    }

    #[test]
    fn committed_showcases_regenerate_byte_for_byte() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings");
        for n in 1..=4 {
            let path = root.join(format!("showcase{n}.jsonl"));
            let committed =
                std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            let mut fresh = Vec::new();
            duet_edge::recording::write_jsonl_to(&showcases::showcase(n), &mut fresh).unwrap();
            assert!(
                committed == fresh,
                "{} differs from `duet showcase {n}`",
                path.display()
            );
            // and it reads back to the same recording
            let back = duet_edge::read_jsonl(&path).unwrap();
            assert_eq!(back, showcases::showcase(n));
        }
    }

    #[test]
    fn a_bad_utterance_exits_2_and_writes_nothing() {
        let dir = std::env::temp_dir().join(format!("duet-compile-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let rec = dir.join("bad.jsonl");
        std::fs::write(
            &rec,
            "{\"type\":\"header\",\"version\":1,\"bench\":\"b\",\"reference_frame\":\"bench\"}\n\
             {\"type\":\"speech\",\"t\":1.0,\"text\":\"weld a seam here\"}\n",
        )
        .unwrap();
        let out = dir.join("out.json");
        let err = compile(CompileArgs {
            recording: rec,
            format: Format::Json,
            out: Some(out.clone()),
            lexicon: None,
        })
        .unwrap_err();
        assert_eq!(err.code, 2);
        assert!(
            format!("{:#}", err.error).contains("unknown word \"weld\""),
            "{:#}",
            err.error
        );
        assert!(!out.exists());
        let bad = dir.join("bad.ovc");
        std::fs::write(
            &bad,
            "version 1\novc o1 arms any\n  action glue point locations loc_9\n",
        )
        .unwrap();
        let err = check(CheckArgs { file: bad }).unwrap_err();
        assert_eq!(err.code, 2);
        assert!(
            format!("{:#}", err.error).contains("bad.ovc:2:1"),
            "{:#}",
            err.error
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
