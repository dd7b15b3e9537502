//! `duet demo`: the whole system in one process, nothing to install or start first.
//!
//! A Zenoh network on loopback ([`duet_net::LocalNet`]) joins four roles, each with its own
//! session, exactly as separate machines would: the **bench** replays the bundled showcase
//! (the edge agent's `replay`), the **planner service** compiles it utterance by utterance,
//! a **factory system** submits a job "plan this problem for `cell-b` and execute it", the
//! planner fetches the workcell's description and detected frames, re-grounds, solves
//! (STAAMS), time-scales and publishes the trajectories, and the **workcell agent** verifies
//! and executes them on simulated arms (as a time-lapse, `--time-lapse`). The demo then
//! prints the tasks, the allocation, the makespan against the demonstrated order and a
//! terminal Gantt chart, and writes the SVG chart and the plan beside it.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{Context as _, anyhow};
use clap::Args;
use duet_edge::agent::{ReplayOptions, format_feedback, replay};
use duet_net::{LocalNet, Session, Subscriber, get_one, put};
use duet_planner::plan::{PlanOptions, StaamsPlanner, gantt, raise_travel_times};
use duet_planner::service::ground::regrounded_workcell;
use duet_planner::service::{Budget, PlannerService, ServiceOptions};
use duet_planner::staams::{compare, ground_on_workcell};
use duet_protocol::messages::{
    DetectedFrames, ExecutionState, ExecutionStatus, Job, JobState, JobStatus, PlanMessage,
    ProblemMessage, ProblemRef, WorkcellDescription,
};
use duet_protocol::{Key, Plan, Problem, Recording};
use duet_workcell::{AgentOptions, WorkcellAgent, load_cell};

use super::compile::write_atomically;
use super::{CliError, CliResult};

/// Arguments of `duet demo`.
#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Which of the paper's showcases the bench teaches (1–4).
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..=4))]
    pub showcase: u32,
    /// Teach this recording (JSONL or MCAP) instead of the bundled showcase.
    #[arg(long, value_name = "FILE")]
    pub recording: Option<PathBuf>,
    /// The workcell that executes (resolved against the current directory, then the
    /// source tree).
    #[arg(long, value_name = "FILE", default_value = "workcells/cell-b.toml")]
    pub workcell: PathBuf,
    /// Replay speed of the teaching session (1 = as taught).
    #[arg(long, default_value_t = 20.0, allow_negative_numbers = true)]
    pub teach_speed: f64,
    /// The simulated arms run this many times faster than real time (1 = real time).
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    pub time_lapse: f64,
    /// Planner time limit (seconds).
    #[arg(long, default_value_t = 5.0, allow_negative_numbers = true)]
    pub time_limit: f64,
    /// Stop the planner's local search after N moves. With `--nodes` too, the job carries
    /// work limits instead of a time limit and the plan is the same on any machine.
    #[arg(long, value_name = "N")]
    pub moves: Option<u64>,
    /// Stop the planner's branch and bound after N nodes (see `--moves`).
    #[arg(long, value_name = "N")]
    pub nodes: Option<u64>,
    /// Where the Gantt chart goes (SVG).
    #[arg(long, value_name = "FILE", default_value = "demo.svg")]
    pub svg: PathBuf,
    /// Where the executed plan goes (JSON, CONTRACTS §3).
    #[arg(long, value_name = "FILE", default_value = "demo-plan.json")]
    pub plan_out: PathBuf,
    /// Width of the terminal Gantt chart (columns).
    #[arg(long, default_value_t = 72)]
    pub width: usize,
}

/// How long the demo waits for any one step over the network.
const STEP_TIMEOUT: Duration = Duration::from_secs(30);

/// `path` as given when it exists, else under the source tree (so `duet demo` works from
/// any directory of a checkout).
fn resolve(path: &Path) -> PathBuf {
    if path.exists() || path.is_absolute() {
        return path.to_path_buf();
    }
    let in_tree = Path::new(env!("CARGO_MANIFEST_DIR")).join(path);
    if in_tree.exists() {
        in_tree
    } else {
        path.to_path_buf()
    }
}

fn positive(name: &str, v: f64) -> Result<(), CliError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(CliError::input(anyhow!(
            "--{name} {v} must be a positive number"
        )))
    }
}

