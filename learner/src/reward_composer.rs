//! [`RewardComposer`]: the reward the learner optimizes for one batch of fragments,
//! `w_task·r_task + w_il(t)·clip(ψ(D(s, a)))`, with D the latest discriminator snapshot at
//! update time, and the statistics of both parts for the metrics.
//!
//! The task-success rate that drives the adaptive schedule is tracked here too, per
//! (sender, environment) stream across fragment boundaries: an episode is a success when its
//! task reward was ever positive.

use std::collections::{HashMap, VecDeque};

use serde::{Deserialize, Serialize};
use trgail_nets::DiscScorer;
use trgail_proto::{DiscriminatorSnapshot, RolloutFragment};

use crate::error::LearnerError;
use crate::reward::{compose, IlSchedule, Psi, RewardKind};

/// Finished episodes the success rate is computed over.
pub const SUCCESS_WINDOW: usize = 100;

/// The reward's mix as a run sets it: the `[imitation]` section of a run config. The
/// algorithm decides which weights apply (gail drops `w_task`, ppo drops `w_il`): see
/// [`RewardConfig::new`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RewardSettings {
    /// Weight of the task reward (forced to 0 by `algo = "gail"`).
    pub w_task: f64,
    /// Weight of the imitation reward ψ(D) (forced to 0 by `ppo` and `bc+ppo`). The default,
    /// 0.1, makes one step of task achievement worth the largest imitation penalty (ψ clipped
    /// at −10): before the first success the reward is all imitation (and PPO's reward
    /// scaling removes its scale), after it the task decides. With the paper's 1 : 1, log D
    /// (−2 to −6 per step once D wins) drowned the 0/1 task reward on Striker (see the
    /// README's results).
    pub w_il: f64,
    /// ψ: `log-d` (the paper's), `neg-log-1m-d` or `logit`.
    pub psi: Psi,
    /// ψ is clipped to `[clip[0], clip[1]]`.
    pub clip: [f64; 2],
    /// How `w_il` changes: `constant`, `linear:END` or `adaptive`.
    pub schedule: IlSchedule,
}

impl Default for RewardSettings {
    fn default() -> Self {
        RewardSettings {
            w_task: 1.0,
            w_il: 0.1,
            psi: Psi::LogD,
            clip: [-10.0, 10.0],
            schedule: IlSchedule::Constant,
        }
    }
}

impl RewardSettings {
    /// Checks the weights (finite, ≥ 0) and the clip (finite, low < high).
    pub fn validate(&self) -> Result<(), LearnerError> {
        let bad = |field: &'static str, reason: &str| {
            Err(LearnerError::Config { field, reason: reason.to_string() })
        };
        for (field, w) in [("imitation.w_task", self.w_task), ("imitation.w_il", self.w_il)] {
            if !(w.is_finite() && w >= 0.0) {
                return bad(field, "must be finite and >= 0");
            }
        }
        let [lo, hi] = self.clip;
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return bad("imitation.clip", "must be two finite numbers, low < high");
        }
        Ok(())
    }
}

/// How the learner's reward is made.
#[derive(Debug, Clone, PartialEq)]
pub struct RewardConfig {
    /// The environment reward used as `r_task`.
    pub base: RewardKind,
    /// Weight of the task reward.
    pub w_task: f64,
    /// Weight of the imitation reward at the start of the run (see `schedule`).
    pub w_il: f64,
    /// ψ of the discriminator's logit.
    pub psi: Psi,
    /// ψ is clipped to this range.
    pub clip: (f64, f64),
    /// How `w_il` changes over the run.
    pub schedule: IlSchedule,
}

impl RewardConfig {
    /// `base` as `r_task` with the weights `w_task`, `w_il` (what the algorithm makes of
    /// `settings`' weights) and `settings`' ψ, clip and schedule.
    pub fn new(base: RewardKind, settings: &RewardSettings, w_task: f64, w_il: f64) -> RewardConfig {
        RewardConfig {
            base,
            w_task,
            w_il,
            psi: settings.psi,
            clip: (settings.clip[0], settings.clip[1]),
            schedule: settings.schedule,
        }
    }

    /// `r_task` alone (PPO on the task or the dense reward).
    pub fn env_only(base: RewardKind) -> RewardConfig {
        RewardConfig::new(base, &RewardSettings::default(), 1.0, 0.0)
    }

    /// Whether a discriminator is ever needed: some part of the run has `w_il > 0`.
    pub fn uses_discriminator(&self) -> bool {
        let end = match self.schedule {
            IlSchedule::Linear { end } => end,
            _ => 0.0,
        };
        self.w_il > 0.0 || end > 0.0
    }
}

