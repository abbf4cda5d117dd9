//! The expert-stream role: demonstrations from a file (or the shipped ones) on the run's
//! expert key, served to late joiners, until stopped.

use crate::transport::{Bus, ExpertServer, ZenohArgs};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;
use trgail_actor::Task;

/// A running expert stream.
pub struct ExpertStream {
    server: ExpertServer,
    bus: Arc<Bus>,
    _watch: Option<zenoh::pubsub::Subscriber<()>>,
}

impl ExpertStream {
    /// Loads the first `trajectories` demonstrations of `task` (from `demos`, or the shipped
    /// ones), refusing a file of another task or protocol version, and publishes them. With
    /// `learner_timeout`, `stop` is set once the learner has been gone that long.
    pub fn start(
        zenoh: &ZenohArgs,
        task: Task,
        demos: Option<&Path>,
        trajectories: usize,
        learner_timeout: Option<Duration>,
        stop: Arc<AtomicBool>,
    ) -> anyhow::Result<ExpertStream> {
        let batches = crate::demos::load(demos, task, trajectories)?;
        let bus = Arc::new(Bus::open(zenoh, "expert-stream")?);
        let watch = match learner_timeout {
            Some(t) => Some(super::actor::watch_learner(&bus, t, stop)?),
            None => None,
        };
        let server = ExpertServer::start(&bus, &batches)?;
        let steps: u32 = batches.iter().map(|b| b.steps).sum();
        tracing::info!("expert stream: {} trajectories, {steps} transitions of {task}", batches.len());
        Ok(ExpertStream { server, bus, _watch: watch })
    }

    /// Trajectories served.
    pub fn trajectories(&self) -> usize {
        self.server.batches()
    }

    /// Serves until `stop` is set.
    pub fn serve(self, stop: &AtomicBool) {
        while !stop.load(Ordering::Relaxed) {
            std::thread::sleep(Duration::from_millis(50));
        }
        drop(self.server);
        if let Ok(bus) = Arc::try_unwrap(self.bus) {
            bus.close();
        }
    }
}
