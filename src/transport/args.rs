//! `ZenohArgs`: the connection flags every role shares, turned into a zenoh `Config`.

use anyhow::{bail, Context};
use clap::Args;
use std::path::PathBuf;
use zenoh::Wait;

/// zenoh connection settings (flattened into every role's command line).
///
/// Default: peer mode, multicast scouting off, listening on a random port of
/// 127.0.0.1 only. Across machines, pass `--listen tcp/0.0.0.0:7447` on the
/// learner (or run a router) and `--connect tcp/HOST:7447` on actors.
#[derive(Debug, Clone, Args, Default)]
pub struct ZenohArgs {
    /// Endpoint to listen on, e.g. tcp/127.0.0.1:7447 (repeatable).
    #[arg(long = "listen", value_name = "ENDPOINT", env = "TRGAIL_LISTEN")]
    pub listen: Vec<String>,
    /// Endpoint of a peer or router to connect to, e.g. tcp/10.0.0.5:7447 (repeatable).
    #[arg(long = "connect", value_name = "ENDPOINT", env = "TRGAIL_CONNECT")]
    pub connect: Vec<String>,
    /// A zenoh JSON5 configuration file; --listen/--connect still override its endpoints.
    #[arg(long = "zenoh-config", value_name = "FILE")]
    pub zenoh_config: Option<PathBuf>,
    /// zenoh mode: peer, client (through a router) or router [default: the --zenoh-config
    /// file's mode, else peer].
    #[arg(long = "zenoh-mode", value_name = "MODE")]
    pub mode: Option<String>,
    /// In client mode, how long opening the session retries the --connect endpoints before it
    /// fails (a router that starts later is waited for) [default: the --zenoh-config file's
    /// `connect/timeout_ms`, else 60].
    #[arg(long, value_name = "SECONDS", value_parser = parse_seconds)]
    pub connect_timeout: Option<f64>,
    /// Run id: every key of this run lives under trgail/<run>/.
    #[arg(long = "run", value_name = "ID", default_value = "default")]
    pub run: String,
    /// Mutual TLS with the certificates in DIR (made by `trgail certs --out DIR`): this role
    /// presents its own certificate and trusts only DIR's CA. Every --listen/--connect
    /// endpoint must then be quic/HOST:PORT (TLS 1.3 over QUIC, UDP).
    #[arg(long = "tls", value_name = "DIR", env = "TRGAIL_TLS")]
    pub tls: Option<PathBuf>,
    /// Which certificate of the --tls directory to present [default: the role's own:
    /// learner, actor, discriminator, expert-stream, recorder or router].
    #[arg(long = "tls-identity", value_name = "NAME")]
    pub tls_identity: Option<String>,
    /// A session already open in this process, used instead of opening one from the settings
    /// above (see [`ZenohArgs::shared`]).
    #[arg(skip)]
    pub session: Option<zenoh::Session>,
}

impl ZenohArgs {
    /// Loopback settings for one role of an in-process run.
    pub fn loopback(run: &str, listen: Option<u16>, connect: Option<u16>) -> ZenohArgs {
        ZenohArgs {
            listen: listen.map(|p| vec![format!("tcp/127.0.0.1:{p}")]).unwrap_or_default(),
            connect: connect.map(|p| vec![format!("tcp/127.0.0.1:{p}")]).unwrap_or_default(),
            zenoh_config: None,
            mode: None,
            connect_timeout: None,
            run: run.into(),
            tls: None,
            tls_identity: None,
            session: None,
        }
    }

    /// These settings with one session opened from them (as `identity`) for every role of
    /// this process to share, as the embedded run's roles do: zenoh then delivers what they
    /// send each other inside the process, with no TCP link, no batching thread and no
    /// system call between them; other processes still reach the session on its endpoints.
    /// Each role's [`Bus`](super::Bus) on the result uses that session (and leaves it open
    /// when closed); the last one dropped closes it.
    pub fn shared(mut self, identity: &str) -> anyhow::Result<ZenohArgs> {
        self.session = Some(self.open_session(self.config(identity)?)?);
        Ok(self)
    }

