//! [`RolloutFragment`]: `steps` consecutive steps of `n_envs` environments from one actor.
//!
//! Arrays are row-major with time outermost: element `(t, e)` of a per-step array lives at the
//! flat index `t * n_envs + e`, and its row of an `[steps, n_envs, d]` array starts at
//! `(t * n_envs + e) * d`.

mod checks;

use serde::{Deserialize, Serialize};

use crate::error::ValidationError;
use crate::header::Header;
use crate::message::{kind, Message};

/// Largest `n_envs` of a fragment.
pub const MAX_N_ENVS: u32 = 65_536;
/// Largest `steps` of a fragment.
pub const MAX_STEPS: u32 = 65_536;
/// Largest `obs_dim`.
pub const MAX_OBS_DIM: u32 = 4096;
/// Largest `act_dim`.
pub const MAX_ACT_DIM: u32 = 4096;
/// Largest `steps * n_envs` of a fragment.
pub const MAX_TRANSITIONS: u64 = 1 << 20;

/// The four dimensions of a [`RolloutFragment`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct FragmentDims {
    /// Number of environments stepped in lockstep.
    pub n_envs: u32,
    /// Number of steps per environment.
    pub steps: u32,
    /// Observation width.
    pub obs_dim: u32,
    /// Action width.
    pub act_dim: u32,
}

/// Rollout data of one actor: `n_envs` environments × `steps` steps, produced by the policy of
/// version `policy_version`.
///
/// Key: `trgail/<run>/rollout/<actor>` ([`Keys::rollout`](crate::Keys::rollout)); kind
/// [`kind::ROLLOUT_FRAGMENT`]; protocol version 1.
///
/// Environments auto-reset: when step `(t, e)` ends an episode (`terminated` or `truncated`),
/// `obs_at(t + 1, e)` is the first observation of the next episode, and the true last
/// observation of the ended episode is in `final_obs` (see [`Self::final_obs_for`]).
/// [`Self::successor_obs`] picks the right one for bootstrapping.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RolloutFragment {
    /// Sender, run, sequence number, time.
    pub header: Header,
    /// Version of the policy snapshot that sampled the actions.
    pub policy_version: u64,
    /// Number of environments, 1..=[`MAX_N_ENVS`].
    pub n_envs: u32,
    /// Number of steps, 1..=[`MAX_STEPS`].
    pub steps: u32,
    /// Observation width, 1..=[`MAX_OBS_DIM`].
    pub obs_dim: u32,
    /// Action width, 1..=[`MAX_ACT_DIM`].
    pub act_dim: u32,
    /// obs: [steps, n_envs, obs_dim] f32, the observation before each step (unnormalized).
    pub obs: Vec<f32>,
    /// action: [steps, n_envs, act_dim] f32, the sampled action before any clipping.
    pub action: Vec<f32>,
    /// logp: [steps, n_envs] f32, the behaviour policy's log-probability of `action`.
    pub logp: Vec<f32>,
    /// task_reward: [steps, n_envs] f32, the task-achievement reward (1 when achieved, else 0).
    pub task_reward: Vec<f32>,
    /// dense_reward: [steps, n_envs] f32, the environment's shaped reward.
    pub dense_reward: Vec<f32>,
    /// terminated: [steps, n_envs] bool, the step ended its episode in a terminal state.
    pub terminated: Vec<bool>,
    /// truncated: [steps, n_envs] bool, the step ended its episode by the time limit.
    pub truncated: Vec<bool>,
    /// final_obs_index: \[n_final\] u32, strictly increasing flat indices `t * n_envs + e` of
    /// exactly the steps with `terminated || truncated`.
    pub final_obs_index: Vec<u32>,
    /// final_obs: [n_final, obs_dim] f32, row `i` is the last observation of the episode that
    /// ended at step `final_obs_index[i]`.
    pub final_obs: Vec<f32>,
    /// next_obs: [n_envs, obs_dim] f32, the observation after the last step.
    pub next_obs: Vec<f32>,
}

impl RolloutFragment {
    /// The fragment's dimensions.
    pub fn dims(&self) -> FragmentDims {
        FragmentDims {
            n_envs: self.n_envs,
            steps: self.steps,
            obs_dim: self.obs_dim,
            act_dim: self.act_dim,
        }
    }

    /// Number of transitions, `steps * n_envs`.
    pub fn transitions(&self) -> usize {
        (self.steps as usize).saturating_mul(self.n_envs as usize)
    }

    /// Flat index `t * n_envs + e`, or `None` when `(t, e)` is out of range.
    pub fn flat_index(&self, t: usize, e: usize) -> Option<usize> {
        if t < self.steps as usize && e < self.n_envs as usize {
            t.checked_mul(self.n_envs as usize)?.checked_add(e)
        } else {
            None
        }
    }

    /// obs: \[obs_dim\] f32 of step `(t, e)`, or `None` when out of range or the array is short.
    pub fn obs_at(&self, t: usize, e: usize) -> Option<&[f32]> {
        row(&self.obs, self.flat_index(t, e)?, self.obs_dim)
    }

    /// action: \[act_dim\] f32 of step `(t, e)`, or `None` when out of range.
    pub fn action_at(&self, t: usize, e: usize) -> Option<&[f32]> {
        row(&self.action, self.flat_index(t, e)?, self.act_dim)
    }

    /// next_obs: \[obs_dim\] f32 of env `e` after the last step, or `None` when out of range.
    pub fn next_obs_at(&self, e: usize) -> Option<&[f32]> {
        if e >= self.n_envs as usize {
            return None;
        }
        row(&self.next_obs, e, self.obs_dim)
    }