/// Runs the demo.
pub fn run(args: DemoArgs) -> CliResult {
    positive("teach-speed", args.teach_speed)?;
    positive("time-lapse", args.time_lapse)?;
    positive("time-limit", args.time_limit)?;
    for (flag, v) in [("--moves", args.moves), ("--nodes", args.nodes)] {
        if v == Some(0) {
            return Err(CliError::input(anyhow!(
                "{flag} 0: the search needs at least one step"
            )));
        }
    }
    let (recording, source) = match &args.recording {
        Some(p) => (
            duet_edge::read_recording(p).map_err(CliError::input)?,
            p.display().to_string(),
        ),
        None => (
            duet_planner::language::showcases::showcase(args.showcase),
            format!("bundled showcase {}", args.showcase),
        ),
    };
    let cell_path = resolve(&args.workcell);
    let cell = load_cell(&cell_path).map_err(CliError::input)?;
    let store = tempfile::tempdir().context("creating the planner's store directory")?;
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("starting the async runtime")?;
    let outcome = rt.block_on(demo(&args, recording, &source, cell, store.path()))?;
    let svg = gantt::svg(&outcome.plan);
    let json = serde_json::to_string_pretty(&outcome.plan).context("serialising the plan")? + "\n";
    write_atomically(&args.svg, svg.as_bytes())?;
    write_atomically(&args.plan_out, json.as_bytes())?;
    println!(
        "\nwrote {} (Gantt chart) and {} (the plan)",
        args.svg.display(),
        args.plan_out.display()
    );
    Ok(())
}

/// What the demo ends with.
struct Outcome {
    plan: Plan,
}

/// The agents' sessions on one loopback network.
struct Sessions {
    _net: LocalNet,
    bench: Session,
    planner: Session,
    cell: Session,
    factory: Session,
}

async fn sessions() -> anyhow::Result<Sessions> {
    let net = LocalNet::start()
        .await
        .context("starting the loopback network")?;
    let bench = net.join().await.context("joining the bench")?;
    let planner = net.join().await.context("joining the planner")?;
    let cell = net.join().await.context("joining the workcell")?;
    let factory = net.join().await.context("joining the factory system")?;
    Ok(Sessions {
        _net: net,
        bench,
        planner,
        cell,
        factory,
    })
}