/// The reward statistics of one update (means per transition).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct RewardStats {
    /// Mean of `w_task · r_task`.
    pub task: f64,
    /// Mean of `w_il · clip(ψ(D))` (0 without a discriminator).
    pub il: f64,
    /// The imitation weight used.
    pub w_il: f64,
    /// Mean D(s, a) of the batch (NaN without a discriminator).
    pub d_mean: f64,
    /// Fraction of the batch's transitions whose ψ(D) lies at or beyond the clip (either
    /// end): their imitation reward is a constant, with no gradient for the policy (NaN
    /// without a discriminator).
    pub clip_frac: f64,
    /// Share of the last [`SUCCESS_WINDOW`] finished episodes with a positive score.
    pub success_rate: f64,
    /// Version of the discriminator snapshot used (None: none used).
    pub disc_version: Option<u64>,
}

/// Rolling task success per (sender, env) stream.
#[derive(Debug, Default)]
struct SuccessTracker {
    running: HashMap<(String, usize), bool>,
    window: VecDeque<bool>,
}

impl SuccessTracker {
    fn observe(&mut self, f: &RolloutFragment) {
        let n = f.n_envs as usize;
        for (i, &r) in f.task_reward.iter().enumerate() {
            let key = (f.header.sender.clone(), i % n);
            let hit = self.running.entry(key.clone()).or_insert(false);
            *hit |= r > 0.0;
            let ended = f.terminated.get(i).copied().unwrap_or(false) || f.truncated.get(i).copied().unwrap_or(false);
            if ended {
                let success = std::mem::take(hit);
                if self.window.len() == SUCCESS_WINDOW {
                    self.window.pop_front();
                }
                self.window.push_back(success);
            }
        }
    }

    fn rate(&self) -> f64 {
        if self.window.is_empty() {
            return 0.0;
        }
        self.window.iter().filter(|&&s| s).count() as f64 / self.window.len() as f64
    }
}

/// Turns fragments into the rewards PPO optimizes.
#[derive(Debug)]
pub struct RewardComposer {
    cfg: RewardConfig,
    scorer: Option<DiscScorer>,
    success: SuccessTracker,
}

impl RewardComposer {
    /// A composer without a discriminator yet.
    pub fn new(cfg: RewardConfig) -> RewardComposer {
        RewardComposer { cfg, scorer: None, success: SuccessTracker::default() }
    }

    /// The configuration.
    pub fn config(&self) -> &RewardConfig {
        &self.cfg
    }

    /// Takes a discriminator snapshot if it is newer than the one held; a snapshot that does
    /// not load (or does not fit `obs_dim`/`act_dim`) is refused and the old one kept.
    pub fn offer(&mut self, snap: &DiscriminatorSnapshot, obs_dim: u32, act_dim: u32) -> Result<bool, LearnerError> {
        if self.scorer.as_ref().is_some_and(|s| s.version() >= snap.version) {
            return Ok(false);
        }
        if snap.obs_dim != obs_dim || snap.act_dim != act_dim {
            return Err(LearnerError::DiscriminatorDims {
                disc_obs: snap.obs_dim,
                disc_act: snap.act_dim,
                obs: obs_dim,
                act: act_dim,
            });
        }
        let scorer = DiscScorer::from_snapshot(snap).map_err(LearnerError::Discriminator)?;
        self.scorer = Some(scorer);
        Ok(true)
    }

    /// Whether the next update can be composed: a discriminator is held or not needed.
    pub fn ready(&self) -> bool {
        self.scorer.is_some() || !self.cfg.uses_discriminator()
    }

