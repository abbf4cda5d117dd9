//! [`PpoConfig`]: every PPO hyper-parameter, with the well-known continuous-control defaults
//! (CleanRL's `ppo_continuous_action.py`). Derived values are methods, not fields.

use serde::{Deserialize, Serialize};
use trgail_proto::NetSpec;

use crate::error::LearnerError;

/// PPO hyper-parameters. Every field has a default; in a TOML or JSON file, unknown keys are
/// an error (a typo never silently falls back to a default).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PpoConfig {
    /// Discount factor γ of returns and advantages.
    pub gamma: f64,
    /// GAE λ: 0 is one-step TD, 1 is Monte Carlo.
    pub gae_lambda: f64,
    /// Passes over each batch.
    pub update_epochs: usize,
    /// Minibatches per pass; a batch of N samples gives minibatches of ⌊N/n⌋ or ⌈N/n⌉.
    pub num_minibatches: usize,
    /// PPO clip ε of the probability ratio (and of the value change, with `clip_vloss`).
    pub clip_coef: f64,
    /// Clip the value loss around the values before the update.
    pub clip_vloss: bool,
    /// Weight of the entropy bonus in the loss.
    pub ent_coef: f64,
    /// Weight of the value loss in the loss.
    pub vf_coef: f64,
    /// Adam learning rate at the start of the run.
    pub learning_rate: f64,
    /// Adam ε (added to the denominator).
    pub adam_eps: f64,
    /// Anneal the learning rate linearly to 0 over the run (see [`Self::learning_rate_at`]).
    pub anneal_lr: bool,
    /// Clip the global gradient norm (policy and value together) to this.
    pub max_grad_norm: f64,
    /// Normalize advantages per minibatch (mean 0, std 1).
    pub norm_adv: bool,
    /// Scale rewards by the running std of the discounted return (see `RewardScaler`).
    pub norm_reward: bool,
    /// Scaled rewards are clipped to `[-reward_clip, reward_clip]`.
    pub reward_clip: f64,
    /// Normalized observations are clipped to `[-obs_clip, obs_clip]`.
    pub obs_clip: f32,
    /// Hidden-layer widths of both the policy and the value network.
    pub hidden: Vec<u32>,
    /// Seed of the initial weights and of the minibatch shuffles.
    pub seed: u64,
    /// Stop an update's epochs early once the mean approximate KL of an epoch exceeds this.
    pub target_kl: Option<f64>,
    /// The policy's log σ (every action dimension) at initialisation: 0 (σ = 1) as CleanRL;
    /// the TRGAIL authors' code starts at −1 (σ ≈ 0.37).
    pub init_log_std: f64,
    /// A floor on the policy's log σ: after every Adam step, entries below it are raised to it,
    /// so the policy cannot narrow past `σ = e^floor` (it acts with at least that much noise;
    /// evaluation uses the mean). Unset: no floor.
    pub min_log_std: Option<f64>,
    /// Where the floor starts to fall: with `min_log_std` set, the floor holds until this
    /// fraction (0..1) of the run, then falls linearly to `min_log_std_end` at its end, so a
    /// policy held wide while it explores may narrow onto what it found (see
    /// [`Self::min_log_std_at`]). Unset: the floor holds through the run.
    pub min_log_std_release: Option<f64>,
    /// The floor's value at the end of the run when `min_log_std_release` is set (default −5,
    /// the lowest log σ allowed: no floor left).
    pub min_log_std_end: f64,
    /// Pin log σ to the released floor: once the floor starts to fall, it is a ceiling too, so
    /// the policy's noise follows the schedule down to `min_log_std_end` instead of staying
    /// where PPO holds it (see [`Self::log_std_bounds_at`]). Needs `min_log_std_release`.
    pub pin_log_std: bool,
}

impl Default for PpoConfig {
    fn default() -> Self {
        Self {
            gamma: 0.99,
            gae_lambda: 0.95,
            update_epochs: 10,
            num_minibatches: 32,
            clip_coef: 0.2,
            clip_vloss: true,
            ent_coef: 0.0,
            vf_coef: 0.5,
            learning_rate: 3e-4,
            adam_eps: 1e-5,
            anneal_lr: true,
            max_grad_norm: 0.5,
            norm_adv: true,
            norm_reward: true,
            reward_clip: 10.0,
            obs_clip: 10.0,
            hidden: vec![64, 64],
            seed: 1,
            target_kl: None,
            init_log_std: 0.0,
            min_log_std: None,
            min_log_std_release: None,
            min_log_std_end: -5.0,
            pin_log_std: false,
        }
    }
}