    /// Opens a zenoh session with `config` (made from these flags); the error says what to
    /// check for them.
    pub(super) fn open_session(&self, config: zenoh::Config) -> anyhow::Result<zenoh::Session> {
        zenoh::open(config).wait().map_err(|e| anyhow::anyhow!("cannot open a zenoh session: {e}{}", self.open_hint()))
    }

    /// What to check when a session does not open with these flags.
    fn open_hint(&self) -> String {
        let quic_endpoint = self.connect.iter().any(|e| super::tls::is_secure(e));
        if self.connect.iter().any(|e| super::tls::tcp_tls_address(e).is_some()) {
            "; this build has no tls/ link (zenoh 1.10's is unsound under two-way traffic: \
             eclipse-zenoh/zenoh#2557): connect with quic/HOST:PORT, the same certificates over QUIC"
                .into()
        } else if self.tls.is_some() {
            "; with --tls: is the router up on that quic/ endpoint (UDP: is the port open for UDP?), \
             signed by the same CA (the same `trgail certs` directory), and does its certificate \
             name the host connected to (--san)?"
                .into()
        } else if quic_endpoint {
            "; on a quic/ endpoint: does the --zenoh-config file give a client certificate and key \
             that the router's CA signed (or pass --tls DIR)?"
                .into()
        } else if !self.connect.is_empty() {
            "; if the router uses TLS, connect with quic/HOST:PORT and --tls DIR".into()
        } else {
            String::new()
        }
    }

    /// The zenoh configuration these flags describe, for a role whose own certificate (with
    /// --tls) is `identity`'s unless --tls-identity names another.
    pub fn config(&self, identity: &str) -> anyhow::Result<zenoh::Config> {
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
        let set = |c: &mut zenoh::Config, key: &str, value: String| {
            c.insert_json5(key, &value)
                .map_err(|e| anyhow::anyhow!("zenoh config {key} = {value}: {e}"))
        };
        let mode = match &self.mode {
            Some(m) if !matches!(m.as_str(), "peer" | "client" | "router") => {
                bail!("--zenoh-mode must be peer, client or router, not {m:?}")
            }
            Some(m) => {
                set(&mut c, "mode", format!("{m:?}"))?;
                m.clone()
            }
            None if self.zenoh_config.is_some() => c.get_json("mode").ok().map_or_else(
                || "peer".to_string(),
                |m| m.trim_matches('"').to_string(),
            ),
            None => {
                set(&mut c, "mode", "\"peer\"".into())?;
                "peer".to_string()
            }
        };
        let client = mode == "client";
        let timeout = self.connect_timeout.or((self.zenoh_config.is_none() && client).then_some(DEFAULT_CONNECT_TIMEOUT_S));
        if let Some(secs) = timeout.filter(|_| client) {
            // Retry the router until the timeout instead of failing at once when it is not up.
            set(&mut c, "connect/timeout_ms", format!("{}", (secs * 1000.0).round() as i64))?;
            set(&mut c, "connect/exit_on_failure", "true".into())?;
        }
        if self.zenoh_config.is_none() {
            set(&mut c, "scouting/multicast/enabled", "false".into())?;
            // Return from `open` once the configured endpoints are connected instead of waiting
            // the scouting delay for peers learned by gossip: every such link on loopback is up
            // within milliseconds, yet zenoh 1.10 often missed its start condition, waited the
            // whole 500 ms and warned "Scouting delay elapsed" (twice per `trgail train`). The
            // roles wait for what they need themselves (snapshot queries, liveliness).
            set(&mut c, "open/return_conditions/connect_scouted", "false".into())?;
            // zenoh reassembles messages up to 1 GiB by default; nothing trgail sends is
            // larger than the codec's limit, so a peer cannot make it buffer more.
            let max = trgail_proto::MAX_BODY_BYTES + trgail_proto::PREFIX_LEN;
            set(&mut c, "transport/link/rx/max_message_size", max.to_string())?;
        }
        let tls = self.tls.is_some();
        let endpoints = |v: &[String]| -> anyhow::Result<String> {
            for e in v {
                if !e.contains('/') {
                    bail!("endpoint {e:?} needs a protocol, e.g. tcp/127.0.0.1:7447");
                }
            }
            if self.zenoh_config.is_none() || tls {
                // A config file of one's own may carry its TLS settings itself.
                super::tls::check_endpoints(v, tls)?;
            }
            serde_json::to_string(v).context("endpoints")
        };
        if let Some(dir) = &self.tls {
            super::tls::TlsFiles::in_dir(dir, self.tls_identity.as_deref().unwrap_or(identity))?.apply(&mut c)?;
        }
        if !self.listen.is_empty() {
            set(&mut c, "listen/endpoints", endpoints(&self.listen)?)?;
        } else if self.zenoh_config.is_none() && !client {
            // A peer listens on all interfaces by default: keep it on loopback.
            let scheme = if tls { super::tls::SECURE_SCHEME } else { "tcp" };
            set(&mut c, "listen/endpoints", format!(r#"["{scheme}/127.0.0.1:0"]"#))?;
        }
        if !self.connect.is_empty() {
            set(&mut c, "connect/endpoints", endpoints(&self.connect)?)?;
        }
        Ok(c)
    }
}

/// A command line's seconds: a number from 0.05 to 3600.
pub fn parse_seconds(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|_| format!("{s:?} is not a number of seconds"))?;
    if v.is_finite() && (0.05..=3600.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!("{s} is out of range: use 0.05 to 3600 seconds"))
    }
}

