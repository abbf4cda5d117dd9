//! Random valid fragments for tests (feature `testing`, always on in this crate's tests).

use rand::Rng;

use crate::fragment::{FragmentDims, RolloutFragment};
use crate::header::Header;

impl FragmentDims {
    /// Small random dimensions: 1..=4 envs, 1..=8 steps, obs_dim 1..=23, act_dim 1..=7.
    pub fn random<R: Rng + ?Sized>(rng: &mut R) -> Self {
        Self {
            n_envs: rng.random_range(1..=4),
            steps: rng.random_range(1..=8),
            obs_dim: rng.random_range(1..=23),
            act_dim: rng.random_range(1..=7),
        }
    }
}

impl RolloutFragment {
    /// A valid fragment of dimensions `dims` with a random header and contents.
    ///
    /// Each step terminates or truncates with probability 0.1 each (both may hold), and gets a
    /// matching `final_obs` row. `dims` must be within the validation bounds for the result to
    /// be valid.
    pub fn random<R: Rng + ?Sized>(rng: &mut R, dims: FragmentDims) -> Self {
        let n = dims.steps as usize * dims.n_envs as usize;
        let obs_dim = dims.obs_dim as usize;
        let terminated: Vec<bool> = (0..n).map(|_| rng.random_bool(0.1)).collect();
        let truncated: Vec<bool> = (0..n).map(|_| rng.random_bool(0.1)).collect();
        let final_obs_index: Vec<u32> = (0..n)
            .filter(|&i| terminated[i] || truncated[i])
            .filter_map(|i| u32::try_from(i).ok())
            .collect();
        let final_obs = uniform(rng, final_obs_index.len() * obs_dim, 5.0);
        Self {
            header: Header::random(rng),
            policy_version: rng.random_range(0..1_000_000),
            n_envs: dims.n_envs,
            steps: dims.steps,
            obs_dim: dims.obs_dim,
            act_dim: dims.act_dim,
            obs: uniform(rng, n * obs_dim, 5.0),
            action: uniform(rng, n * dims.act_dim as usize, 3.0),
            logp: (0..n).map(|_| rng.random_range(-20.0..0.0)).collect(),
            task_reward: (0..n)
                .map(|_| f32::from(u8::from(rng.random_bool(0.3))))
                .collect(),
            dense_reward: uniform(rng, n, 2.0),
            terminated,
            truncated,
            final_obs_index,
            final_obs,
            next_obs: uniform(rng, dims.n_envs as usize * obs_dim, 5.0),
        }
    }
}

/// `len` values uniform in `[-scale, scale)`.
fn uniform<R: Rng + ?Sized>(rng: &mut R, len: usize, scale: f32) -> Vec<f32> {
    (0..len).map(|_| rng.random_range(-scale..scale)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Message;

    #[test]
    fn random_fragments_are_valid() {
        let mut rng = rand::rng();
        for _ in 0..50 {
            let dims = FragmentDims::random(&mut rng);
            let f = RolloutFragment::random(&mut rng, dims);
            assert_eq!(f.dims(), dims);
            assert_eq!(f.validate(), Ok(()));
        }
    }
}
