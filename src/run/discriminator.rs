//! The discriminator role: a [`DiscService`] wired to zenoh, with its checkpoints under
//! `D/disc/`.

use super::watch::{outcome, LearnerWatch};
use super::{Role, RunContext};
use crate::config::TrainConfig;
use crate::transport::{Bus, DiscLink, ZenohArgs};
use anyhow::Context;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Duration;
use trgail_actor::{TaskModel, OBS_DIM};
use trgail_discriminator::{DiscConfig, DiscService, DiscServiceConfig, DiscSummary, Discriminator, RunPace};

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
    bus: Arc<Bus>,
    learner_timeout: Option<Duration>,
}

impl DiscRole {
    /// Opens the discriminator's session; a fresh discriminator (for the control range of
    /// `ctx`'s task model) or one resumed from `resume` (a checkpoint directory such as
    /// `D/disc/latest`). Checkpoints go to `D/disc/`.
    pub fn start(ctx: &RunContext, zenoh: &ZenohArgs, resume: Option<&Path>) -> anyhow::Result<DiscRole> {
        let (cfg, tm) = (&ctx.cfg, &ctx.tm);
        let disc = match resume {
            Some(dir) => {
                let d = Discriminator::load_checkpoint(dir).with_context(|| format!("cannot resume the discriminator from {}", dir.display()))?;
                tracing::info!(version = d.version(), "discriminator resumed from {}", dir.display());
                d
            }
            None => Discriminator::new(disc_config(cfg, tm))?,
        };
        let pace = RunPace { samples_per_update: cfg.samples_per_update(), total_steps: cfg.steps };
        let dir = ctx.run_dir.join("disc");
        std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
        let service = DiscService::new(
            disc,
            DiscServiceConfig {
                checkpoint_every: cfg.checkpoint_every,
                checkpoint_dir: Some(dir),
                ..DiscServiceConfig::new(tm.task.name(), &cfg.disc, pace, ctx.timeouts.idle)
            },
        );
        let bus = Arc::new(Bus::open(zenoh, "discriminator")?);
        Ok(DiscRole { link: DiscLink::new(bus.clone())?, bus, service, learner_timeout: ctx.timeouts.learner })
    }
}

impl Role for DiscRole {
    type Summary = DiscSummary;

    /// Trains until `stop` is set, input stops, or (with a learner timeout) the learner
    /// finishes or, an error, is gone; writes the final checkpoint.
    fn run(mut self, stop: Arc<AtomicBool>) -> anyhow::Result<DiscSummary> {
        let watch = LearnerWatch::start(&self.bus, self.learner_timeout, stop.clone())?;
        let summary = self.service.run(&mut self.link, &stop)?;
        outcome(&watch, "discriminator")?;
        Ok(summary)
    }
}