/// Default of `--connect-timeout`: a client waits this long for its router at start-up.
pub const DEFAULT_CONNECT_TIMEOUT_S: f64 = 60.0;

/// A free TCP port on 127.0.0.1 (for in-process runs that need a known endpoint).
pub fn free_port() -> anyhow::Result<u16> {
    let l = std::net::TcpListener::bind("127.0.0.1:0").context("find a free port on 127.0.0.1")?;
    Ok(l.local_addr()?.port())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn get(c: &zenoh::Config, key: &str) -> String {
        c.get_json(key).unwrap().trim_matches('"').to_string()
    }

    #[test]
    fn the_config_files_mode_holds_unless_a_flag_says_otherwise() {
        let file = std::env::temp_dir().join(format!("trgail-zenoh-mode-{}.json5", std::process::id()));
        std::fs::write(&file, r#"{ mode: "client", connect: { endpoints: ["tcp/127.0.0.1:7447"] } }"#).unwrap();
        let args = ZenohArgs { zenoh_config: Some(file.clone()), ..ZenohArgs::loopback("r", None, None) };
        assert_eq!(get(&args.config("learner").unwrap(), "mode"), "client");
        let args = ZenohArgs { mode: Some("peer".into()), ..args };
        assert_eq!(get(&args.config("learner").unwrap(), "mode"), "peer");
        // No file, no flag: a peer.
        assert_eq!(get(&ZenohArgs::loopback("r", None, None).config("learner").unwrap(), "mode"), "peer");
        let bad = ZenohArgs { mode: Some("leader".into()), ..ZenohArgs::loopback("r", None, None) };
        assert!(bad.config("learner").unwrap_err().to_string().contains("peer, client or router"));
        std::fs::remove_file(file).unwrap();
    }

    #[test]
    fn the_open_hint_names_what_to_check_for_the_endpoint() {
        let to = |e: &str| ZenohArgs { connect: vec![e.to_string()], ..ZenohArgs::loopback("r", None, None) };
        assert!(to("tls/10.0.0.5:7447").open_hint().contains("no tls/ link"));
        assert!(to("quic/10.0.0.5:7447").open_hint().contains("--zenoh-config file give a client certificate"));
        assert!(to("tcp/10.0.0.5:7447").open_hint().contains("connect with quic/HOST:PORT and --tls DIR"));
        let with_certs = ZenohArgs { tls: Some("certs".into()), ..to("quic/10.0.0.5:7447") };
        assert!(with_certs.open_hint().contains("open for UDP"));
    }

    #[test]
    fn a_client_waits_for_its_router() {
        let client = ZenohArgs { mode: Some("client".into()), ..ZenohArgs::loopback("r", None, Some(7447)) };
        let c = client.config("actor").unwrap();
        assert_eq!(get(&c, "connect/timeout_ms"), "60000");
        assert_eq!(get(&c, "connect/exit_on_failure"), "true");
        let quick = ZenohArgs { connect_timeout: Some(1.5), ..client };
        assert_eq!(get(&quick.config("actor").unwrap(), "connect/timeout_ms"), "1500");
    }
}
