//! Subcommands of `duet`.

pub mod workcell;

use clap::{Parser, Subcommand};

/// Teach a dual-arm robot by talking and pointing; plan and execute it anywhere in the fleet.
#[derive(Debug, Parser)]
#[command(name = "duet", version)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Workcell descriptions: check a file, see what its arms reach.
    #[command(subcommand)]
    Workcell(workcell::WorkcellCommand),
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<std::process::ExitCode> {
    match cli.command {
        Command::Workcell(cmd) => workcell::run(cmd),
    }
}
