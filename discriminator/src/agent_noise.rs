//! [`AgentNoise`]: the agent policy's current sampling scale, read off the log-probabilities
//! its actors send with every transition, so the discriminator can give the expert's actions
//! the same noise (`disc.expert_noise`).
//!
//! For a diagonal Gaussian policy with state-independent `log σ` over `A` action dimensions,
//! a sampled action's log-density is `log π = −Σ_j log σ_j − ½‖z‖² − (A/2) ln 2π` with
//! `z ~ N(0, I)`, so `E[log π] = −Σ_j log σ_j − (A/2)(1 + ln 2π)`. The mean over a fragment's
//! rows therefore gives `Σ_j log σ_j`, hence the geometric-mean scale
//! `σ̄ = exp(Σ_j log σ_j / A)`, without the policy's weights or means: the standard error over a
//! 512-row fragment is about 0.01 in `log σ̄` for `A` = 7.

use trgail_nets::LN_2PI;

/// Rows over which the estimate is averaged: newer fragments replace older ones at this pace,
/// about one PPO update's worth of samples, so the estimate follows the policy's latest σ.
pub const NOISE_WINDOW_ROWS: f64 = 4096.0;

/// A running estimate of the agent's geometric-mean action σ (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AgentNoise {
    /// The running estimate of `log σ̄`; `None` before the first observation.
    log_sigma: Option<f64>,
}

impl AgentNoise {
    /// Folds in the log-probabilities of one fragment's sampled actions over `act_dim`
    /// dimensions. Empty or non-finite input is ignored (the fragment's checks refuse
    /// non-finite log-probabilities before they get here).
    pub fn observe(&mut self, logp: &[f32], act_dim: usize) {
        if logp.is_empty() || act_dim == 0 {
            return;
        }
        let mean = logp.iter().map(|&l| f64::from(l)).sum::<f64>() / logp.len() as f64;
        let a = act_dim as f64;
        let estimate = (-mean - 0.5 * a * (1.0 + LN_2PI)) / a;
        if !estimate.is_finite() {
            return;
        }
        let w = (logp.len() as f64 / NOISE_WINDOW_ROWS).min(1.0);
        self.log_sigma = Some(match self.log_sigma {
            None => estimate,
            Some(old) => old + w * (estimate - old),
        });
    }

    /// The estimated geometric-mean σ, once any log-probabilities were seen.
    pub fn sigma(&self) -> Option<f64> {
        self.log_sigma.map(f64::exp)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_distr::StandardNormal;
    use trgail_nets::gaussian::log_prob_rows;

    /// `rows` actions sampled around random means at `log_std`, and their log-densities.
    fn sampled_logp(log_std: &[f32], rows: usize, seed: u64) -> Vec<f32> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let a = log_std.len();
        let mean: Vec<f32> = (0..rows * a).map(|_| rng.random_range(-3.0..3.0)).collect();
        let act: Vec<f32> = mean
            .iter()
            .enumerate()
            .map(|(i, &m)| m + log_std[i % a].exp() * rng.sample::<f32, _>(StandardNormal))
            .collect();
        log_prob_rows(&mean, log_std, &act)
    }

    #[test]
    fn recovers_the_geometric_mean_sigma_and_follows_a_change() {
        let mut n = AgentNoise::default();
        assert_eq!(n.sigma(), None);
        n.observe(&[], 7);
        assert_eq!(n.sigma(), None);
        // σ 4.5 on every joint, then per-joint scales whose geometric mean is e^0.2.
        n.observe(&sampled_logp(&[1.5f32.ln() + 1.1; 7], 512, 1), 7);
        let s = n.sigma().unwrap();
        assert!((s.ln() - (1.5f64.ln() + 1.1)).abs() < 0.03, "σ̄ {s}");
        let mixed = [-0.5f32, 0.9, 0.2, 0.0, 0.4, -0.1, 0.5];
        for seed in 2..40 {
            n.observe(&sampled_logp(&mixed, 512, seed), 7);
        }
        let s = n.sigma().unwrap();
        assert!((s.ln() - 0.2).abs() < 0.03, "σ̄ {s} after the change");
        // Non-finite input leaves the estimate alone.
        n.observe(&[f32::NEG_INFINITY], 7);
        assert_eq!(n.sigma(), Some(s));
    }
}
