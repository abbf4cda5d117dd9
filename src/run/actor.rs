//! The actor role: a `RolloutWorker` over the run's environments, wired to zenoh.

use super::{Role, RunContext};
use crate::transport::{actor_links, Bus, PolicyInbox, RolloutOutbox, ZenohArgs};
use super::watch::{outcome, LearnerWatch};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Duration;
use trgail_actor::{env_seed, Credits, RolloutWorker, WorkerConfig, WorkerStats};

/// How long a standalone actor waits for a newer snapshot before it takes its last fragment
/// as lost and sends another ([`WorkerConfig::credit_timeout`]).
pub const CREDIT_TIMEOUT: Duration = Duration::from_secs(2);

/// Where one actor stands in its run.
#[derive(Debug, Clone, PartialEq)]
pub struct ActorPlacement {
    /// Its id, unique within the run (its key is `trgail/<run>/rollout/<id>`).
    pub id: String,
    /// Its index: its environments are seeded `env_seed(seed, 1000 + index)`.
    pub index: usize,
    /// How far it may run ahead of the learner (`None`: never waits).
    pub backpressure: Option<Credits>,
    /// Stop after this many fragments (`None`: until stopped).
    pub max_fragments: Option<u64>,
}

impl ActorPlacement {
    /// The `index`-th actor of an in-process run of `ctx`: id `actor-<index>`, the run's
    /// backpressure ([`TrainConfig::credits`](crate::config::TrainConfig::credits)).
    pub fn embedded(ctx: &RunContext, index: usize) -> ActorPlacement {
        ActorPlacement {
            id: format!("actor-{index}"),
            index,
            backpressure: Some(ctx.cfg.credits()),
            max_fragments: None,
        }
    }

    /// A seed index for an actor known only by its id: a stable hash of the id (FNV-1a),
    /// so distinct ids get distinct environments.
    pub fn index_of_id(id: &str) -> usize {
        let h = id.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3));
        (h % (1 << 20)) as usize
    }
}

/// A started actor: session open, policy subscription declared, environments built.
pub struct ActorRole {
    id: String,
    bus: Arc<Bus>,
    inbox: PolicyInbox,
    outbox: RolloutOutbox,
    worker: RolloutWorker,
    learner_timeout: Option<Duration>,
}

impl ActorRole {
    /// Opens the actor's session and builds its `envs_per_actor` environments of `ctx`'s task.
    pub fn start(ctx: &RunContext, zenoh: &ZenohArgs, placement: ActorPlacement) -> anyhow::Result<ActorRole> {
        let cfg = &ctx.cfg;
        let worker = WorkerConfig {
            n_envs: cfg.envs_per_actor,
            threads: cfg.threads_per_actor,
            fragment_steps: cfg.fragment_steps,
            seed: env_seed(cfg.seed, 1000 + placement.index),
            backpressure: placement.backpressure,
            max_fragments: placement.max_fragments,
            // Across processes a fragment can be lost (a router or learner restarting).
            credit_timeout: ctx.timeouts.learner.map(|_| CREDIT_TIMEOUT),
            starts: ctx.start_pool()?,
            noise_correlation: cfg.noise_correlation,
        };
        let bus = Arc::new(Bus::open_as(zenoh, "actor", &placement.id)?);
        let (inbox, outbox) = actor_links(bus.clone())?;
        Ok(ActorRole {
            id: placement.id,
            bus,
            inbox,
            outbox,
            worker: RolloutWorker::new(ctx.tm.clone(), worker)?,
            learner_timeout: ctx.timeouts.learner,
        })
    }
}

impl Role for ActorRole {
    type Summary = WorkerStats;

    /// Steps and publishes until `stop` is set, `max_fragments` are sent, the learner
    /// finishes, or (an error) the learner has been gone `learner_timeout` after being seen.
    fn run(mut self, stop: Arc<AtomicBool>) -> anyhow::Result<WorkerStats> {
        let watch = LearnerWatch::start(&self.bus, self.learner_timeout, stop.clone())?;
        let stats = self
            .worker
            .run(&mut self.inbox, &mut self.outbox, &stop)
            .map_err(|e| anyhow::anyhow!("actor {}: {e}", self.id))?;
        drop(self.inbox);
        drop(self.outbox);
        if let Ok(bus) = Arc::try_unwrap(self.bus) {
            bus.close();
        }
        outcome(&watch, "actor")?;
        Ok(stats)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_give_stable_distinct_indices() {
        let a = ActorPlacement::index_of_id("actor-a");
        assert_eq!(a, ActorPlacement::index_of_id("actor-a"));
        assert_ne!(a, ActorPlacement::index_of_id("actor-b"));
        assert!(a < 1 << 20);
    }
}