    /// Whether the step at `flat_index` ended an episode (`terminated || truncated`); `false`
    /// when out of range.
    pub fn is_done(&self, flat_index: usize) -> bool {
        self.terminated.get(flat_index).copied().unwrap_or(false)
            || self.truncated.get(flat_index).copied().unwrap_or(false)
    }

    /// final_obs: \[obs_dim\] f32, the true last observation of the episode that ended at
    /// `flat_index`; `None` when that step did not end an episode.
    pub fn final_obs_for(&self, flat_index: usize) -> Option<&[f32]> {
        let key = u32::try_from(flat_index).ok()?;
        let i = self.final_obs_index.binary_search(&key).ok()?;
        row(&self.final_obs, i, self.obs_dim)
    }

    /// \[obs_dim\] f32, the observation step `(t, e)` led to, before any auto-reset: the final
    /// observation if the step ended an episode, else `obs_at(t + 1, e)`, else (at the last
    /// step) `next_obs_at(e)`. `None` when out of range or the fragment is malformed.
    pub fn successor_obs(&self, t: usize, e: usize) -> Option<&[f32]> {
        let flat = self.flat_index(t, e)?;
        if self.is_done(flat) {
            self.final_obs_for(flat)
        } else if t + 1 < self.steps as usize {
            self.obs_at(t + 1, e)
        } else {
            self.next_obs_at(e)
        }
    }
}

/// Row `index` of width `width` of a row-major array, if it lies inside `data`.
fn row(data: &[f32], index: usize, width: u32) -> Option<&[f32]> {
    let width = width as usize;
    let start = index.checked_mul(width)?;
    data.get(start..start.checked_add(width)?)
}

impl Message for RolloutFragment {
    const KIND: u8 = kind::ROLLOUT_FRAGMENT;
    const NAME: &'static str = "RolloutFragment";

    fn header(&self) -> &Header {
        &self.header
    }

    fn validate(&self) -> Result<(), ValidationError> {
        checks::validate_fragment(self)
    }

    fn size_hint(&self) -> usize {
        let floats = self.obs.len()
            + self.action.len()
            + self.logp.len()
            + self.task_reward.len()
            + self.dense_reward.len()
            + self.final_obs.len()
            + self.next_obs.len();
        let rest = self.terminated.len() + self.truncated.len() + 5 * self.final_obs_index.len();
        floats
            .saturating_mul(4)
            .saturating_add(rest)
            .saturating_add(256)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 2 steps x 2 envs, obs_dim 1, act_dim 1; env 1 truncates at t = 0.
    fn tiny() -> RolloutFragment {
        RolloutFragment {
            header: Header::new("r", "a", 0),
            policy_version: 3,
            n_envs: 2,
            steps: 2,
            obs_dim: 1,
            act_dim: 1,
            obs: vec![0.0, 10.0, 1.0, 20.0],
            action: vec![0.5, 1.5, 2.5, 3.5],
            logp: vec![-1.0; 4],
            task_reward: vec![0.0; 4],
            dense_reward: vec![0.0; 4],
            terminated: vec![false; 4],
            truncated: vec![false, true, false, false],
            final_obs_index: vec![1],
            final_obs: vec![11.0],
            next_obs: vec![2.0, 21.0],
        }
    }

    #[test]
    fn accessors_follow_the_layout() {
        let f = tiny();
        assert_eq!(f.validate(), Ok(()));
        assert_eq!(f.transitions(), 4);
        assert_eq!(f.flat_index(1, 0), Some(2));
        assert_eq!(f.flat_index(2, 0), None);
        assert_eq!(f.flat_index(0, 2), None);
        assert_eq!(f.obs_at(1, 1), Some(&[20.0][..]));
        assert_eq!(f.action_at(1, 0), Some(&[2.5][..]));
        assert_eq!(f.next_obs_at(1), Some(&[21.0][..]));
        assert_eq!(f.next_obs_at(2), None);
        assert!(f.is_done(1) && !f.is_done(0) && !f.is_done(99));
        assert_eq!(f.final_obs_for(1), Some(&[11.0][..]));
        assert_eq!(f.final_obs_for(0), None);
        assert_eq!(f.final_obs_for(usize::MAX), None);
    }

    #[test]
    fn successor_obs_bootstraps_across_resets_and_the_end() {
        let f = tiny();
        assert_eq!(f.successor_obs(0, 0), Some(&[1.0][..]));
        assert_eq!(f.successor_obs(0, 1), Some(&[11.0][..]));
        assert_eq!(f.successor_obs(1, 0), Some(&[2.0][..]));
        assert_eq!(f.successor_obs(1, 1), Some(&[21.0][..]));
        assert_eq!(f.successor_obs(2, 0), None);
    }

    #[test]
    fn accessors_never_panic_on_malformed_fragments() {
        let mut f = tiny();
        f.obs.clear();
        f.final_obs.clear();
        f.next_obs.clear();
        f.obs_dim = u32::MAX;
        f.n_envs = u32::MAX;
        f.steps = u32::MAX;
        assert_eq!(f.obs_at(usize::MAX - 1, 1), None);
        assert_eq!(f.obs_at(1, 1), None);
        assert_eq!(f.final_obs_for(1), None);
        assert_eq!(f.successor_obs(1, 1), None);
        assert_eq!(f.next_obs_at(0), None);
        assert!(f.transitions() > 0);
    }
}
