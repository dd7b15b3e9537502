//! The `duet` command line: one subcommand per job. See `duet --help`.

mod cli;

fn main() -> std::process::ExitCode {
    cli::run()
}