async fn demo(
    args: &DemoArgs,
    recording: Recording,
    source: &str,
    cell: duet_workcell::CellConfig,
    store: &Path,
) -> anyhow::Result<Outcome> {
    let wall = Instant::now();
    let s = sessions().await?;
    let bench = recording
        .header
        .as_ref()
        .map(|h| h.bench.clone())
        .unwrap_or_else(|| "bench".into());
    let cell_name = cell.name.clone();
    println!(
        "Duet demo: {source} taught at `{bench}`, executed at `{cell_name}`; bench, planner, \
         workcell and factory agents in this process on one Zenoh network (tcp loopback)\n"
    );

    // the planner service
    let mut so = ServiceOptions::new(store.join("planner.redb"));
    so.default_time_limit = args.time_limit;
    let mut po = PlanOptions::default();
    po.solve.time_limit = Duration::from_secs_f64(args.time_limit);
    let service = PlannerService::start(&s.planner, so, Arc::new(StaamsPlanner { options: po }))
        .await
        .context("starting the planner service")?;

    // the workcell agent with simulated arms
    let drivers = super::workcell_agent::sim_drivers(&cell, args.time_lapse);
    let agent = WorkcellAgent::start(&s.cell, cell, drivers, AgentOptions::default())
        .await
        .context("starting the workcell agent")?;

    // teach
    let session_id = format!("{bench}-demo");
    let problems = Subscriber::<ProblemMessage>::declare(
        &s.factory,
        Key::Problem {
            id: session_id.clone(),
        },
    )
    .await?;
    println!(
        "── teach: replaying {:.0} s of demonstration at {}× ──",
        recording.duration(),
        args.teach_speed
    );
    let mut ropts = ReplayOptions::new(&session_id);
    ropts.speed = args.teach_speed;
    let report = replay(&s.bench, &recording, &ropts, |f| {
        for line in format_feedback(f).lines() {
            println!("  {line}");
        }
    })
    .await
    .context("replaying the demonstration")?;
    let rejected = report.feedback.iter().filter(|f| f.error.is_some()).count();
    let problem = last_problem(&problems).await?;
    println!(
        "\n  {} utterances ({} rejected) → problem `{session_id}`: {} tasks, {} constraints, {} storages\n",
        report.utterances,
        rejected,
        problem.ovcs.len(),
        problem.constraints.len(),
        problem.storages.len()
    );

    // the factory system submits a job
    let job_id = format!("{session_id}-at-{cell_name}");
    let status =
        Subscriber::<JobStatus>::declare(&s.factory, Key::JobStatus { id: job_id.clone() }).await?;
    let exec_status = Subscriber::<ExecutionStatus>::declare(
        &s.factory,
        Key::WorkcellStatus {
            cell: cell_name.clone(),
        },
    )
    .await?;
    let plans =
        Subscriber::<PlanMessage>::declare(&s.factory, Key::Plan { id: job_id.clone() }).await?;
    println!("── plan and execute: job `{job_id}` (plan for `{cell_name}`, then execute) ──");
    let submitted = Instant::now();
    put(
        &s.factory,
        &Key::JobSubmit { id: job_id.clone() },
        &Job {
            id: job_id.clone(),
            problem: ProblemRef::Stored(session_id.clone()),
            workcell: cell_name.clone(),
            time_limit: Some(args.time_limit),
            execute: true,
            move_limit: args.moves,
            node_limit: args.nodes,
        },
    )
    .await?;
    let mut plan: Option<Plan> = None;
    let mut last_state = None;
    let mut published_at = None;
    let deadline = tokio::time::Instant::now() + Duration::from_secs(3600);
    loop {
        tokio::select! {
            st = status.recv() => {
                let st = st?.msg;
                if last_state != Some(st.state) || st.state != JobState::Solving {
                    let figures = match (st.state, st.makespan, st.lower_bound) {
                        (JobState::Solving, Some(m), Some(lb)) if m.is_finite() => format!(" (makespan {m:.2} s, bound {lb:.2} s)"),
                        _ => String::new(),
                    };
                    if st.state != JobState::Solving || last_state != Some(JobState::Solving) || !figures.is_empty() {
                        println!("  job {:<10} {}{figures}", format!("{:?}", st.state), st.message);
                    }
                }
                if st.state == JobState::Published && published_at.is_none() {
                    published_at = Some(submitted.elapsed());
                }
                last_state = Some(st.state);
                match st.state {
                    JobState::Done => break,
                    JobState::Failed => return Err(anyhow!("job {job_id} failed: {}", st.message)),
                    _ => {}
                }
            }
            e = exec_status.recv() => {
                let e = e?.msg;
                if e.plan == job_id && e.state != ExecutionState::Idle {
                    println!("  {cell_name} {:<10} {}", format!("{:?}", e.state), e.message);
                }
            }
            p = plans.recv() => plan = Some(p?.msg.plan),
            _ = tokio::time::sleep_until(deadline) => return Err(anyhow!("the job did not finish within an hour")),
        }
    }
    let plan = match plan {
        Some(p) => p,
        None => {
            get_one::<PlanMessage>(&s.factory, &Key::Plan { id: job_id.clone() }, STEP_TIMEOUT)
                .await
                .context("fetching the published plan")?
                .plan
        }
    };
    // the baselines run after the execution: on two cores a solver running beside the
    // control loop would delay its ticks, and a time-lapse magnifies every delay
    let budget = Budget {
        time_limit: args.time_limit.min(2.0),
        move_limit: args.moves,
        node_limit: args.nodes,
    };
    let baselines = baselines(&s.factory, &cell_name, problem.clone(), budget)
        .await
        .await
        .unwrap_or_else(|e| Err(anyhow!("{e}")));
    print_summary(&problem, &plan, &baselines, published_at, args.width);
    println!("  demo wall time {:.1} s", wall.elapsed().as_secs_f64());
    agent.shutdown().await;
    service.stop().await;
    for sess in [s.bench, s.planner, s.cell, s.factory] {
        let _ = sess.close().await;
    }
    Ok(Outcome { plan })
}

