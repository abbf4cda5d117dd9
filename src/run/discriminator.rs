//! The discriminator role: a [`DiscService`] wired to zenoh, with its checkpoints under
//! `D/disc/`.

use crate::config::TrainConfig;
use crate::transport::{Bus, DiscLink, ZenohArgs};
use anyhow::Context;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Duration;
use trgail_actor::{TaskModel, OBS_DIM};
use trgail_discriminator::{DiscConfig, DiscService, DiscServiceConfig, DiscSummary, Discriminator};

/// The discriminator's settings from a training config.
pub fn disc_config(cfg: &TrainConfig, tm: &TaskModel) -> DiscConfig {
    DiscConfig {
        obs_dim: OBS_DIM,
        act_low: tm.ctrl_lo.iter().map(|&v| v as f32).collect(),
        act_high: tm.ctrl_hi.iter().map(|&v| v as f32).collect(),
        seed: cfg.seed.wrapping_add(7),
        settings: cfg.disc.clone(),
    }
}

/// A started discriminator: session open, subscriptions declared.
pub struct DiscRole {
    service: DiscService,
    link: DiscLink,
    _watch: Option<zenoh::pubsub::Subscriber<()>>,
    stop: Arc<AtomicBool>,
}

impl DiscRole {
    /// Opens the discriminator's session; a fresh discriminator (for the control range of `tm`,
    /// the model of `cfg.task`) or one resumed from `resume`
    /// (a checkpoint directory such as `D/disc/latest`). Checkpoints go to `run_dir/disc/`.
    /// The role stops when `stop` is set and, with `learner_timeout`, once the learner has been
    /// gone that long (the watch sets `stop`).
    pub fn start(
        cfg: &TrainConfig,
        tm: &TaskModel,
        zenoh: &ZenohArgs,
        run_dir: &Path,
        resume: Option<&Path>,
        idle_timeout: Duration,
        learner_timeout: Option<Duration>,
        stop: Arc<AtomicBool>,
    ) -> anyhow::Result<DiscRole> {
        cfg.validate()?;
        super::check_model(cfg, tm)?;
        let task = tm.task;
        let disc = match resume {
            Some(dir) => {
                let d = Discriminator::load_checkpoint(dir).with_context(|| format!("cannot resume the discriminator from {}", dir.display()))?;
                tracing::info!(version = d.version(), "discriminator resumed from {}", dir.display());
                d
            }
            None => Discriminator::new(disc_config(cfg, tm))?,
        };
        let dir = run_dir.join("disc");
        std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
        let service = DiscService::new(
            disc,
            DiscServiceConfig {
                checkpoint_every: cfg.checkpoint_every,
                checkpoint_dir: Some(dir),
                ..DiscServiceConfig::new(task.name(), &cfg.disc, idle_timeout)
            },
        );
        let bus = Arc::new(Bus::open(zenoh, "discriminator")?);
        let watch = match learner_timeout {
            Some(t) => Some(super::actor::watch_learner(&bus, t, stop.clone())?),
            None => None,
        };
        Ok(DiscRole { link: DiscLink::new(bus)?, service, _watch: watch, stop })
    }

    /// Trains until the stop flag is set or input stops; writes the final checkpoint.
    pub fn run(mut self) -> anyhow::Result<DiscSummary> {
        Ok(self.service.run(&mut self.link, &self.stop)?)
    }
}
