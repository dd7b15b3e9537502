//! `duet edge replay|live`: the bench agent.

use std::path::PathBuf;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use anyhow::Context;
use clap::{Args, Subcommand};
use duet_edge::agent::{LiveOptions, ReplayOptions, format_feedback, live, replay};
use duet_net::NetArgs;

use super::{CliError, CliResult};

#[derive(Debug, Subcommand)]
pub enum EdgeCommand {
    /// Publish a recording (JSONL or MCAP) over Zenoh exactly as a live bench would, in real
    /// time or faster, and show the planner's feedback for each utterance.
    Replay(ReplayArgs),
    /// A live bench: utterances typed on stdin (`/press`, `/release`, `/status`, `/end`),
    /// tool poses from the tracker on the bench's pose keys.
    Live(LiveArgs),
}

#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// The recording.
    recording: PathBuf,
    /// Playback speed (1 = real time, 10 = ten times faster).
    #[arg(long, default_value_t = 1.0)]
    speed: f64,
    /// Session id (default: `<bench>-<unix seconds>`).
    #[arg(long)]
    session: Option<String>,
    /// Seconds to wait for a planner before the first message (0: do not wait).
    #[arg(long, default_value_t = 10.0)]
    wait: f64,
    #[command(flatten)]
    net: NetArgs,
}

#[derive(Debug, Args)]
pub struct LiveArgs {
    /// Bench name.
    #[arg(long, default_value = "bench-a")]
    bench: String,
    /// Session id (default: `<bench>-<unix seconds>`).
    #[arg(long)]
    session: Option<String>,
    /// Tracked device whose trigger `/press` and `/release` operate.
    #[arg(long, default_value = "tool")]
    device: String,
    /// Reference frame of the tracker's poses.
    #[arg(long, default_value = "bench")]
    reference_frame: String,
    #[command(flatten)]
    net: NetArgs,
}

fn session_id(bench: &str, given: Option<String>) -> String {
    given.unwrap_or_else(|| {
        let secs = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map(|d| d.as_secs())
            .unwrap_or(0);
        format!("{bench}-{secs}")
    })
}

fn runtime() -> Result<tokio::runtime::Runtime, CliError> {
    tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("starting the async runtime")
        .map_err(CliError::from)
}

pub fn run(cmd: EdgeCommand) -> CliResult {
    match cmd {
        EdgeCommand::Replay(args) => run_replay(args),
        EdgeCommand::Live(args) => run_live(args),
    }
}

fn run_replay(args: ReplayArgs) -> CliResult {
    if let Some(text) = args.net.default_config_to_show() {
        print!("{text}");
        return Ok(());
    }
    let net = args.net.resolve().map_err(CliError::input)?;
    let recording = duet_edge::read_recording(&args.recording).map_err(CliError::input)?;
    let bench = recording
        .header
        .as_ref()
        .map(|h| h.bench.clone())
        .unwrap_or_default();
    let mut opts = ReplayOptions::new(session_id(&bench, args.session));
    opts.speed = args.speed;
    opts.match_timeout = (args.wait > 0.0).then(|| Duration::from_secs_f64(args.wait));
    runtime()?.block_on(async move {
        let session = duet_net::open(&net).await.map_err(anyhow::Error::new)?;
        println!(
            "replaying {} ({:.1} s) as bench `{bench}`, session `{}`, speed {}",
            args.recording.display(),
            recording.duration(),
            opts.session,
            opts.speed
        );
        let report = replay(&session, &recording, &opts, |f| print!("{}", format_feedback(f)))
            .await
            .map_err(|e| match e {
                duet_edge::agent::AgentError::BadSpeed { .. } => CliError::input(e),
                e => CliError::from(anyhow::Error::new(e)),
            })?;
        println!(
            "published {} poses, {} trigger events, {} frames, {} utterances in {:.2} s; feedback on {}/{}",
            report.poses,
            report.buttons,
            report.frames,
            report.utterances,
            report.wall_seconds,
            report.feedback.len(),
            report.utterances
        );
        let _ = session.close().await;
        Ok(())
    })
}

fn run_live(args: LiveArgs) -> CliResult {
    if let Some(text) = args.net.default_config_to_show() {
        print!("{text}");
        return Ok(());
    }
    let net = args.net.resolve().map_err(CliError::input)?;
    let mut opts = LiveOptions::new(args.bench.clone(), session_id(&args.bench, args.session));
    opts.device = args.device;
    opts.reference_frame = args.reference_frame;
    runtime()?.block_on(async move {
        let session = duet_net::open(&net).await.map_err(anyhow::Error::new)?;
        println!(
            "live bench `{}`, session `{}`: type utterances; /press /release /status /end",
            opts.bench, opts.session
        );
        let stdin = tokio::io::BufReader::new(tokio::io::stdin());
        let report = live(&session, &opts, stdin, |text| print!("{text}"))
            .await
            .map_err(anyhow::Error::new)?;
        println!(
            "session ended: {} utterances, {} trigger events, {} tracker poses seen",
            report.utterances, report.buttons, report.poses_seen
        );
        let _ = session.close().await;
        Ok(())
    })
}
