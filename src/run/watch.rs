//! [`watch_learner`]: how the helper roles (actors, discriminator, expert stream) notice that
//! the learner they served is gone (its liveliness token), and stop.

use crate::transport::Bus;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// With a `timeout`, sets `stop` once the learner, having been alive, is gone that long (keep
/// the returned subscription as long as the watch should last); without, watches nothing.
pub fn watch_learner(
    bus: &Bus,
    timeout: Option<Duration>,
    stop: Arc<AtomicBool>,
) -> anyhow::Result<Option<zenoh::pubsub::Subscriber<()>>> {
    let Some(timeout) = timeout else { return Ok(None) };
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
    Ok(Some(sub))
}