    /// The rewards of each fragment at `progress` (0..1) of the run, and their statistics.
    /// Also feeds the success tracker.
    pub fn rewards(&mut self, batch: &[RolloutFragment], progress: f64) -> Result<(Vec<Vec<f32>>, RewardStats), LearnerError> {
        for f in batch {
            self.success.observe(f);
        }
        let cfg = &self.cfg;
        let success_rate = self.success.rate();
        let w_il = if cfg.uses_discriminator() { cfg.schedule.weight(cfg.w_il, progress, success_rate).max(0.0) } else { 0.0 };
        let scorer = if w_il > 0.0 {
            Some(self.scorer.as_ref().ok_or(LearnerError::NoDiscriminator)?)
        } else {
            None
        };
        let (mut task_sum, mut il_sum, mut d_sum, mut n) = (0.0f64, 0.0f64, 0.0f64, 0usize);
        let mut clipped = 0usize;
        let (lo, hi) = cfg.clip;
        let mut out = Vec::with_capacity(batch.len());
        for f in batch {
            let r_task = match cfg.base {
                RewardKind::Dense => &f.dense_reward,
                RewardKind::Task => &f.task_reward,
            };
            let logits = match scorer {
                Some(s) => s.logits(&f.obs, &f.action).map_err(LearnerError::Discriminator)?,
                None => Vec::new(),
            };
            let mut rewards = Vec::with_capacity(r_task.len());
            for (i, &r) in r_task.iter().enumerate() {
                // Without a scorer w_il is 0, so the imitation part is 0 whatever the logit.
                let logit = logits.get(i).copied().map_or(0.0, f64::from);
                if scorer.is_some() {
                    d_sum += 1.0 / (1.0 + (-logit).exp());
                    let psi = cfg.psi.of_logit(logit);
                    clipped += usize::from(psi <= lo || psi >= hi);
                }
                let parts = compose(f64::from(r), logit, cfg.w_task, w_il, cfg.psi, cfg.clip);
                task_sum += parts.task;
                il_sum += parts.il;
                rewards.push(parts.total() as f32);
            }
            n += rewards.len();
            out.push(rewards);
        }
        let mean = |s: f64| s / n.max(1) as f64;
        let stats = RewardStats {
            task: mean(task_sum),
            il: mean(il_sum),
            w_il,
            d_mean: if scorer.is_some() { mean(d_sum) } else { f64::NAN },
            clip_frac: if scorer.is_some() { mean(clipped as f64) } else { f64::NAN },
            success_rate,
            disc_version: scorer.map(DiscScorer::version),
        };
        Ok((out, stats))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::{Device, Tensor};
    use rand::SeedableRng;
    use trgail_proto::{FragmentDims, Header, ObsNormState};

    /// A discriminator whose logit is `bias` for every input (zero weights).
    fn constant_disc(bias: f32, obs_dim: u32, act_dim: u32) -> DiscriminatorSnapshot {
        let inputs = (obs_dim + act_dim) as usize;
        let t = |data: Vec<f32>, shape: &[usize]| Tensor::from_vec(data, shape, &Device::Cpu).unwrap();
        let tensors = vec![
            ("disc.l0.weight".to_string(), t(vec![0.0; inputs], &[1, inputs])),
            ("disc.l0.bias".to_string(), t(vec![0.0], &[1])),
            ("disc.logit.weight".to_string(), t(vec![0.0], &[1, 1])),
            ("disc.logit.bias".to_string(), t(vec![bias], &[1])),
        ];
        DiscriminatorSnapshot {
            header: Header::new("r", "disc", 0),
            version: 1,
            obs_dim,
            act_dim,
            hidden: vec![1],
            weights: trgail_nets::tensors_to_bytes(&tensors).unwrap(),
            obs_norm: ObsNormState {
                count: 1.0,
                mean: vec![0.0; obs_dim as usize],
                var: vec![1.0; obs_dim as usize],
                clip: 10.0,
            },
            act_low: vec![-1.0; act_dim as usize],
            act_high: vec![1.0; act_dim as usize],
        }
    }

    #[test]
    fn statistics_count_the_transitions_at_psi_clip() {
        let (obs_dim, act_dim) = (3, 2);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let dims = FragmentDims { n_envs: 2, steps: 5, obs_dim, act_dim };
        let batch = [RolloutFragment::random(&mut rng, dims)];
        let settings = RewardSettings { w_il: 0.5, ..RewardSettings::default() };
        // logit −20: log D ≈ −20, below the −10 clip for every transition; logit 0: log D =
        // −ln 2, inside it. D's mean is σ(logit) either way.
        for (bias, clip_frac, il) in [(-20.0f32, 1.0, -5.0), (0.0, 0.0, -0.5 * std::f64::consts::LN_2)] {
            let mut c = RewardComposer::new(RewardConfig::new(RewardKind::Task, &settings, 1.0, 0.5));
            c.offer(&constant_disc(bias, obs_dim, act_dim), obs_dim, act_dim).unwrap();
            let (rewards, stats) = c.rewards(&batch, 0.0).unwrap();
            assert_eq!(rewards[0].len(), 10);
            assert_eq!(stats.clip_frac, clip_frac, "{stats:?}");
            assert!((stats.il - il).abs() < 1e-6, "{stats:?}");
            let d = 1.0 / (1.0 + (-f64::from(bias)).exp());
            assert!((stats.d_mean - d).abs() < 1e-6, "{stats:?}");
        }
        // Without a discriminator the D statistics are NaN.
        let mut ppo = RewardComposer::new(RewardConfig::env_only(RewardKind::Task));
        let (_, stats) = ppo.rewards(&batch, 0.0).unwrap();
        assert!(stats.clip_frac.is_nan() && stats.d_mean.is_nan(), "{stats:?}");
    }
}
