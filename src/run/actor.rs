//! The actor role: a `RolloutWorker` wired to zenoh.

use crate::transport::{actor_links, Bus, ZenohArgs};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use trgail_actor::{RolloutWorker, TaskModel, WorkerConfig, WorkerStats};

/// Runs one actor until `stop` is set, `max_fragments` are sent, or (with
/// `learner_timeout`) the learner has been gone that long after being seen.
pub fn run(
    id: &str,
    tm: Arc<TaskModel>,
    cfg: WorkerConfig,
    zenoh: &ZenohArgs,
    learner_timeout: Option<Duration>,
    stop: Arc<AtomicBool>,
) -> anyhow::Result<WorkerStats> {
    let bus = Arc::new(Bus::open(zenoh, id)?);
    let (mut inbox, mut outbox) = actor_links(bus.clone())?;
    let _watch = match learner_timeout {
        Some(t) => Some(watch_learner(&bus, t, stop.clone())?),
        None => None,
    };
    let mut worker = RolloutWorker::new(tm, cfg)?;
    let stats = worker.run(&mut inbox, &mut outbox, &stop)?;
    drop(inbox);
    drop(outbox);
    if let Ok(bus) = Arc::try_unwrap(bus) {
        bus.close();
    }
    Ok(stats)
}

/// Sets `stop` once the learner, having been alive, is gone for `timeout`.
pub fn watch_learner(bus: &Bus, timeout: Duration, stop: Arc<AtomicBool>) -> anyhow::Result<zenoh::pubsub::Subscriber<()>> {
    let (sub, rx) = bus.watch_alive("learner")?;
    std::thread::Builder::new().name("learner-watch".into()).spawn(move || {
        let mut alive = 0i64;
        let mut gone_since: Option<Instant> = None;
        while !stop.load(Ordering::Relaxed) {
            match rx.recv_timeout(Duration::from_millis(100)) {
                Ok((_, true)) => {
                    alive += 1;
                    gone_since = None;
                }
                Ok((_, false)) => {
                    alive -= 1;
                    if alive <= 0 {
                        gone_since = Some(Instant::now());
                    }
                }
                Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {}
                Err(_) => return,
            }
            if gone_since.is_some_and(|t| t.elapsed() > timeout) {
                tracing::info!("the learner is gone: stopping");
                stop.store(true, Ordering::Relaxed);
            }
        }
    })?;
    Ok(sub)
}
