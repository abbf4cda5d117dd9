//! `LearnerService`: the learner loop. Accepts rollout fragments within the
//! policy-lag bound, runs a PPO update every `steps_per_update` samples,
//! publishes the new snapshot and reports metrics; checkpoints on a schedule.
//!
//! Transport-agnostic: all I/O goes through [`LearnerIo`].

use crate::{LearnerError, Ppo, UpdateMetrics};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use trgail_proto::{Header, PolicySnapshot, RolloutFragment};

/// Which reward the learner optimizes (reward composition with a
/// discriminator comes with the discriminator service).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RewardKind {
    /// The task's shaped reward (for training experts).
    Dense,
    /// The binary task-achievement reward.
    Task,
}

/// What arrives at the learner.
// A fragment moves once per arrival; boxing it would add an allocation for nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
pub enum Incoming {
    /// A decoded, validated fragment.
    Fragment(RolloutFragment),
    /// Bytes that were refused before reaching the learner (decode/validation).
    Rejected {
        /// Who sent them (key expression or sender name).
        source: String,
        /// Why.
        reason: String,
    },
}

/// The learner's transport.
pub trait LearnerIo {
    /// The next incoming item, waiting at most `timeout`.
    fn recv(&mut self, timeout: Duration) -> Option<Incoming>;
    /// A header for an outgoing message.
    fn header(&mut self) -> Header;
    /// Publishes a policy snapshot (also to late joiners).
    fn publish_snapshot(&mut self, snapshot: PolicySnapshot) -> Result<(), String>;
    /// Receives the report of every update.
    fn report(&mut self, report: &UpdateReport);
}

/// Settings of the loop (PPO's own settings live in `PpoConfig`).
#[derive(Debug, Clone)]
pub struct ServiceConfig {
    /// Samples (transitions) per PPO update.
    pub steps_per_update: usize,
    /// Stop after consuming this many env steps.
    pub total_steps: u64,
    /// Accept fragments at most this many versions old (0 = synchronous).
    pub max_policy_lag: u64,
    /// Reward to optimize.
    pub reward: RewardKind,
    /// Checkpoint every this many updates (0 = only at the end).
    pub checkpoint_every: u64,
    /// Where checkpoints go (`<dir>/latest` and `<dir>/v<version>`); None = no checkpoints.
    pub checkpoint_dir: Option<PathBuf>,
    /// Stop if no fragment arrives for this long.
    pub idle_timeout: Duration,
}

/// Version lag of the fragments used in one update.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct LagStats {
    /// Smallest lag.
    pub min: u64,
    /// Mean lag.
    pub mean: f64,
    /// Largest lag.
    pub max: u64,
}

/// Everything known after one update.
#[derive(Debug, Clone, Serialize)]
pub struct UpdateReport {
    /// Policy version after the update.
    pub version: u64,
    /// Env steps consumed so far.
    pub env_steps: u64,
    /// Seconds since the loop started.
    pub wall_s: f64,
    /// Env steps consumed per second since the start.
    pub env_steps_per_s: f64,
    /// PPO's numbers.
    pub ppo: UpdateMetrics,
    /// Version lag of the fragments used.
    pub lag: LagStats,
    /// Fragments dropped for being older than the lag bound, so far.
    pub stale_dropped: u64,
    /// Rejected inputs so far, per source.
    pub rejected: BTreeMap<String, u64>,
}

/// How the loop ended.
#[derive(Debug, Clone, Serialize)]
pub struct ServiceSummary {
    /// Final policy version.
    pub version: u64,
    /// Env steps consumed (including those of a resumed checkpoint).
    pub env_steps: u64,
    /// Env steps consumed by this run (excluding those before a resume).
    pub run_env_steps: u64,
    /// Updates run by this process.
    pub updates: u64,
    /// Wall time.
    pub wall_s: f64,
    /// Rejected inputs per source.
    pub rejected: BTreeMap<String, u64>,
    /// Stale fragments dropped.
    pub stale_dropped: u64,
    /// Whether the run stopped for lack of input.
    pub idle_stop: bool,
}

/// The learner loop around one [`Ppo`].
pub struct LearnerService {
    ppo: Ppo,
    cfg: ServiceConfig,
    rejected: BTreeMap<String, u64>,
    stale: u64,
}

impl LearnerService {
    /// A loop over `ppo` (new or resumed from a checkpoint).
    pub fn new(ppo: Ppo, cfg: ServiceConfig) -> LearnerService {
        LearnerService {
            ppo,
            cfg,
            rejected: BTreeMap::new(),
            stale: 0,
        }
    }

    /// The PPO state (for tests and final evaluation).
    pub fn ppo(&self) -> &Ppo {
        &self.ppo
    }

