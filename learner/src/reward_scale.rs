//! Reward scaling as in the well-known `NormalizeReward` wrapper (the gym version CleanRL used):
//! each env stream keeps a discounted return `G ← γ G + r`, a running variance of all those
//! returns is kept, rewards are divided by `sqrt(var + 1e-8)` and clipped, and `G` resets to 0
//! when an episode ends.
//!
//! Per step of a fragment the returns of its `n_envs` envs are one batch of the running
//! variance, as in a vectorized env. Streams are keyed by the fragment's sender, so an actor's
//! consecutive fragments continue its returns.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use trgail_nets::{batch_moments, merge_moments, NORM_EPS};
use trgail_proto::INITIAL_COUNT;

use crate::error::LearnerError;

/// The scaler and all its state (serde, for checkpoints).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RewardScaler {
    /// Discount γ of the tracked returns.
    pub gamma: f64,
    /// Scaled rewards are clipped to `[-clip, clip]`.
    pub clip: f64,
    /// Returns merged into the running moments, plus the 1e-4 prior.
    pub count: f64,
    /// Running mean of the returns (kept for the variance merge).
    pub mean: f64,
    /// Running variance of the returns.
    pub var: f64,
    /// The current discounted return of each env, per stream (sender).
    pub returns: BTreeMap<String, Vec<f64>>,
}

impl RewardScaler {
    /// A fresh scaler: mean 0, variance 1, count 1e-4, no streams.
    pub fn new(gamma: f64, clip: f64) -> Self {
        Self {
            gamma,
            clip,
            count: INITIAL_COUNT,
            mean: 0.0,
            var: 1.0,
            returns: BTreeMap::new(),
        }
    }

    /// Scales the rewards of one fragment of `stream` in place: rewards and done are
    /// [steps, n_envs] (done = terminated || truncated). A stream whose env count changed
    /// starts over with zero returns.
    pub fn scale(
        &mut self,
        stream: &str,
        n_envs: usize,
        rewards: &mut [f32],
        done: &[bool],
    ) -> Result<(), LearnerError> {
        let steps = rewards.len() / n_envs.max(1);
        if n_envs == 0 || steps * n_envs != rewards.len() {
            return Err(LearnerError::Length {
                what: "rewards (a multiple of n_envs)",
                got: rewards.len(),
                expected: steps * n_envs.max(1),
            });
        }
        if done.len() != rewards.len() {
            return Err(LearnerError::Length {
                what: "done",
                got: done.len(),
                expected: rewards.len(),
            });
        }
        let returns = self.returns.entry(stream.to_string()).or_default();
        if returns.len() != n_envs {
            *returns = vec![0.0; n_envs];
        }
        let mut batch = vec![0.0f32; n_envs];
        for (r_row, d_row) in rewards
            .chunks_exact_mut(n_envs)
            .zip(done.chunks_exact(n_envs))
        {
            for ((g, &r), b) in returns.iter_mut().zip(r_row.iter()).zip(batch.iter_mut()) {
                *g = *g * self.gamma + f64::from(r);
                *b = *g as f32;
            }
            let (n, bm, bv) = batch_moments(&batch, 1);
            let (mut mean, mut var) = ([self.mean], [self.var]);
            merge_moments(&mut self.count, &mut mean, &mut var, n as f64, &bm, &bv);
            (self.mean, self.var) = (mean[0], var[0]);
            let scale = 1.0 / (self.var + NORM_EPS).sqrt();
            for ((r, g), &d) in r_row.iter_mut().zip(returns.iter_mut()).zip(d_row) {
                *r = (f64::from(*r) * scale).clamp(-self.clip, self.clip) as f32;
                if d {
                    *g = 0.0;
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scales_by_the_running_return_std_and_resets_at_episode_end() {
        // One env, γ = 0.5, rewards (1, 1, 1), the episode ends at step 1.
        let mut s = RewardScaler::new(0.5, 10.0);
        let mut r = [1.0f32, 1.0, 1.0];
        s.scale("a", 1, &mut r, &[false, true, false]).unwrap();
        // Step 0: G = 1. Merge {1} into (count 1e-4, mean 0, var 1):
        //   N = 1.0001, mean = 1/1.0001, var = (1e-4 + 0 + 1 · 1e-4 / 1.0001) / 1.0001 ≈ 1.99980e-4
        //   r0 = 1 / sqrt(var + 1e-8) ≈ 70.71 → clipped to 10.
        // Step 1: G = 0.5 + 1 = 1.5; then G resets (done).
        // Step 2: G = 0 + 1 = 1 (the reset: without it G would be 1.75).
        assert_eq!(r[0], 10.0);
        assert_eq!(s.returns["a"], [1.0]);
        // Direct check of the final moments: returns seen (1, 1.5, 1) over the 1e-4 prior.
        let xs = [1.0f64, 1.5, 1.0];
        let total = 3.0 + INITIAL_COUNT;
        let mean_data = xs.iter().sum::<f64>() / 3.0;
        let var_data = xs.iter().map(|x| (x - mean_data).powi(2)).sum::<f64>() / 3.0;
        let want_var =
            (INITIAL_COUNT + 3.0 * var_data + mean_data.powi(2) * INITIAL_COUNT * 3.0 / total)
                / total;
        assert!((s.count - total).abs() < 1e-12);
        assert!((s.var - want_var).abs() < 1e-9, "{} vs {want_var}", s.var);
        // The last reward was divided by the std after merging step 2: 1 / sqrt(want_var + 1e-8).
        let want_r2 = (1.0 / (want_var + NORM_EPS).sqrt()).min(10.0);
        assert!((f64::from(r[2]) - want_r2).abs() < 1e-4 * want_r2, "{r:?}");
    }

    #[test]
    fn streams_are_separate_and_continue_across_fragments() {
        let mut s = RewardScaler::new(0.9, 10.0);
        let mut r = [1.0f32, 2.0];
        s.scale("a", 2, &mut r, &[false, false]).unwrap();
        let mut r = [1.0f32, 2.0];
        s.scale("a", 2, &mut r, &[false, true]).unwrap();
        // Env 0: 1 then 0.9 + 1 = 1.9; env 1: 2 then 3.8, reset.
        assert_eq!(s.returns["a"], [1.0 * 0.9 + 1.0, 0.0]);
        let mut r = [5.0f32];
        s.scale("b", 1, &mut r, &[false]).unwrap();
        assert_eq!(s.returns["b"], [5.0]);
        // A changed env count restarts the stream.
        let mut r = [1.0f32; 3];
        s.scale("a", 3, &mut r, &[false; 3]).unwrap();
        assert_eq!(s.returns["a"], [1.0; 3]);
        assert!(s.scale("a", 2, &mut [1.0; 3], &[false; 3]).is_err());
        // The state survives a JSON roundtrip.
        let back: RewardScaler = serde_json::from_str(&serde_json::to_string(&s).unwrap()).unwrap();
        assert_eq!(back.returns, s.returns);
        assert!((back.var - s.var).abs() <= 1e-15 * s.var && back.count == s.count);
    }
}
