//! [`Role`]: the run/join half of every role's start/run/join shape, and the threads
//! ([`spawn`], [`Running`]) an in-process run puts roles on.

use serde::Serialize;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::thread::JoinHandle;

/// A started role: its session is open and its subscriptions declared.
pub trait Role: Send + 'static {
    /// What the role reports when it ends (a part of the run's summary.json).
    type Summary: Serialize;

    /// Works until `stop` is set or the role's own end (a step budget, an idle timeout, the
    /// learner gone), then closes its session and returns its summary.
    fn run(self, stop: Arc<AtomicBool>) -> anyhow::Result<Self::Summary>;
}

/// A role running on its own thread.
pub struct Running {
    name: String,
    handle: JoinHandle<anyhow::Result<serde_json::Value>>,
}

/// Runs `role` on a thread named `name` until `stop` is set (or its own end); an object
/// summary gets the thread's CPU seconds as `cpu_s` and its
/// [counts](super::counters) as `counters`.
pub fn spawn<R: Role>(name: &str, role: R, stop: Arc<AtomicBool>) -> anyhow::Result<Running> {
    let handle = std::thread::Builder::new().name(name.to_string()).spawn(move || {
        let start = super::cpu::ThreadStart::now();
        let summary = role.run(stop)?;
        Ok(start.annotate(serde_json::to_value(summary)?))
    })?;
    Ok(Running { name: name.to_string(), handle })
}

impl Running {
    /// The role's name (its thread's).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Waits for the role to end: its summary, or why it failed (a panic included).
    pub fn join(self) -> anyhow::Result<serde_json::Value> {
        match self.handle.join() {
            Ok(r) => r,
            Err(_) => Err(anyhow::anyhow!("the {} thread panicked", self.name)),
        }
    }
}

/// Joins every role: `(name, summary)` of those that ended well; a failed role is logged
/// (with its error) and left out, so one broken helper does not lose the run's results.
pub fn join_all(roles: Vec<Running>) -> Vec<(String, serde_json::Value)> {
    let mut out = Vec::with_capacity(roles.len());
    for r in roles {
        let name = r.name.clone();
        match r.join() {
            Ok(v) => out.push((name, v)),
            Err(e) => tracing::warn!(role = %name, "role failed: {e:#}"),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::Ordering;

    struct Counter;

    impl Role for Counter {
        type Summary = u32;
        fn run(self, stop: Arc<AtomicBool>) -> anyhow::Result<u32> {
            let mut n = 0;
            while !stop.load(Ordering::Relaxed) {
                n += 1;
                std::thread::sleep(std::time::Duration::from_millis(1));
            }
            Ok(n)
        }
    }

    struct Failing;

    impl Role for Failing {
        type Summary = ();
        fn run(self, _stop: Arc<AtomicBool>) -> anyhow::Result<()> {
            anyhow::bail!("no session")
        }
    }

    #[test]
    fn roles_run_until_stopped_and_failures_are_left_out() {
        let stop = Arc::new(AtomicBool::new(false));
        let a = spawn("counter", Counter, stop.clone()).unwrap();
        let b = spawn("failing", Failing, stop.clone()).unwrap();
        assert_eq!(a.name(), "counter");
        std::thread::sleep(std::time::Duration::from_millis(20));
        stop.store(true, Ordering::Relaxed);
        let joined = join_all(vec![a, b]);
        assert_eq!(joined.len(), 1);
        assert_eq!(joined[0].0, "counter");
        assert!(joined[0].1.as_u64().unwrap() > 0);
    }
}
