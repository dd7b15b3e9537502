//! [`NetConfig`]: how an agent joins the Zenoh network, with documented defaults.
//!
//! The same struct is read from a TOML or JSON5 file ([`NetConfig::from_file`]) and from the
//! `--mode/--connect/--listen` flags ([`crate::NetArgs`]); [`DEFAULT_CONFIG_TOML`] is the
//! documented default (a test parses it and compares it with [`NetConfig::default`]).

use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::error::NetError;

/// The documented default config, as printed by `--show-default-config`.
pub const DEFAULT_CONFIG_TOML: &str = r#"# Duet network config (duet-net). Every field is optional; these are the defaults.

# How this process joins the Zenoh network:
#   "peer"   talks directly to other peers and through routers (default)
#   "client" connects to one router (or peer) of `connect` and nothing else
#   "router" routes for others, like `zenohd` (the multi-site path)
mode = "peer"

# Endpoints to connect to at start, e.g. ["tcp/192.168.1.10:7447"]. Unreachable
# endpoints are retried in the background (a peer starts anyway).
connect = []

# Endpoints to listen on, e.g. ["tcp/0.0.0.0:7447"]. Empty: zenoh's default for the
# mode (a peer listens on an ephemeral TCP port, a router on tcp/[::]:7447).
listen = []

# Find other Zenoh nodes on the local network by UDP multicast (224.0.0.224:7446).
# Turn it off on networks without multicast and use `connect` instead.
multicast_scouting = true

# Optional: a complete zenoh config file (JSON5) applied first; the fields above
# override it. Relative paths are relative to the working directory.
# zenoh_config = "zenoh.json5"
"#;

/// How this process joins the Zenoh network.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Talks directly to other peers and through routers (the default).
    #[default]
    Peer,
    /// Connects to one router (or peer) and nothing else.
    Client,
    /// Routes for others, like `zenohd`.
    Router,
}

impl Mode {
    /// The mode's name as zenoh spells it.
    pub fn as_str(self) -> &'static str {
        match self {
            Mode::Peer => "peer",
            Mode::Client => "client",
            Mode::Router => "router",
        }
    }
}

impl fmt::Display for Mode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for Mode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "peer" => Ok(Mode::Peer),
            "client" => Ok(Mode::Client),
            "router" => Ok(Mode::Router),
            other => Err(format!(
                "unknown mode `{other}` (expected peer, client or router)"
            )),
        }
    }
}

/// How an agent joins the Zenoh network. See [`DEFAULT_CONFIG_TOML`] for the defaults and
/// what each field means.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NetConfig {
    /// Peer (default), client or router.
    pub mode: Mode,
    /// Endpoints to connect to (`tcp/host:port`).
    pub connect: Vec<String>,
    /// Endpoints to listen on; empty for zenoh's default of the mode.
    pub listen: Vec<String>,
    /// UDP multicast scouting on the local network (default on).
    pub multicast_scouting: bool,
    /// A complete zenoh JSON5 config applied before the fields above.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub zenoh_config: Option<PathBuf>,
}

impl Default for NetConfig {
    fn default() -> Self {
        NetConfig {
            mode: Mode::Peer,
            connect: Vec::new(),
            listen: Vec::new(),
            multicast_scouting: true,
            zenoh_config: None,
        }
    }
}

impl NetConfig {
    /// Parses a TOML config text.
    pub fn from_toml_str(text: &str, origin: &Path) -> Result<NetConfig, NetError> {
        toml::from_str(text).map_err(|e| NetError::ConfigFile {
            path: origin.to_path_buf(),
            detail: e.to_string(),
        })
    }

    /// Parses a JSON5 (or plain JSON) config text.
    pub fn from_json5_str(text: &str, origin: &Path) -> Result<NetConfig, NetError> {
        json5::from_str(text).map_err(|e| NetError::ConfigFile {
            path: origin.to_path_buf(),
            detail: e.to_string(),
        })
    }

    /// Reads a config file: `.json5` / `.json` as JSON5, anything else as TOML.
    pub fn from_file(path: &Path) -> Result<NetConfig, NetError> {
        let text = std::fs::read_to_string(path).map_err(|e| NetError::ConfigFile {
            path: path.to_path_buf(),
            detail: e.to_string(),
        })?;
        match path.extension().and_then(|e| e.to_str()) {
            Some("json5") | Some("json") => Self::from_json5_str(&text, path),
            _ => Self::from_toml_str(&text, path),
        }
    }

    /// A config for a process on one machine only: multicast scouting off, listening on
    /// the given loopback endpoints, connecting to the others.
    pub fn loopback(mode: Mode, listen: Vec<String>, connect: Vec<String>) -> NetConfig {
        NetConfig {
            mode,
            connect,
            listen,
            multicast_scouting: false,
            zenoh_config: None,
        }
    }

