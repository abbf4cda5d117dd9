//! `ZenohArgs`: the connection flags every role shares, turned into a zenoh `Config`.

use anyhow::{bail, Context};
use clap::Args;
use std::path::PathBuf;

/// zenoh connection settings (flattened into every role's command line).
///
/// Default: peer mode, multicast scouting off, listening on a random port of
/// 127.0.0.1 only. Across machines, pass `--listen tcp/0.0.0.0:7447` on the
/// learner (or run a router) and `--connect tcp/HOST:7447` on actors.
#[derive(Debug, Clone, Args, Default)]
pub struct ZenohArgs {
    /// Endpoint to listen on, e.g. tcp/127.0.0.1:7447 (repeatable).
    #[arg(long = "listen", value_name = "ENDPOINT")]
    pub listen: Vec<String>,
    /// Endpoint of a peer or router to connect to, e.g. tcp/10.0.0.5:7447 (repeatable).
    #[arg(long = "connect", value_name = "ENDPOINT")]
    pub connect: Vec<String>,
    /// A zenoh JSON5 configuration file; --listen/--connect still override its endpoints.
    #[arg(long = "zenoh-config", value_name = "FILE")]
    pub zenoh_config: Option<PathBuf>,
    /// zenoh mode: peer (default), client (through a router) or router.
    #[arg(long = "zenoh-mode", value_name = "MODE", default_value = "peer")]
    pub mode: String,
    /// Run id: every key of this run lives under trgail/<run>/.
    #[arg(long = "run", value_name = "ID", default_value = "default")]
    pub run: String,
}

impl ZenohArgs {
    /// Loopback settings for one role of an in-process run.
    pub fn loopback(run: &str, listen: Option<u16>, connect: Option<u16>) -> ZenohArgs {
        ZenohArgs {
            listen: listen.map(|p| vec![format!("tcp/127.0.0.1:{p}")]).unwrap_or_default(),
            connect: connect.map(|p| vec![format!("tcp/127.0.0.1:{p}")]).unwrap_or_default(),
            zenoh_config: None,
            mode: "peer".into(),
            run: run.into(),
        }
    }

    /// The zenoh configuration these flags describe.
    pub fn config(&self) -> anyhow::Result<zenoh::Config> {
        let mut c = match &self.zenoh_config {
            Some(p) => {
                if !p.exists() {
                    bail!("zenoh config file {} does not exist", p.display());
                }
                zenoh::Config::from_file(p)
                    .map_err(|e| anyhow::anyhow!("invalid zenoh config {}: {e}", p.display()))?
            }
            None => zenoh::Config::default(),
        };
        if !matches!(self.mode.as_str(), "peer" | "client" | "router") {
            bail!("--zenoh-mode must be peer, client or router, not {:?}", self.mode);
        }
        let set = |c: &mut zenoh::Config, key: &str, value: String| {
            c.insert_json5(key, &value)
                .map_err(|e| anyhow::anyhow!("zenoh config {key} = {value}: {e}"))
        };
        set(&mut c, "mode", format!("{:?}", self.mode))?;
        if self.zenoh_config.is_none() {
            set(&mut c, "scouting/multicast/enabled", "false".into())?;
            // Return from `open` once the configured endpoints are connected instead of waiting
            // the scouting delay for peers learned by gossip: every such link on loopback is up
            // within milliseconds, yet zenoh 1.10 often missed its start condition, waited the
            // whole 500 ms and warned "Scouting delay elapsed" (twice per `trgail train`). The
            // roles wait for what they need themselves (snapshot queries, liveliness).
            set(&mut c, "open/return_conditions/connect_scouted", "false".into())?;
        }
        let endpoints = |v: &[String]| -> anyhow::Result<String> {
            for e in v {
                if !e.contains('/') {
                    bail!("endpoint {e:?} needs a protocol, e.g. tcp/127.0.0.1:7447");
                }
            }
            serde_json::to_string(v).context("endpoints")
        };
        if !self.listen.is_empty() {
            set(&mut c, "listen/endpoints", endpoints(&self.listen)?)?;
        } else if self.zenoh_config.is_none() && self.mode != "client" {
            // A peer listens on all interfaces by default: keep it on loopback.
            set(&mut c, "listen/endpoints", r#"["tcp/127.0.0.1:0"]"#.into())?;
        }
        if !self.connect.is_empty() {
            set(&mut c, "connect/endpoints", endpoints(&self.connect)?)?;
        }
        Ok(c)
    }
}

/// A free TCP port on 127.0.0.1 (for in-process runs that need a known endpoint).
pub fn free_port() -> anyhow::Result<u16> {
    let l = std::net::TcpListener::bind("127.0.0.1:0").context("find a free port on 127.0.0.1")?;
    Ok(l.local_addr()?.port())
}
