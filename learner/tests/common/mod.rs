//! The "match the target" toy task shared by the learner's integration tests: the observation
//! is a target `g ∈ [-1, 1]²`, the reward `−‖clip(a, −2, 2) − g‖²`, a fresh target every step,
//! episodes truncated after 5 steps. Rollouts go through `InferencePolicy` like an actor's.

#![allow(dead_code)]

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use trgail_learner::Ppo;
use trgail_nets::InferencePolicy;
use trgail_proto::{Header, RolloutFragment};

pub const DIM: usize = 2;
pub const EPISODE: u32 = 5;
pub const N_ENVS: usize = 8;
pub const STEPS: usize = 32;

/// One actor's envs: current targets and step counters.
pub struct Envs {
    name: String,
    obs: Vec<f32>,
    t: Vec<u32>,
    rng: StdRng,
    seq: u64,
}

pub fn target(rng: &mut StdRng) -> [f32; DIM] {
    [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)]
}

pub fn reward(a: &[f32], g: &[f32]) -> f32 {
    -a.iter()
        .zip(g)
        .map(|(a, g)| (a.clamp(-2.0, 2.0) - g).powi(2))
        .sum::<f32>()
}

impl Envs {
    pub fn new(name: &str, seed: u64) -> Self {
        let mut rng = StdRng::seed_from_u64(seed);
        let obs = (0..N_ENVS).flat_map(|_| target(&mut rng)).collect();
        Self {
            name: name.into(),
            obs,
            t: vec![0; N_ENVS],
            rng,
            seq: 0,
        }
    }

    /// A fragment of `STEPS` steps with `policy` sampling (unclipped actions stored).
    pub fn rollout(&mut self, policy: &InferencePolicy) -> RolloutFragment {
        let n = STEPS * N_ENVS;
        let mut f = RolloutFragment {
            header: Header::new("learn", self.name.clone(), self.seq),
            policy_version: policy.version(),
            n_envs: N_ENVS as u32,
            steps: STEPS as u32,
            obs_dim: DIM as u32,
            act_dim: DIM as u32,
            obs: Vec::with_capacity(n * DIM),
            action: vec![0.0; n * DIM],
            logp: vec![0.0; n],
            task_reward: vec![0.0; n],
            dense_reward: Vec::with_capacity(n),
            terminated: vec![false; n],
            truncated: Vec::with_capacity(n),
            final_obs_index: Vec::new(),
            final_obs: Vec::new(),
            next_obs: Vec::new(),
        };
        self.seq += 1;
        for s in 0..STEPS {
            f.obs.extend_from_slice(&self.obs);
            let rows = s * N_ENVS..(s + 1) * N_ENVS;
            let actions = &mut f.action[rows.start * DIM..rows.end * DIM];
            policy
                .act(
                    &self.obs,
                    false,
                    &mut self.rng,
                    actions,
                    &mut f.logp[rows.clone()],
                )
                .unwrap();
            for e in 0..N_ENVS {
                let (a, g) = (
                    &actions[e * DIM..(e + 1) * DIM],
                    &self.obs[e * DIM..(e + 1) * DIM],
                );
                f.dense_reward.push(reward(a, g));
                let next = target(&mut self.rng);
                self.t[e] += 1;
                let done = self.t[e] == EPISODE;
                f.truncated.push(done);
                if done {
                    // The successor observation is recorded, then the env resets.
                    f.final_obs_index.push((s * N_ENVS + e) as u32);
                    f.final_obs.extend_from_slice(&next);
                    self.t[e] = 0;
                    self.obs[e * DIM..(e + 1) * DIM].copy_from_slice(&target(&mut self.rng));
                } else {
                    self.obs[e * DIM..(e + 1) * DIM].copy_from_slice(&next);
                }
            }
        }
        f.next_obs = self.obs.clone();
        f
    }
}

/// The learner's current policy, loaded as an actor loads it.
pub fn policy_of(ppo: &Ppo) -> InferencePolicy {
    InferencePolicy::from_snapshot(
        &ppo.snapshot(Header::new("learn", "learner", ppo.version()))
            .unwrap(),
    )
    .unwrap()
}

/// Two fragments from each actor with the current policy, and their dense rewards.
pub fn collect(ppo: &Ppo, actors: &mut [Envs]) -> (Vec<RolloutFragment>, Vec<Vec<f32>>) {
    let policy = policy_of(ppo);
    let fragments: Vec<RolloutFragment> = actors
        .iter_mut()
        .flat_map(|a| [a.rollout(&policy), a.rollout(&policy)])
        .collect();
    let rewards = fragments.iter().map(|f| f.dense_reward.clone()).collect();
    (fragments, rewards)
}
