//! Subcommands of `duet`. Each module owns one job; `run` parses the arguments, sets up
//! tracing (`RUST_LOG`), dispatches, and maps errors to exit codes: 2 for bad input
//! (a file or argument that is wrong; the message says where), 1 for anything else.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod compile;
mod demo;
mod edge;
mod plan;
mod planner;
mod record;
pub mod workcell;
mod workcell_agent;

/// Teach a dual-arm robot by talking and pointing; plan and execute it anywhere in the fleet.
#[derive(Debug, Parser)]
#[command(name = "duet", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// The whole system in one process: teach showcase 4 at the bench, plan it for
    /// `cell-b`, execute on simulated arms, print what happened.
    Demo(demo::DemoArgs),
    /// Inspect and convert demonstration recordings (JSONL, MCAP).
    #[command(subcommand)]
    Record(record::RecordCommand),
    /// Compile a demonstration recording (speech + poses) into an OVC problem.
    Compile(compile::CompileArgs),
    /// Validate a problem file (`.ovc` or JSON); errors name line:column.
    Check(compile::CheckArgs),
    /// Write one of the paper's four showcases as a recording.
    Showcase(compile::ShowcaseArgs),
    /// The bench agent: replay a recording or teach live, over Zenoh.
    #[command(subcommand)]
    Edge(edge::EdgeCommand),
    /// Workcells: check a file and what its arms reach (`check`), or run the agent (`run`).
    #[command(subcommand)]
    Workcell(workcell::WorkcellCommand),
    /// Run the planner service: follow benches, keep templates, take jobs (over Zenoh).
    Planner(planner::PlannerArgs),
    /// Plan a problem on a workcell (STAAMS): schedule, trajectories, Gantt chart.
    Plan(plan::PlanArgs),
}

/// An error with the exit code it deserves.
#[derive(Debug)]
pub struct CliError {
    /// Process exit code.
    pub code: u8,
    /// The error.
    pub error: anyhow::Error,
}

impl CliError {
    /// Bad input: exit code 2.
    pub fn input(error: impl Into<anyhow::Error>) -> Self {
        CliError {
            code: 2,
            error: error.into(),
        }
    }
}

impl From<anyhow::Error> for CliError {
    fn from(error: anyhow::Error) -> Self {
        CliError { code: 1, error }
    }
}

/// Result of a subcommand.
pub type CliResult = Result<(), CliError>;

/// Parses the command line and runs it.
pub fn run() -> ExitCode {
    let cli = Cli::parse();
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn")),
        )
        .with_writer(std::io::stderr)
        .init();
    let result = match cli.command {
        Command::Demo(args) => demo::run(args),
        Command::Record(cmd) => record::run(cmd),
        Command::Compile(args) => compile::compile(args),
        Command::Check(args) => compile::check(args),
        Command::Showcase(args) => compile::showcase(args),
        Command::Edge(cmd) => edge::run(cmd),
        Command::Workcell(cmd) => return workcell::run(cmd),
        Command::Planner(args) => planner::run(args),
        Command::Plan(args) => plan::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => report(e),
    }
}

/// Prints an error on stderr and gives its exit code.
pub fn report(e: CliError) -> ExitCode {
    eprintln!("error: {:#}", e.error);
    ExitCode::from(e.code)
}