/// A run's progress clamped to 0..=1 (0 when not finite), as the schedules read it.
fn clamp_progress(progress: f64) -> f64 {
    if progress.is_finite() {
        progress.clamp(0.0, 1.0)
    } else {
        0.0
    }
}

impl PpoConfig {
    /// The learning rate when `progress` (0..=1, clamped) of the run is done:
    /// `learning_rate · (1 − progress)` with `anneal_lr`, else `learning_rate`.
    pub fn learning_rate_at(&self, progress: f64) -> f64 {
        if self.anneal_lr {
            self.learning_rate * (1.0 - clamp_progress(progress))
        } else {
            self.learning_rate
        }
    }

    /// The floor on log σ when `progress` (0..=1, clamped) of the run is done: `min_log_std`
    /// until `min_log_std_release`, then linear to `min_log_std_end` at the end; `None`
    /// without a floor.
    pub fn min_log_std_at(&self, progress: f64) -> Option<f64> {
        let floor = self.min_log_std?;
        let Some(release) = self.min_log_std_release else {
            return Some(floor);
        };
        let p = clamp_progress(progress);
        if p <= release {
            return Some(floor);
        }
        let fall = (p - release) / (1.0 - release);
        Some(floor + (self.min_log_std_end - floor) * fall)
    }

    /// The bounds on log σ when `progress` (0..=1, clamped) of the run is done: the floor of
    /// [`Self::min_log_std_at`], and with `pin_log_std` a ceiling at the same value once the
    /// floor has started to fall (before that, none).
    pub fn log_std_bounds_at(&self, progress: f64) -> (Option<f64>, Option<f64>) {
        let floor = self.min_log_std_at(progress);
        let falling = self.min_log_std_release.is_some_and(|r| clamp_progress(progress) > r);
        (floor, floor.filter(|_| self.pin_log_std && falling))
    }

