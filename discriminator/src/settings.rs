//! [`DiscSettings`]: every setting of the discriminator, as a run config's `[disc]` section
//! holds it, with its defaults in one [`Default`].

use serde::{Deserialize, Serialize};
use trgail_proto::{MAX_HIDDEN_LAYERS, MAX_HIDDEN_WIDTH};

use crate::coverage::MAX_GOAL_CELLS;
use crate::error::DiscError;

/// What the discriminator reads of a transition.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DiscInputs {
    /// `D(s, a)`: the normalized observation and the scaled action (GAIL as published).
    #[default]
    ObsAction,
    /// `D(s)`: the normalized observation alone, as in imitation from observation (GAIfO;
    /// the `imitation` library's reward nets with `use_action=False`): the expert's action
    /// noise is invisible to D, which can then only tell the two sides apart by the states
    /// they reach.
    Obs,
}

impl DiscInputs {
    /// Whether D reads the action.
    pub fn uses_action(self) -> bool {
        matches!(self, DiscInputs::ObsAction)
    }

    /// D's input width for a task of `obs_dim` and `act_dim`.
    pub fn width(self, obs_dim: usize, act_dim: usize) -> usize {
        obs_dim + if self.uses_action() { act_dim } else { 0 }
    }
}

impl std::str::FromStr for DiscInputs {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "obs-action" => Ok(DiscInputs::ObsAction),
            "obs" => Ok(DiscInputs::Obs),
            _ => Err(format!("unknown discriminator inputs {s:?}: expected obs-action or obs")),
        }
    }
}

/// The discriminator's hyper-parameters and training schedule. Every field has a default; in a
/// TOML or JSON file, unknown keys are an error.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DiscSettings {
    /// Adam learning rate (at the start of the run when `anneal_lr`).
    pub lr: f64,
    /// Anneal `lr` linearly to 0 over the run, on the policy's schedule: at policy version
    /// `v` of `U` updates in all, `lr · (1 − v/U)` (the learner anneals its own the same way).
    pub anneal_lr: bool,
    /// The global gradient norm is clipped to this before each Adam step (> 0).
    pub max_grad_norm: f64,
    /// Rows per training step: half expert, half agent (≥ 2).
    pub batch: usize,
    /// Hidden layer widths.
    pub hidden: Vec<usize>,
    /// Weight of the zero-centred gradient penalty `E‖∂logit/∂x‖²` on expert rows (0 = off).
    /// The default, 10, with `entropy_bonus` 1e-3, keeps D from saturating: without either,
    /// mean D on the agent's data fell to ~0.03 on Thrower (README, "Calibrating the
    /// discriminator").
    pub grad_penalty: f64,
    /// Weight of the Bernoulli entropy of D, subtracted from the loss (0 = off).
    pub entropy_bonus: f64,
    /// One-sided label smoothing: expert rows get the target `1 − label_smoothing` instead of
    /// 1, so D gains nothing from pushing expert logits to +∞ (0 = off, < 0.5).
    pub label_smoothing: f64,
    /// Most recent agent transitions kept for training.
    pub agent_replay: usize,
    /// Observations are clipped to `[-obs_clip, obs_clip]` after normalization.
    pub obs_clip: f32,
    /// Training steps per PPO update: the service takes one step per
    /// `samples_per_update / steps_per_update` new agent transitions, where
    /// `samples_per_update` is the learner's (the run's `steps_per_update`, resolved).
    pub steps_per_update: usize,
    /// Publish a snapshot (and report metrics) every this many training steps.
    pub publish_every: u64,
    /// What D reads: `obs-action` (the default) or `obs`.
    pub inputs: DiscInputs,
    /// Gaussian noise added to the expert rows' actions at every training draw, as a multiple
    /// of the agent policy's current geometric-mean σ (estimated from the log-probabilities
    /// its actors send; see `AgentNoise`), in raw action units before D's clipping and
    /// scaling. At 1 both sides carry the agent's sampling noise, so D cannot tell them
    /// apart by noise level alone and must look at where the actions are centred; with
    /// sampled demonstrations the expert side also keeps its own noise. 0 = off. The σ
    /// estimate is not checkpointed: a restored discriminator takes it afresh from the next
    /// fragment, so with this on a resumed run is not bit-identical to an uninterrupted one.
    pub expert_noise: f64,
    /// Most of the expert half of every training batch drawn from the agent's own episodes
    /// that achieved the task (any step with a task reward above 0): those episodes join the
    /// demonstrations, each row as likely to be drawn as a demonstration row, until their
    /// rows make up this share of the expert half. The task reward then decides which agent behaviour
    /// D counts as expert, so a goal the demonstrations never reached is rewarded once the
    /// agent reaches it (as in self-imitation GAIL). Only for algorithms with a task reward
    /// (trgail, trgail+bc). 0 = off, < 1. The episodes are not checkpointed: a restored
    /// discriminator collects them afresh.
    pub success_share: f64,
    /// Most rows of successful agent episodes kept (the oldest are overwritten), for
    /// `success_share`.
    pub success_replay: usize,
    /// Scales `success_share` by how much of the goal square the held successful episodes
    /// cover: the square (the bounding box of the goal over the agent's rows) is cut into
    /// this many cells per axis, and the share is multiplied by the fraction of cells that
    /// hold a successful episode's goal (see `GoalCoverage`). So successes bunched on the
    /// goals found first cannot outweigh the demonstrations, while successes across the
    /// whole square count in full. 0 = off (every success counts), at most 32.
    pub success_cells: usize,
    /// The observation columns of the goal's x and y, for `success_cells` (20 and 21 in every
    /// trgail task).
    pub success_goal: [usize; 2],
    /// Observation columns D does not read (0-based, each below `obs_dim`): they enter D as 0
    /// while it trains, and the first layer's weights on them start and stay 0, so every
    /// snapshot scores rows that differ only in these columns alike. Dropping the goal's
    /// columns (`[20, 21, 22]` in every trgail task) leaves D to judge the arm's and the
    /// object's motion whatever the goal, so it cannot tell the demonstrations' few goals from
    /// the agent's others; the task reward then decides where the motion must aim. On Striker
    /// and Thrower that moved no TRGAIL score beyond the seed spread (README, "A discriminator
    /// blind to the goal"). Empty = D reads every column (the default).
    pub ignore_obs: Vec<usize>,
}

