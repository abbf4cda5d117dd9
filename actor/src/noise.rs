//! [`ActionNoise`]: the ε an actor's Gaussian policy acts with (`action = mean + σ · ε`),
//! white or correlated in time.
//!
//! The Thrower arm is a heavy low-pass filter (armature 0.75 over damping 1: a time
//! constant of 15 control steps), so white ε of σ = 1 moves the joints by a fraction of what
//! the same σ does when the draws agree for a while. Correlated ε explores larger, coherent
//! motions without a wider per-step σ. Each env's ε is a stationary AR(1) process per action
//! dimension,
//!
//! ```text
//! ε₀ ~ N(0, 1)        ε_t = ρ · ε_{t−1} + √(1 − ρ²) · ξ_t,   ξ_t ~ N(0, 1)
//! ```
//!
//! restarted from a fresh draw when the env's episode ends. Every ε is N(0, 1) on its own, so
//! the log-density the policy reports (its marginal) is the same as with white noise; the
//! correlation between steps is what PPO's per-step likelihood ratio does not see (as in the
//! colored-noise PPO of Hollenstein et al., 2024). ρ = 0 is white noise.

use crate::EnvError;
use rand::Rng;
use rand_distr::StandardNormal;

/// Per-env, per-dimension AR(1) action noise with unit marginal variance.
#[derive(Debug, Clone)]
pub struct ActionNoise {
    rho: f32,
    innovation: f32,
    act_dim: usize,
    /// eps: [n_envs, act_dim], the last draws.
    eps: Vec<f32>,
    /// Envs whose next draw starts a new sequence.
    fresh: Vec<bool>,
}

impl ActionNoise {
    /// Noise for `n_envs` envs of `act_dim` actions with step-to-step correlation `rho`.
    /// Fails unless `rho` is in `[0, 1)` (1 would freeze ε for the whole episode).
    pub fn new(n_envs: usize, act_dim: usize, rho: f64) -> Result<ActionNoise, EnvError> {
        if !(0.0..1.0).contains(&rho) {
            return Err(EnvError::BadConfig(format!(
                "action noise correlation must be in [0, 1) (0 = white noise), got {rho}"
            )));
        }
        let rho = rho as f32;
        Ok(ActionNoise {
            rho,
            innovation: (1.0 - rho * rho).sqrt(),
            act_dim,
            eps: vec![0.0; n_envs * act_dim],
            fresh: vec![true; n_envs],
        })
    }

    /// The correlation ρ between one step's ε and the next.
    pub fn correlation(&self) -> f32 {
        self.rho
    }

    /// The next step's ε for every env ([n_envs, act_dim]).
    pub fn draw<R: Rng + ?Sized>(&mut self, rng: &mut R) -> &[f32] {
        for (env, eps) in self.eps.chunks_exact_mut(self.act_dim).enumerate() {
            let fresh = std::mem::replace(&mut self.fresh[env], false);
            for e in eps {
                let xi: f32 = rng.sample(StandardNormal);
                *e = if fresh { xi } else { self.rho * *e + self.innovation * xi };
            }
        }
        &self.eps
    }

    /// Starts `env`'s next draw afresh (its episode ended).
    pub fn restart(&mut self, env: usize) {
        if let Some(f) = self.fresh.get_mut(env) {
            *f = true;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// Mean, variance and lag-1 correlation of dimension `j` of env 0 over `steps` draws.
    fn moments(noise: &mut ActionNoise, steps: usize, restart_every: Option<usize>) -> (f64, f64, f64) {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut xs = Vec::with_capacity(steps);
        for t in 0..steps {
            if restart_every.is_some_and(|k| t % k == 0) {
                noise.restart(0);
            }
            xs.push(f64::from(noise.draw(&mut rng)[1]));
        }
        let n = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / n;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
        let lag1 = xs.windows(2).map(|w| (w[0] - mean) * (w[1] - mean)).sum::<f64>() / (n - 1.0) / var;
        (mean, var, lag1)
    }

    #[test]
    fn each_draw_is_standard_normal_and_neighbours_correlate_by_rho() {
        for rho in [0.0, 0.5, 0.9] {
            let mut noise = ActionNoise::new(2, 7, rho).unwrap();
            let (mean, var, lag1) = moments(&mut noise, 200_000, None);
            assert!(mean.abs() < 0.05, "ρ {rho}: mean {mean}");
            assert!((var - 1.0).abs() < 0.05, "ρ {rho}: variance {var}");
            assert!((lag1 - rho).abs() < 0.02, "ρ {rho}: lag-1 correlation {lag1}");
        }
    }

    #[test]
    fn a_restart_forgets_the_last_episode() {
        // Restarting every step makes every draw fresh: white noise whatever ρ.
        let mut noise = ActionNoise::new(1, 7, 0.95).unwrap();
        let (_, var, lag1) = moments(&mut noise, 100_000, Some(1));
        assert!((var - 1.0).abs() < 0.05 && lag1.abs() < 0.02, "variance {var}, lag-1 {lag1}");
        // Restarting one env leaves the other's sequence running: the same draws with and
        // without the restart agree on env 0, and env 1 starts over from its fresh ξ.
        let (mut kept, mut restarted) = (ActionNoise::new(2, 1, 0.99).unwrap(), ActionNoise::new(2, 1, 0.99).unwrap());
        let (mut r1, mut r2) = (rand_chacha::ChaCha8Rng::seed_from_u64(1), rand_chacha::ChaCha8Rng::seed_from_u64(1));
        assert_eq!(kept.draw(&mut r1), restarted.draw(&mut r2));
        restarted.restart(1);
        restarted.restart(7); // no such env: ignored
        let (a, b) = (kept.draw(&mut r1).to_vec(), restarted.draw(&mut r2).to_vec());
        assert_eq!(a[0], b[0]);
        assert_ne!(a[1], b[1]);
        let xi = (a[1] - 0.99 * kept_first(1)) / (1.0f32 - 0.99 * 0.99).sqrt();
        assert!((b[1] - xi).abs() < 1e-4, "fresh draw {} against ξ {xi}", b[1]);
    }

    /// Env `env`'s first draw from seed 1 (two envs, one dimension).
    fn kept_first(env: usize) -> f32 {
        ActionNoise::new(2, 1, 0.99).unwrap().draw(&mut rand_chacha::ChaCha8Rng::seed_from_u64(1))[env]
    }

    #[test]
    fn correlations_outside_zero_to_one_are_refused() {
        for bad in [-0.1, 1.0, 1.5, f64::NAN] {
            let err = ActionNoise::new(1, 7, bad).unwrap_err().to_string();
            assert!(err.contains("[0, 1)"), "{bad}: {err}");
        }
    }
}
