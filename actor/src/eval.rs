//! Whole episodes of a batch policy: the evaluation loop behind `trgail env rollout`,
//! `trgail eval`, the run's final evaluation and `rescore` ([`run_episodes`]), and the batch
//! policies it runs ([`BatchPolicy`]: scripted, or a loaded snapshot).

use crate::tasks::{TaskModel, ACT_DIM, EPISODE_STEPS};
use crate::vec_env::{EpisodeEnd, VecEnv};
use crate::EnvError;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;
use trgail_nets::InferencePolicy;

/// A policy over a batch: fills actions [n, 7] from observations [n, 23].
pub trait BatchPolicy {
    /// Writes one action row per observation row.
    fn act(&mut self, obs: &[f32], actions: &mut [f32]) -> Result<(), EnvError>;
}

/// Policies that need no network: for smoke tests, baselines and benchmarks.
// One value per rollout: the RNG's inline size costs nothing worth a box.
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
pub enum ScriptedPolicy {
    /// All torques zero.
    Zero,
    /// Independent uniform torques over each actuator's control range.
    Random {
        /// Lower limits per component.
        lo: [f64; ACT_DIM],
        /// Upper limits per component.
        hi: [f64; ACT_DIM],
        /// The policy's own RNG (separate from the envs' reset RNGs).
        rng: ChaCha8Rng,
    },
}

impl ScriptedPolicy {
    /// A uniform random policy over `tm`'s control ranges.
    pub fn random(tm: &TaskModel, seed: u64) -> ScriptedPolicy {
        ScriptedPolicy::Random {
            lo: tm.ctrl_lo,
            hi: tm.ctrl_hi,
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0xA5A5_5A5A_0F0F_F0F0),
        }
    }
}

impl BatchPolicy for ScriptedPolicy {
    fn act(&mut self, _obs: &[f32], actions: &mut [f32]) -> Result<(), EnvError> {
        match self {
            ScriptedPolicy::Zero => actions.fill(0.0),
            ScriptedPolicy::Random { lo, hi, rng } => {
                for row in actions.chunks_mut(ACT_DIM) {
                    for (k, a) in row.iter_mut().enumerate() {
                        *a = rng.random_range(lo[k]..=hi[k]) as f32;
                    }
                }
            }
        }
        Ok(())
    }
}

/// A trained policy from a snapshot: the mean action (deterministic) or a sample.
pub struct SnapshotPolicy {
    policy: InferencePolicy,
    deterministic: bool,
    rng: ChaCha8Rng,
    logp: Vec<f32>,
}

impl SnapshotPolicy {
    /// Wraps a loaded policy; `seed` drives sampling when not deterministic.
    pub fn new(policy: InferencePolicy, deterministic: bool, seed: u64) -> SnapshotPolicy {
        SnapshotPolicy {
            policy,
            deterministic,
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0xE7A1_0000),
            logp: Vec::new(),
        }
    }
}

impl BatchPolicy for SnapshotPolicy {
    fn act(&mut self, obs: &[f32], actions: &mut [f32]) -> Result<(), EnvError> {
        self.logp.resize(actions.len() / ACT_DIM, 0.0);
        self.policy
            .act(obs, self.deterministic, &mut self.rng, actions, &mut self.logp)
            .map_err(|e| EnvError::Policy(e.to_string()))
    }
}

/// Runs `episodes` episodes of `policy` on `n_envs` envs (`threads` threads)
/// and returns them in a deterministic order: by round, then env index.
/// All envs run whole episodes in lockstep, so the result for a given seed
/// does not depend on the thread count.
pub fn run_episodes(
    tm: Arc<TaskModel>,
    policy: &mut dyn BatchPolicy,
    episodes: usize,
    n_envs: usize,
    threads: usize,
    seed: u64,
) -> Result<Vec<EpisodeEnd>, EnvError> {
    let n = n_envs.min(episodes.max(1));
    let mut venv = VecEnv::new(tm, n, threads, seed)?;
    let mut obs = venv.reset()?.to_vec();
    let mut actions = vec![0.0f32; n * ACT_DIM];
    let mut out = Vec::with_capacity(episodes);
    while out.len() < episodes {
        let mut round = Vec::with_capacity(n);
        for _ in 0..EPISODE_STEPS {
            policy.act(&obs, &mut actions)?;
            let step = venv.step(&actions)?;
            obs.copy_from_slice(step.obs);
            round.extend_from_slice(step.episodes);
        }
        round.sort_by_key(|e| e.env);
        out.extend(round.into_iter().take(episodes - out.len()));
    }
    Ok(out)
}
