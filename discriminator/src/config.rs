//! [`DiscConfig`]: a discriminator's whole configuration (the task's dimensions and control
//! range, the seed, the run's [`DiscSettings`]) and its checks.

use serde::{Deserialize, Serialize};
use trgail_proto::{MAX_ACT_DIM, MAX_OBS_DIM};

use crate::error::DiscError;
use crate::settings::DiscSettings;

/// A discriminator's whole configuration: the task's dimensions and control range, the
/// seed, and the run's [`DiscSettings`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiscConfig {
    /// Observation width (23 for the arm task).
    pub obs_dim: usize,
    /// Lower action bound per dimension (actions are clipped to it); its length is the action
    /// width (7 for the arm task).
    pub act_low: Vec<f32>,
    /// Upper action bound per dimension.
    pub act_high: Vec<f32>,
    /// Seed of initialisation and batch sampling.
    pub seed: u64,
    /// Hyper-parameters and schedule.
    pub settings: DiscSettings,
}

impl Default for DiscConfig {
    /// The arm tasks' dimensions (obs 23, act 7) with a ±1 control range, seed 0 and the
    /// default settings.
    fn default() -> Self {
        Self {
            obs_dim: 23,
            act_low: vec![-1.0; 7],
            act_high: vec![1.0; 7],
            seed: 0,
            settings: DiscSettings::default(),
        }
    }
}

impl DiscConfig {
    /// Checks every field: widths within the wire protocol's bounds (so every snapshot
    /// validates), a finite action range with `act_low <= act_high`, and the settings
    /// ([`DiscSettings::validate`]).
    pub fn validate(&self) -> Result<(), DiscError> {
        let bad = |what: String| Err(DiscError::Config(what));
        let act_dim = self.act_low.len();
        if self.obs_dim == 0 || self.obs_dim > MAX_OBS_DIM as usize {
            return bad(format!("obs_dim {} (1..={MAX_OBS_DIM})", self.obs_dim));
        }
        if act_dim == 0 || act_dim > MAX_ACT_DIM as usize || self.act_high.len() != act_dim {
            return bad(format!(
                "act_low has {act_dim} and act_high {} values (1..={MAX_ACT_DIM}, equal)",
                self.act_high.len()
            ));
        }
        let range_ok = self
            .act_low
            .iter()
            .zip(&self.act_high)
            .all(|(l, h)| l.is_finite() && h.is_finite() && l <= h);
        if !range_ok {
            return bad("act_low and act_high must be finite with act_low <= act_high".into());
        }
        let goal = self.settings.success_goal;
        if self.settings.success_cells > 0 && goal.iter().any(|&c| c >= self.obs_dim) {
            return bad(format!(
                "success_goal {goal:?}: the goal's columns must be below obs_dim {}",
                self.obs_dim
            ));
        }
        self.check_ignored_columns()?;
        self.settings.validate()
    }

    /// `ignore_obs`: distinct columns below `obs_dim`, and at least one column left for D to
    /// read when it reads the observation alone.
    fn check_ignored_columns(&self) -> Result<(), DiscError> {
        let cols = &self.settings.ignore_obs;
        let mut seen = vec![false; self.obs_dim];
        for &c in cols {
            match seen.get_mut(c) {
                None => {
                    return Err(DiscError::Config(format!(
                        "ignore_obs {cols:?}: column {c} is not below obs_dim {}",
                        self.obs_dim
                    )))
                }
                Some(true) => {
                    return Err(DiscError::Config(format!("ignore_obs {cols:?}: column {c} is listed twice")))
                }
                Some(s) => *s = true,
            }
        }
        if !self.settings.inputs.uses_action() && seen.iter().all(|&s| s) {
            return Err(DiscError::Config(format!(
                "ignore_obs {cols:?} drops every column, and with inputs = \"obs\" D would read nothing"
            )));
        }
        Ok(())
    }
}
