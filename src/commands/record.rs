//! `trgail record`: writes every sample of a run to an MCAP log until
//! SIGINT/SIGTERM (or `--seconds`), then finishes the file with its summary.

use crate::cli::RecordArgs;
use crate::run::recorder::RecorderRole;
use crate::run::Role;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Sets `stop` on the first SIGINT or SIGTERM (a small tokio runtime on its own thread).
pub fn stop_on_signals(stop: Arc<AtomicBool>) -> anyhow::Result<()> {
    let rt = tokio::runtime::Builder::new_current_thread().enable_all().build()?;
    std::thread::Builder::new().name("signals".into()).spawn(move || {
        rt.block_on(async move {
            #[cfg(unix)]
            {
                use tokio::signal::unix::{signal, SignalKind};
                let (Ok(mut int), Ok(mut term)) = (signal(SignalKind::interrupt()), signal(SignalKind::terminate())) else {
                    tracing::warn!("cannot install signal handlers");
                    return;
                };
                tokio::select! {
                    _ = int.recv() => {}
                    _ = term.recv() => {}
                }
            }
            #[cfg(not(unix))]
            {
                let _ = tokio::signal::ctrl_c().await;
            }
            stop.store(true, Ordering::SeqCst);
        })
    })?;
    Ok(())
}

/// Runs the recorder.
pub fn run(args: &RecordArgs) -> anyhow::Result<()> {
    let stop = Arc::new(AtomicBool::new(false));
    stop_on_signals(stop.clone())?;
    let mut recorder = RecorderRole::start(&args.zenoh, &args.out, None)?;
    eprintln!("recording trgail/{}/** to {}", args.zenoh.run, recorder.file().display());
    recorder.deadline = args.seconds.map(std::time::Duration::from_secs_f64);
    recorder.learner_timeout = args.learner_timeout.map(std::time::Duration::from_secs_f64);
    let stats = recorder.run(stop)?;
    println!("{}", serde_json::to_string(&stats)?);
    Ok(())
}