impl Default for DiscSettings {
    fn default() -> Self {
        Self {
            lr: 3e-4,
            anneal_lr: false,
            max_grad_norm: 10.0,
            batch: 512,
            hidden: vec![64, 64],
            grad_penalty: 10.0,
            entropy_bonus: 1e-3,
            label_smoothing: 0.0,
            agent_replay: 50_000,
            obs_clip: trgail_nets::DEFAULT_OBS_CLIP,
            steps_per_update: 8,
            publish_every: 2,
            inputs: DiscInputs::ObsAction,
            expert_noise: 0.0,
            success_share: 0.0,
            success_replay: 20_000,
            success_cells: 0,
            success_goal: [20, 21],
            ignore_obs: Vec::new(),
        }
    }
}

impl DiscSettings {
    /// Checks every field: `batch >= 2`, positive finite `lr`, `max_grad_norm` and
    /// `obs_clip`, non-negative finite regularizer weights and `expert_noise`, hidden widths within the wire
    /// protocol's bounds (so every snapshot validates), `label_smoothing` in `[0, 0.5)`,
    /// `steps_per_update` and `publish_every` at least 1, `success_share` in `[0, 1)` with a
    /// non-empty `success_replay`, `success_cells` at most [`MAX_GOAL_CELLS`].
    pub fn validate(&self) -> Result<(), DiscError> {
        let bad = |what: String| Err(DiscError::Config(what));
        let widths_ok = self.hidden.len() <= MAX_HIDDEN_LAYERS
            && self
                .hidden
                .iter()
                .all(|h| (1..=MAX_HIDDEN_WIDTH as usize).contains(h));
        if self.hidden.is_empty() || !widths_ok {
            return bad(format!(
                "hidden {:?} (1..={MAX_HIDDEN_LAYERS} layers of 1..={MAX_HIDDEN_WIDTH})",
                self.hidden
            ));
        }
        let positive = |x: f64| x.is_finite() && x > 0.0;
        let weight = |x: f64| x.is_finite() && x >= 0.0;
        if self.batch < 2
            || !positive(self.lr)
            || !positive(self.max_grad_norm)
            || !positive(f64::from(self.obs_clip))
            || !weight(self.grad_penalty)
            || !weight(self.entropy_bonus)
            || !weight(self.expert_noise)
        {
            return bad(format!(
                "batch {} (>= 2), lr {}, max_grad_norm {}, obs_clip {} (> 0), \
                 grad_penalty {}, entropy_bonus {}, expert_noise {} (>= 0)",
                self.batch,
                self.lr,
                self.max_grad_norm,
                self.obs_clip,
                self.grad_penalty,
                self.entropy_bonus,
                self.expert_noise
            ));
        }
        if !(0.0..1.0).contains(&self.success_share) {
            return bad(format!("success_share {} (0 <= x < 1)", self.success_share));
        }
        if self.success_share > 0.0 && self.success_replay == 0 {
            return bad("success_replay must be at least 1 when success_share > 0".into());
        }
        if self.success_cells > MAX_GOAL_CELLS {
            return bad(format!("success_cells {} (0..={MAX_GOAL_CELLS})", self.success_cells));
        }
        if !(0.0..0.5).contains(&self.label_smoothing) {
            return bad(format!("label_smoothing {} (0 <= x < 0.5)", self.label_smoothing));
        }
        if self.steps_per_update == 0 || self.publish_every == 0 {
            return bad(format!(
                "steps_per_update {} and publish_every {} must be at least 1",
                self.steps_per_update, self.publish_every
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_files_fill_them() {
        DiscSettings::default().validate().unwrap();
        let s: DiscSettings = serde_json::from_str(r#"{"lr": 1e-3, "hidden": [32]}"#).unwrap();
        assert_eq!((s.lr, s.hidden.clone()), (1e-3, vec![32]));
        assert_eq!(s.batch, DiscSettings::default().batch);
        assert!(serde_json::from_str::<DiscSettings>(r#"{"batchh": 4}"#).is_err());
        let s: DiscSettings = serde_json::from_str(r#"{"inputs": "obs"}"#).unwrap();
        assert_eq!(s.inputs, DiscInputs::Obs);
        assert!(serde_json::from_str::<DiscSettings>(r#"{"inputs": "action"}"#).is_err());
        let s: DiscSettings = serde_json::from_str(r#"{"ignore_obs": [20, 21, 22]}"#).unwrap();
        assert_eq!((s.ignore_obs, DiscSettings::default().ignore_obs), (vec![20, 21, 22], vec![]));
        assert!(serde_json::from_str::<DiscSettings>(r#"{"ignore_obs": [-1]}"#).is_err());
        assert_eq!(("obs".parse(), "obs-action".parse()), (Ok(DiscInputs::Obs), Ok(DiscInputs::ObsAction)));
        assert!("state".parse::<DiscInputs>().unwrap_err().contains("obs-action or obs"));
        assert_eq!((DiscInputs::Obs.width(23, 7), DiscInputs::ObsAction.width(23, 7)), (23, 30));
        for bad in [
            DiscSettings { steps_per_update: 0, ..DiscSettings::default() },
            DiscSettings { label_smoothing: 0.5, ..DiscSettings::default() },
            DiscSettings { label_smoothing: f64::NAN, ..DiscSettings::default() },
            DiscSettings { publish_every: 0, ..DiscSettings::default() },
            DiscSettings { batch: 1, ..DiscSettings::default() },
            DiscSettings { expert_noise: -1.0, ..DiscSettings::default() },
            DiscSettings { expert_noise: f64::INFINITY, ..DiscSettings::default() },
            DiscSettings { hidden: vec![], ..DiscSettings::default() },
            DiscSettings { success_share: 1.0, ..DiscSettings::default() },
            DiscSettings { success_share: f64::NAN, ..DiscSettings::default() },
            DiscSettings { success_share: 0.5, success_replay: 0, ..DiscSettings::default() },
            DiscSettings { success_cells: 33, ..DiscSettings::default() },
        ] {
            assert!(matches!(bad.validate(), Err(DiscError::Config(_))), "{bad:?}");
        }
    }
}
