//! `duet plan PROBLEM --workcell FILE`: ground, solve and time-scale a problem into a
//! CONTRACTS §3 plan. PROBLEM is JSON or `.ovc` text, or a `.jsonl`/`.mcap` recording
//! compiled on the fly. Progress (incumbent, bound) goes to stderr; bad input exits 2
//! with nothing written.

use std::io::Write as _;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use anyhow::Context as _;
use clap::Args;
use duet_planner::language::{Language, SessionOptions, compile_with, ovc_text};
use duet_planner::plan::{PlanOptions, plan, raise_travel_times};
use duet_planner::staams::{compare, ground_on_workcell};
use duet_protocol::Problem;
use duet_robots::Workcell;

use super::compile::write_atomically;
use super::{CliError, CliResult};

/// `duet plan PROBLEM`.
#[derive(Debug, Args)]
pub struct PlanArgs {
    /// A problem (`.json`, `.ovc`) or a recording (`.jsonl`, `.mcap`).
    pub problem: PathBuf,
    /// The workcell description (TOML).
    #[arg(long)]
    pub workcell: PathBuf,
    /// Solver time limit (s).
    #[arg(long, default_value_t = 10.0)]
    pub time_limit: f64,
    /// Output format (only `json`).
    #[arg(long, default_value = "json", value_parser = ["json"])]
    pub format: String,
    /// Write the plan here (atomically) instead of standard output.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write a Gantt chart (SVG) of the schedule.
    #[arg(long)]
    pub gantt: Option<PathBuf>,
    /// Also print the four strategies' makespans (STAAMS, demonstrated order, single arm).
    #[arg(long)]
    pub compare: bool,
    /// Stop the local search after N moves. With `--nodes` too, the clock plays no part
    /// and the plan is reproducible: the same problem, workcell and flags give the same
    /// plan on any machine, however loaded (`--time-limit` is then ignored).
    #[arg(long, value_name = "N")]
    pub moves: Option<u64>,
    /// Stop the branch and bound after N nodes (see `--moves`).
    #[arg(long, value_name = "N")]
    pub nodes: Option<u64>,
    /// The most memory the solver's tour tables may take, in MB: on problems of 17-20
    /// tasks the widest tables within it are built (20 tasks: about 500 MB, 19: 250, 18:
    /// 120); with less, the lower bound is weaker, the plan no worse. 0: none.
    #[arg(long, value_name = "MB", default_value_t = 1000)]
    pub table_memory: u64,
    /// A travel blocks its whole path for its whole duration (the conservative model,
    /// with the stronger serial lower bound), instead of timed parts along its path.
    #[arg(long)]
    pub whole_travels: bool,
}

fn load_problem(path: &PathBuf) -> Result<Problem, CliError> {
    let name = path.display().to_string();
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    if matches!(ext, "jsonl" | "mcap") {
        let rec = duet_edge::read_recording(path).map_err(CliError::input)?;
        let s = compile_with(
            &rec,
            Arc::new(Language::builtin()),
            SessionOptions::default(),
        )
        .map_err(|e| CliError::input(anyhow::Error::new(e).context(name.clone())))?;
        return Ok(s.problem());
    }
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading {name}"))
        .map_err(CliError::input)?;
    ovc_text::read_checked(&text, &name).map_err(CliError::input)
}

/// Runs `duet plan`.
pub fn run(args: PlanArgs) -> CliResult {
    for (flag, v) in [("--moves", args.moves), ("--nodes", args.nodes)] {
        if v == Some(0) {
            return Err(CliError::input(anyhow::anyhow!(
                "{flag} 0: the search needs at least one step"
            )));
        }
    }
    if !(args.time_limit.is_finite() && args.time_limit > 0.0) {
        return Err(CliError::input(anyhow::anyhow!(
            "--time-limit {} must be a positive number of seconds",
            args.time_limit
        )));
    }
    let table_memory = args.table_memory.checked_mul(1_000_000).ok_or_else(|| {
        CliError::input(anyhow::anyhow!(
            "--table-memory {} MB is more than can be addressed",
            args.table_memory
        ))
    })?;
    let problem = load_problem(&args.problem)?;
    let cell = Workcell::load(&args.workcell).map_err(CliError::input)?;
    let mut opts = PlanOptions::default();
    opts.solve.time_limit = Duration::from_secs_f64(args.time_limit);
    opts.split_travels = !args.whole_travels;
    opts.solve.move_limit = args.moves;
    opts.solve.node_limit = args.nodes;
    opts.solve.table_memory = table_memory;
    let mut last = std::time::Instant::now();
    let p = plan(&problem, &cell, &opts, &mut |pr| {
        if last.elapsed() > Duration::from_millis(200) {
            last = std::time::Instant::now();
            let inc = pr.incumbent.map_or("–".into(), |x| format!("{x:.2}"));
            eprint!(
                "\r[{:5.1} s] incumbent {inc} s, bound {:.2} s   ",
                pr.elapsed, pr.lower_bound
            );
        }
    })
    .map_err(CliError::input)?;
    eprintln!(
        "\rplan: makespan {:.2} s, lower bound {:.2} s{}, {:.1} s",
        p.makespan,
        p.lower_bound,
        if p.optimal { " (optimal)" } else { "" },
        p.solve_time
    );
    let mut outputs: Vec<(PathBuf, Vec<u8>)> = Vec::new();
    if let Some(g) = &args.gantt {
        let svg = duet_planner::plan::gantt::svg(&p);
        outputs.push((g.clone(), svg.into_bytes()));
    }
    if args.compare {
        let mut gr = ground_on_workcell(&problem, &cell, &opts.roadmap).map_err(CliError::input)?;
        raise_travel_times(&mut gr, &cell, &opts);
        let c = compare(&gr.instance, &opts.solve).map_err(CliError::input)?;
        let demo = c.strategies.get(1).and_then(|s| s.makespan());
        for s in &c.strategies {
            let m = s.makespan();
            let red = match (m, demo) {
                (Some(a), Some(b)) if b > 0.0 => {
                    format!(" ({:+.0} % vs demonstrated)", 100.0 * (a - b) / b)
                }
                _ => String::new(),
            };
            eprintln!(
                "{:<24} {}{red}",
                s.name,
                m.map_or("infeasible".into(), |x| format!("{x:.2} s"))
            );
        }
    }
    let text = serde_json::to_string_pretty(&p).context("serialising the plan")? + "\n";
    for (path, bytes) in &outputs {
        write_atomically(path, bytes)?;
    }
    match &args.out {
        Some(path) => write_atomically(path, text.as_bytes())?,
        None => std::io::stdout()
            .write_all(text.as_bytes())
            .context("writing standard output")?,
    }
    Ok(())
}
