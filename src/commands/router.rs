//! `trgail router`: a zenoh session in router mode (no separate zenohd needed).

use crate::cli::RouterArgs;
use crate::run::RunEnd;
use crate::transport::Bus;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Opens a router session and keeps it up.
pub fn run(args: &RouterArgs) -> anyhow::Result<()> {
    let mut z = args.zenoh.clone();
    z.mode = Some("router".into());
    if z.listen.is_empty() && z.zenoh_config.is_none() {
        z.listen = vec!["tcp/127.0.0.1:7447".into()];
    }
    let bus = Bus::open(&z, "router")?;
    eprintln!("trgail router up on {:?} (run {})", z.listen, z.run);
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
