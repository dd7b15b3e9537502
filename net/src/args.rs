//! [`NetArgs`]: the network flags every `duet` subcommand shares (flatten it into a clap
//! command). Precedence: defaults < `--net-config FILE` < flags.

use std::path::PathBuf;

use clap::Args;

use crate::config::{DEFAULT_CONFIG_TOML, Mode, NetConfig};
use crate::error::NetError;

/// Network flags: `--net-config`, `--mode`, `--connect`, `--listen`, `--no-multicast-scouting`,
/// `--show-default-config`.
#[derive(Debug, Clone, Default, Args)]
pub struct NetArgs {
    /// Network config file (TOML, or JSON5 when it ends in `.json5`/`.json`).
    #[arg(long = "net-config", value_name = "FILE", global = true)]
    pub net_config: Option<PathBuf>,
    /// Zenoh mode: peer, client or router.
    #[arg(long, value_name = "MODE", global = true)]
    pub mode: Option<Mode>,
    /// Endpoint to connect to (repeatable), e.g. `tcp/127.0.0.1:7447`.
    #[arg(long, value_name = "ENDPOINT", global = true)]
    pub connect: Vec<String>,
    /// Endpoint to listen on (repeatable), e.g. `tcp/0.0.0.0:7447`.
    #[arg(long, value_name = "ENDPOINT", global = true)]
    pub listen: Vec<String>,
    /// Turn UDP multicast scouting off.
    #[arg(long, global = true)]
    pub no_multicast_scouting: bool,
    /// Print the documented default network config and exit.
    #[arg(long, global = true)]
    pub show_default_config: bool,
}

impl clap::ValueEnum for Mode {
    fn value_variants<'a>() -> &'a [Self] {
        &[Mode::Peer, Mode::Client, Mode::Router]
    }
    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(clap::builder::PossibleValue::new(self.as_str()))
    }
}

impl NetArgs {
    /// The config these flags stand for: the file (or the defaults), then the flags on top.
    pub fn resolve(&self) -> Result<NetConfig, NetError> {
        let mut cfg = match &self.net_config {
            Some(path) => NetConfig::from_file(path)?,
            None => NetConfig::default(),
        };
        if let Some(mode) = self.mode {
            cfg.mode = mode;
        }
        if !self.connect.is_empty() {
            cfg.connect = self.connect.clone();
        }
        if !self.listen.is_empty() {
            cfg.listen = self.listen.clone();
        }
        if self.no_multicast_scouting {
            cfg.multicast_scouting = false;
        }
        Ok(cfg)
    }

    /// When `--show-default-config` was given: the text to print (the caller prints it and
    /// exits).
    pub fn default_config_to_show(&self) -> Option<&'static str> {
        self.show_default_config.then_some(DEFAULT_CONFIG_TOML)
    }
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    use super::*;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        net: NetArgs,
    }

    #[test]
    fn flags_override_defaults() {
        let cli = Cli::parse_from([
            "x",
            "--mode",
            "client",
            "--connect",
            "tcp/127.0.0.1:7447",
            "--connect",
            "tcp/127.0.0.1:7448",
            "--no-multicast-scouting",
        ]);
        let cfg = cli.net.resolve().unwrap();
        assert_eq!(cfg.mode, Mode::Client);
        assert_eq!(cfg.connect.len(), 2);
        assert!(!cfg.multicast_scouting);
        assert!(cfg.listen.is_empty());
    }

    #[test]
    fn no_flags_is_the_default() {
        let cli = Cli::parse_from(["x"]);
        assert_eq!(cli.net.resolve().unwrap(), NetConfig::default());
        assert!(cli.net.default_config_to_show().is_none());
        let cli = Cli::parse_from(["x", "--show-default-config"]);
        assert_eq!(cli.net.default_config_to_show(), Some(DEFAULT_CONFIG_TOML));
    }
}