    /// The zenoh config this stands for.
    pub fn to_zenoh(&self) -> Result<zenoh::Config, NetError> {
        let mut cfg = match &self.zenoh_config {
            Some(path) => zenoh::Config::from_file(path).map_err(|e| NetError::ConfigFile {
                path: path.clone(),
                detail: e.to_string(),
            })?,
            None => zenoh::Config::default(),
        };
        let set = |cfg: &mut zenoh::Config, field: &'static str, key: &str, value: String| {
            cfg.insert_json5(key, &value).map_err(|e| NetError::Config {
                field,
                detail: format!("{value}: {e}"),
            })
        };
        set(&mut cfg, "mode", "mode", json_string(self.mode.as_str()))?;
        if !self.connect.is_empty() || self.zenoh_config.is_none() {
            set(
                &mut cfg,
                "connect",
                "connect/endpoints",
                json_list(&self.connect),
            )?;
        }
        if !self.listen.is_empty() {
            set(
                &mut cfg,
                "listen",
                "listen/endpoints",
                json_list(&self.listen),
            )?;
        }
        set(
            &mut cfg,
            "multicast_scouting",
            "scouting/multicast/enabled",
            self.multicast_scouting.to_string(),
        )?;
        Ok(cfg)
    }

    /// This config as TOML (what a file with these values would hold).
    pub fn to_toml(&self) -> String {
        // Serialising plain strings, bools and lists cannot fail.
        toml::to_string(self).unwrap_or_default()
    }
}

fn json_string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

fn json_list(items: &[String]) -> String {
    let inner: Vec<String> = items.iter().map(|s| json_string(s)).collect();
    format!("[{}]", inner.join(","))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn documented_default_parses_to_the_default() {
        let parsed = NetConfig::from_toml_str(DEFAULT_CONFIG_TOML, Path::new("default")).unwrap();
        assert_eq!(parsed, NetConfig::default());
    }

    #[test]
    fn toml_and_json5_files_parse() {
        let t = NetConfig::from_toml_str(
            "mode = \"router\"\nlisten = [\"tcp/127.0.0.1:7447\"]\nmulticast_scouting = false\n",
            Path::new("a.toml"),
        )
        .unwrap();
        assert_eq!(t.mode, Mode::Router);
        assert_eq!(t.listen, vec!["tcp/127.0.0.1:7447".to_string()]);
        assert!(!t.multicast_scouting);
        let j = NetConfig::from_json5_str(
            "{ mode: 'client', connect: ['tcp/10.0.0.1:7447'], // a comment\n }",
            Path::new("a.json5"),
        )
        .unwrap();
        assert_eq!(j.mode, Mode::Client);
        assert_eq!(j.connect, vec!["tcp/10.0.0.1:7447".to_string()]);
        assert!(j.multicast_scouting, "unset fields keep their default");
    }

    #[test]
    fn unknown_field_and_bad_mode_are_rejected_naming_them() {
        let e = NetConfig::from_toml_str("moed = \"peer\"", Path::new("x.toml")).unwrap_err();
        assert!(e.to_string().contains("moed"), "{e}");
        assert!(e.to_string().contains("x.toml"), "{e}");
        let e = NetConfig::from_toml_str("mode = \"hub\"", Path::new("x.toml")).unwrap_err();
        assert!(e.to_string().contains("hub"), "{e}");
    }

    #[test]
    fn bad_endpoint_is_an_error_naming_the_field() {
        let cfg = NetConfig {
            connect: vec!["not an endpoint".into()],
            ..NetConfig::default()
        };
        let e = cfg.to_zenoh().unwrap_err();
        assert!(
            matches!(
                e,
                NetError::Config {
                    field: "connect",
                    ..
                }
            ),
            "{e}"
        );
    }

    #[test]
    fn zenoh_config_reflects_the_fields() {
        let cfg = NetConfig::loopback(
            Mode::Router,
            vec!["tcp/127.0.0.1:7999".into()],
            vec!["tcp/127.0.0.1:7998".into()],
        );
        let z = cfg.to_zenoh().unwrap();
        assert_eq!(z.get_json("mode").unwrap(), "\"router\"");
        assert!(
            z.get_json("listen/endpoints")
                .unwrap()
                .contains("127.0.0.1:7999")
        );
        assert!(
            z.get_json("connect/endpoints")
                .unwrap()
                .contains("127.0.0.1:7998")
        );
        assert_eq!(z.get_json("scouting/multicast/enabled").unwrap(), "false");
    }

    #[test]
    fn toml_round_trips() {
        let cfg = NetConfig::loopback(Mode::Client, vec![], vec!["tcp/127.0.0.1:1".into()]);
        let back = NetConfig::from_toml_str(&cfg.to_toml(), Path::new("rt")).unwrap();
        assert_eq!(back, cfg);
    }
}
