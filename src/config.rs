//! `TrainConfig`: everything a training run needs, as one TOML file
//! (`D/config.toml` of every run, re-runnable with `--config`), with
//! command-line overrides applied on top.

use anyhow::Context;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use trgail_learner::{PpoConfig, RewardKind};

/// The algorithm to train (more come with the discriminator service).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Algo {
    /// PPO on the chosen reward, no imitation.
    Ppo,
}

/// A training run's settings. Every field has a default; a TOML file may set any subset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainConfig {
    /// Task: pusher, striker or thrower.
    pub task: String,
    /// Optional MJCF file to use instead of the embedded model.
    pub model: Option<PathBuf>,
    /// Algorithm.
    pub algo: Algo,
    /// Reward the learner optimizes: dense (shaped) or task (binary achievement).
    pub reward: RewardKind,
    /// Env steps to consume in total.
    pub steps: u64,
    /// Actor processes (threads, in the embedded run).
    pub actors: usize,
    /// Environments per actor.
    pub envs_per_actor: usize,
    /// Threads stepping each actor's environments.
    pub threads_per_actor: usize,
    /// Steps per rollout fragment (per env).
    pub fragment_steps: usize,
    /// Samples per PPO update; 0 = one fragment from every actor
    /// (actors × envs_per_actor × fragment_steps).
    pub steps_per_update: usize,
    /// Accept fragments at most this many policy versions old (0 = synchronous).
    pub max_policy_lag: u64,
    /// Checkpoint every this many updates (0 = only at the end).
    pub checkpoint_every: u64,
    /// Episodes of the deterministic evaluation of the final and best policies.
    pub eval_episodes: usize,
    /// Base seed (envs, actions, network init).
    pub seed: u64,
    /// Record all traffic of the run to `D/log.mcap` (for replay and re-scoring).
    pub record: bool,
    /// PPO hyperparameters.
    pub ppo: PpoConfig,
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            task: "pusher".into(),
            model: None,
            algo: Algo::Ppo,
            reward: RewardKind::Dense,
            steps: 1_000_000,
            actors: 2,
            envs_per_actor: 8,
            threads_per_actor: 1,
            fragment_steps: 256,
            steps_per_update: 0,
            max_policy_lag: 1,
            checkpoint_every: 10,
            eval_episodes: 100,
            seed: 0,
            record: true,
            ppo: PpoConfig::default(),
        }
    }
}

impl TrainConfig {
    /// Reads a TOML file; unknown keys are errors.
    pub fn from_file(path: &Path) -> anyhow::Result<TrainConfig> {
        let text = std::fs::read_to_string(path).with_context(|| format!("cannot read config {}", path.display()))?;
        toml::from_str(&text).map_err(|e| {
            // toml's Display spans several lines; keep the error on one.
            let line = e.span().map(|s| text[..s.start.min(text.len())].lines().count().max(1));
            let at = line.map(|l| format!(" line {l}:")).unwrap_or_default();
            anyhow::anyhow!("invalid config {}:{at} {}", path.display(), e.message().trim())
        })
    }

    /// The TOML text of this config.
    pub fn to_toml(&self) -> anyhow::Result<String> {
        toml::to_string_pretty(self).context("serialize config")
    }

    /// Samples per update, with the 0 default resolved.
    pub fn samples_per_update(&self) -> usize {
        if self.steps_per_update > 0 {
            self.steps_per_update
        } else {
            self.actors * self.envs_per_actor * self.fragment_steps
        }
    }

    /// The actors' backpressure: each update takes `per_version` fragments
    /// from every actor, and an actor may run `per_version × (max_policy_lag
    /// + 1)` fragments ahead; more would arrive too old and be dropped.
    pub fn credits(&self) -> trgail_actor::Credits {
        let per_round = (self.actors * self.envs_per_actor * self.fragment_steps).max(1);
        let k = (self.samples_per_update().div_ceil(per_round) as u64).max(1);
        trgail_actor::Credits { per_version: k, lead: k * (self.max_policy_lag + 1) }
    }

    /// Checks ranges that the types do not.
    pub fn validate(&self) -> anyhow::Result<()> {
        let task: trgail_actor::Task = self.task.parse()?;
        let _ = task;
        let positive = [
            ("actors", self.actors),
            ("envs_per_actor", self.envs_per_actor),
            ("threads_per_actor", self.threads_per_actor),
            ("fragment_steps", self.fragment_steps),
        ];
        for (name, v) in positive {
            if v == 0 {
                anyhow::bail!("{name} must be at least 1");
            }
        }
        if self.actors > 64 || self.envs_per_actor > 4096 || self.fragment_steps > 4096 {
            anyhow::bail!("actors ≤ 64, envs_per_actor ≤ 4096 and fragment_steps ≤ 4096");
        }
        if self.steps == 0 {
            anyhow::bail!("steps must be at least 1");
        }
        Ok(())
    }
}
