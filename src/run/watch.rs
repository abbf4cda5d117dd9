//! [`LearnerWatch`]: how the helper roles (actors, discriminator, expert stream, recorder)
//! learn that the run is over. The learner publishes `{"state": "finished"}` on
//! `trgail/<run>/status/learner` when its training ends, and again every second until it exits
//! ([`FinishedStatus`]): the helpers stop at once and succeed.
//! A learner that vanishes without it (its liveliness token gone for the timeout) has crashed
//! or been cut off: the helpers stop with an error, so a restart policy (docker's
//! `on-failure`) brings them back to wait for the restarted learner.

use crate::transport::Bus;
use std::collections::BTreeSet;
use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The learner's status message once its training has ended.
fn finished_status(version: u64, env_steps: u64) -> serde_json::Value {
    serde_json::json!({ "state": FINISHED, "version": version, "env_steps": env_steps })
}

/// How often [`FinishedStatus`] repeats the learner's finished status.
pub const FINISHED_REPEAT: Duration = Duration::from_secs(1);

/// The learner's finished status, published at once and again every [`FINISHED_REPEAT`]
/// until dropped (the learner holds it while it evaluates and writes its files): a watcher
/// that joins meanwhile, such as a router or helper restarted after the first message, still
/// learns that the run is over.
pub struct FinishedStatus {
    /// Dropping it ends the repeats at once.
    stop: Option<std::sync::mpsc::Sender<()>>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl FinishedStatus {
    /// Publishes the status of a training that ended at `version` after `env_steps`.
    pub fn publish(bus: Arc<Bus>, version: u64, env_steps: u64) -> FinishedStatus {
        let key = match bus.keys().status("learner") {
            Ok(key) => key,
            Err(e) => {
                tracing::warn!("the learner's status key: {e:#}; the run's end is not announced");
                return FinishedStatus { stop: None, thread: None };
            }
        };
        let status = finished_status(version, env_steps);
        bus.put_json(&key, &status);
        let (stop, stopped) = std::sync::mpsc::channel::<()>();
        let repeat = move || {
            while let Err(std::sync::mpsc::RecvTimeoutError::Timeout) = stopped.recv_timeout(FINISHED_REPEAT) {
                bus.put_json(&key, &status);
            }
        };
        let thread = std::thread::Builder::new().name("finished-status".into()).spawn(repeat);
        if let Err(e) = &thread {
            tracing::warn!("cannot start the thread repeating the finished status: {e}; it was sent once");
        }
        FinishedStatus { stop: Some(stop), thread: thread.ok() }
    }
}

impl Drop for FinishedStatus {
    fn drop(&mut self) {
        drop(self.stop.take());
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// The `state` of [`finished_status`].
const FINISHED: &str = "finished";

/// What the watch has seen of the learner.
const RUNNING: u8 = 0;
const DONE: u8 = 1;
const GONE: u8 = 2;

/// What a [`LearnerWatch`] logs when it sees a learner alive (first, or back after leaving):
/// from then on the learner's leaving counts.
pub const LEARNER_SEEN: &str = "the learner is alive";

/// A watch on the run's learner; dropping it ends the watch.
pub struct LearnerWatch {
    _alive: zenoh::pubsub::Subscriber<()>,
    _status: zenoh::pubsub::Subscriber<()>,
    state: Arc<AtomicU8>,
    timeout: Duration,
}

impl LearnerWatch {
    /// With a `timeout`, watches the learner: sets `stop` when it reports its training
    /// finished, or once, having been alive, it has been gone that long. Without, watches
    /// nothing (an in-process run stops its roles itself).
    pub fn start(bus: &Bus, timeout: Option<Duration>, stop: Arc<AtomicBool>) -> anyhow::Result<Option<LearnerWatch>> {
        let Some(timeout) = timeout else { return Ok(None) };
        let state = Arc::new(AtomicU8::new(RUNNING));
        let (done, done_stop) = (state.clone(), stop.clone());
        let status = bus.subscribe_raw(&bus.keys().status("learner")?, move |_, bytes, _| {
            let v: serde_json::Value = serde_json::from_slice(&bytes).unwrap_or_default();
            // The status repeats while the learner evaluates: act on the first.
            if v["state"] == FINISHED && done.swap(DONE, Ordering::SeqCst) != DONE {
                tracing::info!("the learner finished the run: stopping");
                done_stop.store(true, Ordering::SeqCst);
            }
        })?;
        let (alive, rx) = bus.watch_alive("learner")?;
        let gone = state.clone();
        std::thread::Builder::new().name("learner-watch".into()).spawn(move || {
            // Distinct live ids, not events: a reconnect may announce a token twice.
            let mut live = BTreeSet::new();
            let mut gone_since: Option<Instant> = None;
            while !stop.load(Ordering::Relaxed) {
                match rx.recv_timeout(Duration::from_millis(100)) {
                    Ok((id, true)) => {
                        if live.is_empty() {
                            tracing::info!(learner = %id, "{LEARNER_SEEN}");
                        }
                        live.insert(id);
                        gone_since = None;
                    }
                    Ok((id, false)) => {
                        live.remove(&id);
                        if live.is_empty() {
                            tracing::info!(learner = %id, "the learner left: stopping unless it is back within {timeout:?}");
                            gone_since = Some(Instant::now());
                        }
                    }
                    Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {}
                    Err(_) => return,
                }
                if gone_since.is_some_and(|t| t.elapsed() > timeout) && gone.load(Ordering::SeqCst) == RUNNING {
                    tracing::warn!("the learner has been gone {timeout:?} without finishing the run: stopping");
                    gone.store(GONE, Ordering::SeqCst);
                    stop.store(true, Ordering::SeqCst);
                }
            }
        })?;
        Ok(Some(LearnerWatch { _alive: alive, _status: status, state, timeout }))
    }

    /// `Err` when the learner went away without finishing the run (the role should exit
    /// with failure); `Ok` otherwise.
    pub fn outcome(&self, role: &str) -> anyhow::Result<()> {
        if self.state.load(Ordering::SeqCst) == GONE {
            anyhow::bail!(
                "the learner has been gone {:?} without finishing the run: the {role} exits with failure, \
                 so a restart policy brings it back to wait for the restarted learner",
                self.timeout
            );
        }
        Ok(())
    }
}

/// [`LearnerWatch::outcome`] of an optional watch.
pub fn outcome(watch: &Option<LearnerWatch>, role: &str) -> anyhow::Result<()> {
    watch.as_ref().map_or(Ok(()), |w| w.outcome(role))
}

/// Whether a run is over as infrastructure sees it (`trgail router --until-run-ends`): its
/// learner reported the training finished and then left (its process ended), or left
/// [`RUN_END_GRACE`] after reporting it.
pub struct RunEnd {
    _alive: zenoh::pubsub::Subscriber<()>,
    _status: zenoh::pubsub::Subscriber<()>,
    finished_at: Arc<std::sync::Mutex<Option<Instant>>>,
    live: Arc<std::sync::Mutex<BTreeSet<String>>>,
}

/// How long [`RunEnd`] waits for a finished learner to leave (its final evaluation).
pub const RUN_END_GRACE: Duration = Duration::from_secs(120);

impl RunEnd {
    /// Watches the learner of `bus`'s run.
    pub fn watch(bus: &Bus) -> anyhow::Result<RunEnd> {
        let finished_at = Arc::new(std::sync::Mutex::new(None));
        let at = finished_at.clone();
        let status = bus.subscribe_raw(&bus.keys().status("learner")?, move |_, bytes, _| {
            let v: serde_json::Value = serde_json::from_slice(&bytes).unwrap_or_default();
            if v["state"] == FINISHED {
                at.lock().unwrap_or_else(|e| e.into_inner()).get_or_insert_with(Instant::now);
            }
        })?;
        let live = Arc::new(std::sync::Mutex::new(BTreeSet::new()));
        let (alive, rx) = bus.watch_alive("learner")?;
        let set = live.clone();
        std::thread::Builder::new().name("run-end".into()).spawn(move || {
            for (id, up) in rx {
                let mut s = set.lock().unwrap_or_else(|e| e.into_inner());
                if up {
                    s.insert(id);
                } else {
                    s.remove(&id);
                }
            }
        })?;
        Ok(RunEnd { _alive: alive, _status: status, finished_at, live })
    }

    /// Whether the run is over.
    pub fn over(&self) -> bool {
        let finished = *self.finished_at.lock().unwrap_or_else(|e| e.into_inner());
        finished.is_some_and(|t| self.live.lock().unwrap_or_else(|e| e.into_inner()).is_empty() || t.elapsed() > RUN_END_GRACE)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::transport::ZenohArgs;

    /// A helper that starts watching after the learner's first finished status (a restart)
    /// still stops, on a repeat, and succeeds.
    #[test]
    fn a_watcher_that_joins_after_the_finished_status_still_stops() {
        let args = ZenohArgs::loopback("finished-late", None, None).shared("learner").unwrap();
        let learner = Arc::new(Bus::open(&args, "learner").unwrap());
        let finished = FinishedStatus::publish(learner, 7, 1_000);
        std::thread::sleep(Duration::from_millis(300));
        let helper = Bus::open(&args, "recorder").unwrap();
        let stop = Arc::new(AtomicBool::new(false));
        let watch = LearnerWatch::start(&helper, Some(Duration::from_secs(60)), stop.clone()).unwrap().unwrap();
        let t = Instant::now();
        while !stop.load(Ordering::SeqCst) {
            assert!(t.elapsed() < 3 * FINISHED_REPEAT, "no finished status within {:?}", t.elapsed());
            std::thread::sleep(Duration::from_millis(20));
        }
        watch.outcome("recorder").unwrap();
        drop(finished);
    }

    /// A learner not yet seen does not count as gone (a helper started first waits for it);
    /// one seen and then gone unfinished for the timeout stops the watch with failure.
    #[test]
    fn a_learner_gone_unfinished_fails_the_watch_only_once_seen() {
        let port = crate::transport::free_port().unwrap();
        let learner = Bus::open(&ZenohArgs::loopback("gone-unfinished", Some(port), None), "learner").unwrap();
        let helper = Bus::open(&ZenohArgs::loopback("gone-unfinished", None, Some(port)), "actor").unwrap();
        let stop = Arc::new(AtomicBool::new(false));
        let timeout = Duration::from_millis(300);
        let watch = LearnerWatch::start(&helper, Some(timeout), stop.clone()).unwrap().unwrap();
        std::thread::sleep(4 * timeout);
        assert!(!stop.load(Ordering::SeqCst), "stopped for a learner it never saw");
        let token = learner.alive_token("learner").unwrap();
        std::thread::sleep(4 * timeout);
        assert!(!stop.load(Ordering::SeqCst), "stopped while the learner was alive");
        drop(token);
        let t = Instant::now();
        while !stop.load(Ordering::SeqCst) {
            assert!(t.elapsed() < Duration::from_secs(10), "still watching {:?} after the learner left", t.elapsed());
            std::thread::sleep(Duration::from_millis(20));
        }
        assert!(t.elapsed() >= timeout, "stopped before the timeout: {:?}", t.elapsed());
        let err = watch.outcome("actor").unwrap_err().to_string();
        assert!(err.contains("without finishing the run"), "{err}");
    }
}
