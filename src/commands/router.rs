//! `trgail router`: a zenoh session in router mode (no separate zenohd needed).

use crate::cli::RouterArgs;
use crate::run::RunEnd;
use crate::transport::Bus;
use anyhow::Context;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Opens a router session and keeps it up.
pub fn run(args: &RouterArgs) -> anyhow::Result<()> {
    let mut z = args.zenoh.clone();
    z.mode = Some("router".into());
    if z.listen.is_empty() && z.zenoh_config.is_none() {
        let proto = if z.tls.is_some() { crate::transport::tls::SECURE_SCHEME } else { "tcp" };
        z.listen = vec![format!("{proto}/127.0.0.1:7447")];
    }
    let mut config = z.config("router")?;
    if let Some(file) = &args.acl {
        anyhow::ensure!(
            z.tls.is_some(),
            "--acl needs --tls: its subjects are the common names of the peers' certificates"
        );
        let text = std::fs::read_to_string(file).with_context(|| format!("read the access-control file {}", file.display()))?;
        config
            .insert_json5("access_control", &text)
            .map_err(|e| anyhow::anyhow!("{} is not a zenoh access_control object: {e}", file.display()))?;
        anyhow::ensure!(
            config.get_json("access_control/enabled").is_ok_and(|v| v == "true"),
            "{} does not set `enabled: true`: nothing would be enforced",
            file.display()
        );
    }
    let bus = Bus::with_config(&z, config, "router")?;
    let security = match (&z.tls, &args.acl) {
        (Some(dir), Some(acl)) => format!("mutual TLS with {}, access control {}", dir.display(), acl.display()),
        (Some(dir), None) => format!("mutual TLS with {}, no access control", dir.display()),
        _ => "no TLS".to_string(),
    };
    eprintln!("trgail router up on {:?} (run {}; {security})", z.listen, z.run);
    let stop = Arc::new(AtomicBool::new(false));
    super::record::stop_on_signals(stop.clone())?;
    let end = args.until_run_ends.then(|| RunEnd::watch(&bus)).transpose()?;
    let start = Instant::now();
    while args.seconds.is_none_or(|s| start.elapsed().as_secs_f64() < s) && !stop.load(Ordering::Relaxed) {
        if end.as_ref().is_some_and(RunEnd::over) {
            eprintln!("run {} is over: the router stops", z.run);
            break;
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    drop(end);
    bus.close();
    Ok(())
}
