//! `duet workcell run`: the workcell agent with simulated arms.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context;
use clap::Args;
use duet_net::NetArgs;
use duet_workcell::driver::{ArmDriver, SimArm};
use duet_workcell::{AgentOptions, CellConfig, WorkcellAgent, load_cell};

use super::{CliError, CliResult};

#[derive(Debug, Args)]
pub struct RunArgs {
    /// The workcell file (TOML).
    #[arg(long)]
    config: PathBuf,
    /// Control and joint-state rate while executing (Hz).
    #[arg(long, default_value_t = 250.0)]
    rate: f64,
    /// Directory where the agent records the plans it started and how they ended, so a
    /// restarted agent re-runs none of them (default: none, nothing remembered).
    #[arg(long, value_name = "DIR")]
    state_dir: Option<PathBuf>,
    /// The simulated arms run this many times faster than real time (a time-lapse for
    /// demos and tests; 1 = real time, what a real arm does).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    time_lapse: f64,
    #[command(flatten)]
    net: NetArgs,
}

/// A simulated arm per arm of `cell`, at home, at its speed limits, running `time_lapse`
/// arm seconds per wall second (the demo's and `duet workcell run`'s drivers).
pub fn sim_drivers(cell: &CellConfig, time_lapse: f64) -> BTreeMap<String, Box<dyn ArmDriver>> {
    let mut drivers: BTreeMap<String, Box<dyn ArmDriver>> = BTreeMap::new();
    for arm in &cell.arms {
        let v_max = arm.limits.iter().map(|l| l.v_max).collect();
        let (sim, _) = SimArm::new(&arm.name, arm.joint_names.clone(), arm.home.clone(), v_max);
        drivers.insert(arm.name.clone(), Box::new(sim.with_clock_rate(time_lapse)));
    }
    drivers
}

pub fn run_agent(args: RunArgs) -> CliResult {
    if let Some(text) = args.net.default_config_to_show() {
        print!("{text}");
        return Ok(());
    }
    if !(args.time_lapse.is_finite() && args.time_lapse > 0.0) {
        return Err(CliError::input(anyhow::anyhow!(
            "--time-lapse {} must be a positive number",
            args.time_lapse
        )));
    }
    let net = args.net.resolve().map_err(CliError::input)?;
    let cell = load_cell(&args.config).map_err(CliError::input)?;
    let drivers = sim_drivers(&cell, args.time_lapse);
    let opts = AgentOptions {
        control_rate_hz: args.rate,
        state_dir: args.state_dir,
        ..AgentOptions::default()
    };
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("starting the async runtime")?;
    rt.block_on(async move {
        let session = duet_net::open(&net).await.map_err(anyhow::Error::new)?;
        let name = cell.name.clone();
        let arms: Vec<String> = cell.arms.iter().map(|a| a.name.clone()).collect();
        let mut agent = WorkcellAgent::start(&session, cell, drivers, opts)
            .await
            .map_err(anyhow::Error::new)?;
        println!("workcell `{name}` up with simulated arms {arms:?}; Ctrl-C to stop");
        let mut last = agent.status();
        loop {
            tokio::select! {
                _ = tokio::signal::ctrl_c() => break,
                s = agent.wait_for(Duration::from_secs(3600), |s| s != &last) => {
                    match s {
                        Some(s) => {
                            println!("[{}] {:?}: {}", if s.plan.is_empty() { "-" } else { &s.plan }, s.state, s.message);
                            last = s;
                        }
                        None if agent.is_finished() => break,
                        None => {}
                    }
                }
            }
        }
        agent.shutdown().await;
        let _ = session.close().await;
        Ok(())
    })
}