    /// The network architecture for these dimensions (tanh, `hidden`).
    pub fn net_spec(&self, obs_dim: u32, act_dim: u32) -> NetSpec {
        NetSpec {
            hidden: self.hidden.clone(),
            ..NetSpec::new(obs_dim, act_dim)
        }
    }

    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), LearnerError> {
        let bad = |field: &'static str, reason: &str| {
            Err(LearnerError::Config {
                field,
                reason: reason.to_string(),
            })
        };
        let unit = |x: f64| (0.0..=1.0).contains(&x);
        let positive = |x: f64| x.is_finite() && x > 0.0;
        let non_negative = |x: f64| x.is_finite() && x >= 0.0;
        if !unit(self.gamma) {
            return bad("gamma", "must be in [0, 1]");
        }
        if !unit(self.gae_lambda) {
            return bad("gae_lambda", "must be in [0, 1]");
        }
        if self.update_epochs == 0 {
            return bad("update_epochs", "must be at least 1");
        }
        if self.num_minibatches == 0 {
            return bad("num_minibatches", "must be at least 1");
        }
        for (field, value) in [
            ("clip_coef", self.clip_coef),
            ("learning_rate", self.learning_rate),
            ("adam_eps", self.adam_eps),
            ("max_grad_norm", self.max_grad_norm),
            ("reward_clip", self.reward_clip),
            ("obs_clip", f64::from(self.obs_clip)),
        ] {
            if !positive(value) {
                return bad(field, "must be finite and > 0");
            }
        }
        for (field, value) in [("ent_coef", self.ent_coef), ("vf_coef", self.vf_coef)] {
            if !non_negative(value) {
                return bad(field, "must be finite and >= 0");
            }
        }
        if self.target_kl.is_some_and(|k| !positive(k)) {
            return bad("target_kl", "must be finite and > 0 when set");
        }
        if !(-5.0..=2.0).contains(&self.init_log_std) {
            return bad("init_log_std", "must be in [-5, 2] (σ from 0.0067 to 7.4)");
        }
        if self.min_log_std.is_some_and(|m| !(-5.0..=2.0).contains(&m) || m > self.init_log_std) {
            return bad("min_log_std", "must be in [-5, 2] and at most init_log_std when set");
        }
        if let Some(release) = self.min_log_std_release {
            if self.min_log_std.is_none() {
                return bad("min_log_std_release", "needs min_log_std (there is no floor to release)");
            }
            if !(0.0..1.0).contains(&release) {
                return bad("min_log_std_release", "must be in [0, 1): the fraction of the run the floor holds");
            }
        }
        if !(-5.0..=2.0).contains(&self.min_log_std_end) {
            return bad("min_log_std_end", "must be in [-5, 2]");
        }
        if self.pin_log_std && self.min_log_std_release.is_none() {
            return bad("pin_log_std", "needs min_log_std and min_log_std_release (σ is pinned to the falling floor)");
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_well_known_values() {
        let c = PpoConfig::default();
        assert_eq!((c.gamma, c.gae_lambda, c.clip_coef), (0.99, 0.95, 0.2));
        assert_eq!((c.update_epochs, c.num_minibatches), (10, 32));
        assert_eq!(
            (c.learning_rate, c.adam_eps, c.max_grad_norm),
            (3e-4, 1e-5, 0.5)
        );
        assert!(c.clip_vloss && c.anneal_lr && c.norm_adv && c.norm_reward);
        assert_eq!(c.hidden, [64, 64]);
        c.validate().unwrap();
    }

    #[test]
    fn learning_rate_anneals_linearly() {
        let c = PpoConfig::default();
        assert_eq!(c.learning_rate_at(0.0), 3e-4);
        assert!((c.learning_rate_at(0.25) - 2.25e-4).abs() < 1e-12);
        assert_eq!(c.learning_rate_at(1.0), 0.0);
        assert_eq!(c.learning_rate_at(7.0), 0.0);
        let fixed = PpoConfig {
            anneal_lr: false,
            ..c
        };
        assert_eq!(fixed.learning_rate_at(0.9), 3e-4);
    }

    #[test]
    fn the_floor_holds_then_falls_linearly_to_its_end_value() {
        let held = PpoConfig { init_log_std: 1.5, min_log_std: Some(0.5), ..PpoConfig::default() };
        assert_eq!(PpoConfig::default().min_log_std_at(0.3), None);
        assert_eq!(held.min_log_std_at(0.99), Some(0.5));
        let released = PpoConfig { min_log_std_release: Some(0.6), min_log_std_end: -1.5, ..held.clone() };
        released.validate().unwrap();
        assert_eq!(released.min_log_std_at(0.0), Some(0.5));
        assert_eq!(released.min_log_std_at(0.6), Some(0.5));
        assert!((released.min_log_std_at(0.8).unwrap() - -0.5).abs() < 1e-12);
        assert_eq!(released.min_log_std_at(1.0), Some(-1.5));
        assert_eq!(released.min_log_std_at(f64::NAN), Some(0.5));
        let field = |c: PpoConfig| match c.validate() {
            Err(LearnerError::Config { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        let no_floor = PpoConfig { min_log_std_release: Some(0.5), ..PpoConfig::default() };
        assert_eq!(field(no_floor), "min_log_std_release");
        assert_eq!(field(PpoConfig { min_log_std_release: Some(1.0), ..held.clone() }), "min_log_std_release");
        assert_eq!(field(PpoConfig { min_log_std_end: -6.0, ..held.clone() }), "min_log_std_end");
        assert_eq!(field(PpoConfig { pin_log_std: true, ..held }), "pin_log_std");
    }

    #[test]
    fn a_pinned_floor_is_also_a_ceiling_once_it_falls() {
        let released = PpoConfig { min_log_std: Some(0.0), min_log_std_release: Some(0.5), min_log_std_end: -1.0, ..PpoConfig::default() };
        assert_eq!(released.log_std_bounds_at(0.9), (released.min_log_std_at(0.9), None));
        let pinned = PpoConfig { pin_log_std: true, ..released };
        pinned.validate().unwrap();
        assert_eq!(pinned.log_std_bounds_at(0.2), (Some(0.0), None));
        assert_eq!(pinned.log_std_bounds_at(0.5), (Some(0.0), None));
        let (lo, hi) = pinned.log_std_bounds_at(0.75);
        assert!((lo.unwrap() - -0.5).abs() < 1e-12);
        assert_eq!(lo, hi);
        assert_eq!(pinned.log_std_bounds_at(1.0), (Some(-1.0), Some(-1.0)));
    }

    #[test]
    fn partial_files_fill_defaults_and_typos_are_refused() {
        let c: PpoConfig = serde_json::from_str(r#"{"ent_coef": 0.01, "hidden": [32]}"#).unwrap();
        assert_eq!(c.ent_coef, 0.01);
        assert_eq!(c.hidden, [32]);
        assert_eq!(c.gamma, 0.99);
        assert!(serde_json::from_str::<PpoConfig>(r#"{"gama": 0.9}"#).is_err());
        let c = PpoConfig {
            gamma: 1.5,
            ..PpoConfig::default()
        };
        assert!(matches!(
            c.validate(),
            Err(LearnerError::Config { field: "gamma", .. })
        ));
        let c = PpoConfig {
            clip_coef: 0.0,
            ..PpoConfig::default()
        };
        assert!(matches!(
            c.validate(),
            Err(LearnerError::Config {
                field: "clip_coef",
                ..
            })
        ));
    }
}
