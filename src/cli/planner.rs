//! `duet planner [--store PATH] [net flags]`: runs the planner service until Ctrl-C.

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::Context;
use clap::Args;
use duet_planner::plan::StaamsPlanner;
use duet_planner::service::{DEFAULT_STORE, PlannerService, ServiceOptions};

use super::{CliError, CliResult};

/// Arguments of `duet planner`.
#[derive(Debug, Args)]
pub struct PlannerArgs {
    /// The redb store file (created when missing).
    #[arg(long, value_name = "PATH", default_value = DEFAULT_STORE)]
    pub store: PathBuf,
    /// Instance name (its liveliness token).
    #[arg(long, default_value = "planner")]
    pub name: String,
    /// Follow only this bench (repeatable; default: every bench).
    #[arg(long = "bench", value_name = "BENCH")]
    pub benches: Vec<String>,
    /// Do not take jobs (another instance does).
    #[arg(long)]
    pub no_jobs: bool,
    /// Network flags.
    #[command(flatten)]
    pub net: duet_net::NetArgs,
}

/// Runs the service until Ctrl-C.
pub fn run(args: PlannerArgs) -> CliResult {
    if let Some(text) = args.net.default_config_to_show() {
        print!("{text}");
        return Ok(());
    }
    let cfg = args.net.resolve().map_err(CliError::input)?;
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("starting the async runtime")?;
    rt.block_on(async move {
        let session = duet_net::open(&cfg).await.context("opening the network")?;
        let mut opts = ServiceOptions::new(&args.store);
        opts.name = args.name;
        opts.benches = (!args.benches.is_empty()).then_some(args.benches);
        opts.jobs = !args.no_jobs;
        // the STAAMS planning function is wired in here once it lands
        let service = PlannerService::start(&session, opts, Arc::new(StaamsPlanner::default()))
            .await
            .with_context(|| format!("starting the planner (store {})", args.store.display()))?;
        eprintln!(
            "planner running (store {}); Ctrl-C stops",
            args.store.display()
        );
        tokio::signal::ctrl_c()
            .await
            .context("waiting for Ctrl-C")?;
        service.stop().await;
        Ok::<(), anyhow::Error>(())
    })?;
    Ok(())
}