    /// Runs until `total_steps` are consumed, `stop` is set, or input stops.
    pub fn run(&mut self, io: &mut dyn LearnerIo, stop: &AtomicBool) -> Result<ServiceSummary, LearnerError> {
        let start = Instant::now();
        let steps_at_start = self.ppo.env_steps();
        self.publish(io)?;
        let mut pending: Vec<RolloutFragment> = Vec::new();
        let mut samples = 0usize;
        let mut updates = 0u64;
        let mut last_input = Instant::now();
        let mut idle_stop = false;
        while self.ppo.env_steps() < self.cfg.total_steps && !stop.load(Ordering::Relaxed) {
            let Some(item) = io.recv(Duration::from_millis(50)) else {
                if last_input.elapsed() > self.cfg.idle_timeout {
                    tracing::warn!("no rollout fragment for {:?}: stopping", self.cfg.idle_timeout);
                    idle_stop = true;
                    break;
                }
                continue;
            };
            last_input = Instant::now();
            let f = match item {
                Incoming::Rejected { source, reason } => {
                    self.reject(source, &reason);
                    continue;
                }
                Incoming::Fragment(f) => f,
            };
            if let Err(reason) = self.check(&f) {
                self.reject(f.header.sender.clone(), &reason);
                continue;
            }
            if self.ppo.version() - f.policy_version > self.cfg.max_policy_lag {
                self.stale += 1;
                continue;
            }
            samples += f.transitions();
            pending.push(f);
            if samples >= self.cfg.steps_per_update {
                let report = self.update(&pending, start, steps_at_start)?;
                updates += 1;
                pending.clear();
                samples = 0;
                self.publish(io)?;
                io.report(&report);
                if self.cfg.checkpoint_every > 0 && updates.is_multiple_of(self.cfg.checkpoint_every) {
                    self.checkpoint()?;
                }
            }
        }
        self.checkpoint()?;
        Ok(ServiceSummary {
            version: self.ppo.version(),
            env_steps: self.ppo.env_steps(),
            run_env_steps: self.ppo.env_steps() - steps_at_start,
            updates,
            wall_s: start.elapsed().as_secs_f64(),
            rejected: self.rejected.clone(),
            stale_dropped: self.stale,
            idle_stop,
        })
    }

    fn publish(&mut self, io: &mut dyn LearnerIo) -> Result<(), LearnerError> {
        let snap = self.ppo.snapshot(io.header())?;
        io.publish_snapshot(snap).map_err(LearnerError::Transport)
    }

    /// Shape and version checks beyond the codec's own validation.
    fn check(&self, f: &RolloutFragment) -> Result<(), String> {
        let spec = self.ppo.spec();
        if f.obs_dim != spec.obs_dim || f.act_dim != spec.act_dim {
            return Err(format!(
                "fragment dims obs {} act {} do not match the policy's obs {} act {}",
                f.obs_dim, f.act_dim, spec.obs_dim, spec.act_dim
            ));
        }
        if f.policy_version > self.ppo.version() {
            return Err(format!(
                "fragment from policy version {} but the learner is at {}",
                f.policy_version,
                self.ppo.version()
            ));
        }
        Ok(())
    }

    fn reject(&mut self, source: String, reason: &str) {
        let n = self.rejected.entry(source.clone()).or_insert(0);
        *n += 1;
        if *n == 1 {
            tracing::warn!(%source, "rejected input (further rejections from this source are counted, not logged): {reason}");
        }
    }

    fn update(&mut self, batch: &[RolloutFragment], start: Instant, steps_at_start: u64) -> Result<UpdateReport, LearnerError> {
        let version = self.ppo.version();
        let lags: Vec<u64> = batch.iter().map(|f| version - f.policy_version).collect();
        let lag = LagStats {
            min: lags.iter().copied().min().unwrap_or(0),
            mean: lags.iter().sum::<u64>() as f64 / lags.len().max(1) as f64,
            max: lags.iter().copied().max().unwrap_or(0),
        };
        let rewards: Vec<Vec<f32>> = batch
            .iter()
            .map(|f| match self.cfg.reward {
                RewardKind::Dense => f.dense_reward.clone(),
                RewardKind::Task => f.task_reward.clone(),
            })
            .collect();
        let n: usize = batch.iter().map(|f| f.transitions()).sum();
        self.ppo.add_env_steps(n as u64);
        let progress = (self.ppo.env_steps() as f64 / self.cfg.total_steps.max(1) as f64).min(1.0);
        let ppo = self.ppo.update(batch, &rewards, progress)?;
        let wall_s = start.elapsed().as_secs_f64();
        Ok(UpdateReport {
            version: self.ppo.version(),
            env_steps: self.ppo.env_steps(),
            wall_s,
            env_steps_per_s: (self.ppo.env_steps() - steps_at_start) as f64 / wall_s.max(1e-9),
            ppo,
            lag,
            stale_dropped: self.stale,
            rejected: self.rejected.clone(),
        })
    }

    fn checkpoint(&self) -> Result<(), LearnerError> {
        let Some(dir) = &self.cfg.checkpoint_dir else { return Ok(()) };
        let meta = serde_json::json!({ "reward": self.cfg.reward, "max_policy_lag": self.cfg.max_policy_lag });
        self.ppo.save_checkpoint(&dir.join("latest"), meta)
    }
}
