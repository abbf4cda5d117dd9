//! The expert-stream role: the run's demonstrations (its `demos` file, or the shipped ones)
//! on the run's expert key, served to late joiners, until stopped.

use super::watch::{outcome, LearnerWatch};
use super::{Role, RunContext};
use crate::transport::{Bus, ExpertServer, ZenohArgs};
use serde::Serialize;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// A running expert stream.
pub struct ExpertStream {
    server: ExpertServer,
    bus: Arc<Bus>,
    learner_timeout: Option<Duration>,
}

/// What an expert stream served.
#[derive(Debug, Clone, Serialize)]
pub struct ExpertSummary {
    /// Trajectories served.
    pub trajectories: usize,
}

impl ExpertStream {
    /// Loads the first `trajectories` demonstrations of `ctx`'s task (from its `demos` file,
    /// or the shipped ones), refusing a file of another task or protocol version, and
    /// publishes them.
    pub fn start(ctx: &RunContext, zenoh: &ZenohArgs) -> anyhow::Result<ExpertStream> {
        let task = ctx.tm.task;
        let batches = ctx.demos()?;
        let bus = Arc::new(Bus::open(zenoh, "expert-stream")?);
        let server = ExpertServer::start(&bus, &batches)?;
        let steps: u32 = batches.iter().map(|b| b.steps).sum();
        tracing::info!("expert stream: {} trajectories, {steps} transitions of {task}", batches.len());
        Ok(ExpertStream { server, bus, learner_timeout: ctx.timeouts.learner })
    }

    /// Trajectories served.
    pub fn trajectories(&self) -> usize {
        self.server.batches()
    }
}

impl Role for ExpertStream {
    type Summary = ExpertSummary;

    /// Serves until `stop` is set (or, with a learner timeout, the learner finishes or, an
    /// error, is gone).
    fn run(self, stop: Arc<AtomicBool>) -> anyhow::Result<ExpertSummary> {
        let watch = LearnerWatch::start(&self.bus, self.learner_timeout, stop.clone())?;
        while !stop.load(Ordering::Relaxed) {
            std::thread::sleep(Duration::from_millis(50));
        }
        let summary = ExpertSummary { trajectories: self.trajectories() };
        drop(self.server);
        if let Ok(bus) = Arc::try_unwrap(self.bus) {
            bus.close();
        }
        outcome(&watch, "expert stream")?;
        Ok(summary)
    }
}
