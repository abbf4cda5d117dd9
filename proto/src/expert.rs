//! [`ExpertBatch`]: expert transitions, one or more whole trajectories.

use serde::{Deserialize, Serialize};

use crate::error::ValidationError;
use crate::fragment::{MAX_ACT_DIM, MAX_OBS_DIM, MAX_TRANSITIONS};
use crate::header::Header;
use crate::message::{kind, Message};
use crate::validate::{check_dim, check_finite, check_len};

/// Expert demonstrations: `steps` consecutive transitions made of whole
/// episodes (`episode_starts[i]` is where episode `i` begins).
///
/// Key: `trgail/<run>/expert` ([`Keys::expert`](crate::Keys::expert)); kind
/// [`kind::EXPERT_BATCH`]; protocol version 1. Demonstration files are MCAP
/// files of these messages, one per trajectory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExpertBatch {
    /// Sender, run, sequence number, time.
    pub header: Header,
    /// Task name (`pusher`, `striker`, `thrower`): a consumer refuses demos of another task.
    pub task: String,
    /// Observation width.
    pub obs_dim: u32,
    /// Action width.
    pub act_dim: u32,
    /// Number of transitions.
    pub steps: u32,
    /// obs: [steps, obs_dim] f32, the observation before each step (unnormalized).
    pub obs: Vec<f32>,
    /// action: [steps, act_dim] f32, the expert policy's action (before clipping).
    pub action: Vec<f32>,
    /// task_reward: [steps] f32.
    pub task_reward: Vec<f32>,
    /// dense_reward: [steps] f32.
    pub dense_reward: Vec<f32>,
    /// episode_starts: [episodes] u32, strictly increasing, starting at 0.
    pub episode_starts: Vec<u32>,
    /// episode_scores: [episodes] u32, each episode's score.
    pub episode_scores: Vec<u32>,
    /// The expert policy's mean evaluation score.
    pub expert_score: f32,
}

impl ExpertBatch {
    /// Number of episodes.
    pub fn episodes(&self) -> usize {
        self.episode_starts.len()
    }

    /// obs row `t`: [obs_dim].
    pub fn obs_at(&self, t: usize) -> Option<&[f32]> {
        let d = self.obs_dim as usize;
        self.obs.get(t * d..(t + 1) * d)
    }

    /// action row `t`: [act_dim].
    pub fn action_at(&self, t: usize) -> Option<&[f32]> {
        let d = self.act_dim as usize;
        self.action.get(t * d..(t + 1) * d)
    }
}

impl Message for ExpertBatch {
    const KIND: u8 = kind::EXPERT_BATCH;
    const NAME: &'static str = "ExpertBatch";

    fn header(&self) -> &Header {
        &self.header
    }

    fn validate(&self) -> Result<(), ValidationError> {
        self.header.validate()?;
        if self.task.is_empty() {
            return Err(ValidationError::Empty { field: "task" });
        }
        check_dim("obs_dim", self.obs_dim, 1, MAX_OBS_DIM)?;
        check_dim("act_dim", self.act_dim, 1, MAX_ACT_DIM)?;
        check_dim("steps", self.steps, 1, MAX_TRANSITIONS as u32)?;
        let steps = self.steps as u64;
        check_len("obs", self.obs.len(), steps * self.obs_dim as u64)?;
        check_len("action", self.action.len(), steps * self.act_dim as u64)?;
        check_len("task_reward", self.task_reward.len(), steps)?;
        check_len("dense_reward", self.dense_reward.len(), steps)?;
        if self.episode_starts.is_empty() {
            return Err(ValidationError::Empty { field: "episode_starts" });
        }
        check_len("episode_scores", self.episode_scores.len(), self.episode_starts.len() as u64)?;
        for (i, w) in self.episode_starts.windows(2).enumerate() {
            if w[1] <= w[0] {
                return Err(ValidationError::Range {
                    field: "episode_starts",
                    index: i + 1,
                    value: w[1] as f64,
                    expected: "strictly increasing",
                });
            }
        }
        let first = self.episode_starts[0];
        let last = self.episode_starts[self.episode_starts.len() - 1];
        if first != 0 || last >= self.steps {
            return Err(ValidationError::Range {
                field: "episode_starts",
                index: 0,
                value: if first != 0 { first } else { last } as f64,
                expected: "0 first and every start < steps",
            });
        }
        check_finite("obs", &self.obs)?;
        check_finite("action", &self.action)?;
        check_finite("task_reward", &self.task_reward)?;
        check_finite("dense_reward", &self.dense_reward)?;
        check_finite("expert_score", &[self.expert_score])
    }

    fn size_hint(&self) -> usize {
        4 * (self.obs.len() + self.action.len() + 2 * self.task_reward.len()) + 256
    }
}