/// The latest problem the planner published for the session, once it has been quiet for
/// a moment (the last utterance's problem follows its feedback).
async fn last_problem(sub: &Subscriber<ProblemMessage>) -> anyhow::Result<Problem> {
    let mut latest = sub
        .recv_timeout(STEP_TIMEOUT)
        .await
        .context("waiting for the compiled problem")?
        .msg;
    while let Ok(m) = sub.recv_timeout(Duration::from_millis(300)).await {
        latest = m.msg;
    }
    Ok(latest.problem)
}

/// Makespans of the paper's baselines, on the workcell the planner re-grounded (fetched
/// over the network like the planner does).
type Baselines = anyhow::Result<Vec<(&'static str, Option<f64>)>>;

async fn baselines(
    session: &Session,
    cell: &str,
    problem: Problem,
    budget: Budget,
) -> tokio::task::JoinHandle<Baselines> {
    let fetched = async {
        let desc: WorkcellDescription = get_one(
            session,
            &Key::WorkcellDescription { cell: cell.into() },
            STEP_TIMEOUT,
        )
        .await?;
        let frames: DetectedFrames = get_one(
            session,
            &Key::WorkcellFrames { cell: cell.into() },
            STEP_TIMEOUT,
        )
        .await?;
        anyhow::Ok((desc, frames))
    }
    .await;
    tokio::task::spawn_blocking(move || {
        let (desc, frames) = fetched?;
        let wc = regrounded_workcell(&desc, &frames).map_err(|e| anyhow!(e))?;
        let mut opts = PlanOptions::default();
        opts.solve.time_limit = Duration::from_secs_f64(budget.time_limit);
        opts.solve.move_limit = budget.move_limit;
        opts.solve.node_limit = budget.node_limit;
        let mut g = ground_on_workcell(&problem, &wc, &opts.roadmap)?;
        raise_travel_times(&mut g, &wc, &opts);
        let c = compare(&g.instance, &opts.solve)?;
        Ok(c.strategies
            .iter()
            .map(|s| (s.name, s.makespan()))
            .collect())
    })
}

fn pct(a: f64, b: f64) -> String {
    if b > 0.0 {
        format!("{:+.0} %", 100.0 * (a - b) / b)
    } else {
        "–".into()
    }
}

fn print_summary(
    problem: &Problem,
    plan: &Plan,
    baselines: &Baselines,
    published_after: Option<Duration>,
    width: usize,
) {
    println!("\n── result ──");
    // allocation: per arm, its tasks in order
    let mut per_arm: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
    for a in &plan.schedule {
        let tasks = per_arm.entry(a.arm.as_str()).or_default();
        if tasks.last() != Some(&a.ovc.as_str()) {
            tasks.push(a.ovc.as_str());
        }
    }
    println!(
        "  tasks: {} ({} actions)",
        problem.ovcs.len(),
        plan.schedule.len()
    );
    for (arm, tasks) in &per_arm {
        println!("  {arm:>6}: {} tasks  {}", tasks.len(), tasks.join(" → "));
    }
    let gap = if plan.makespan > 0.0 {
        100.0 * (plan.makespan - plan.lower_bound) / plan.makespan
    } else {
        0.0
    };
    println!(
        "  makespan {:.2} s (lower bound {:.2} s, gap {gap:.1} %{}), solved in {:.2} s{}",
        plan.makespan,
        plan.lower_bound,
        if plan.optimal { ", optimal" } else { "" },
        plan.solve_time,
        published_after.map_or(String::new(), |d| format!(
            ", trajectories published {:.2} s after the job",
            d.as_secs_f64()
        ))
    );
    match baselines {
        Ok(rows) => {
            let demo = rows
                .iter()
                .find(|(n, _)| *n == "demonstrated")
                .and_then(|r| r.1);
            for (name, m) in rows.iter().filter(|(n, _)| *n != "staams") {
                let vs = match (m, demo) {
                    (Some(m), _) if *name == "demonstrated" => {
                        format!("  → STAAMS {}", pct(plan.makespan, *m))
                    }
                    (Some(m), Some(d)) => format!("  ({} vs demonstrated)", pct(*m, d)),
                    _ => String::new(),
                };
                println!(
                    "  {name:<24} {}{vs}",
                    m.map_or("infeasible".into(), |m| format!("{m:.2} s"))
                );
            }
        }
        Err(e) => println!("  baselines not computed: {e:#}"),
    }
    println!();
    for line in gantt::text(plan, width).lines() {
        println!("  {line}");
    }
}
