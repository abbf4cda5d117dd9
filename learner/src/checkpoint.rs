//! Checkpoints: everything a [`Ppo`] needs to continue exactly where it stopped, in one
//! directory.
//!
//! ```text
//! <dir>/policy.safetensors     the policy VarMap (policy.l0.weight, …, policy.log_std)
//! <dir>/value.safetensors      the value VarMap (value.l0.weight, …, value.out.bias)
//! <dir>/optimizer.safetensors  Adam moments m.<var>, v.<var> of every variable above
//! <dir>/meta.json              format, config, spec, version, env_steps, Adam step count,
//!                              observation-normalizer and reward-scaler state, caller's extra
//! ```
//!
//! Each file is written to `<name>.tmp` and renamed into place, `meta.json` last, so a crash
//! mid-save leaves the previous checkpoint's `meta.json` and never a torn file (the files and
//! their errors are nets' [`checkpoint`](trgail_nets::checkpoint) helpers).
//!
//! The normalizer's and scaler's f64 state is written as shortest-roundtrip decimal strings
//! (`"0.1234"`, `"1e-300"`): serde_json's default number parser is only accurate to about an
//! ulp, and a resumed run should continue bit for bit.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};
use trgail_nets::checkpoint::{
    create_dir, read_meta, read_tensors, read_vars, write_json, write_tensors, write_vars,
};
use trgail_nets::{CheckpointError, ObsNormalizer};
use trgail_proto::{NetSpec, ObsNormState};

use crate::config::PpoConfig;
use crate::error::LearnerError;
use crate::ppo::Ppo;
use crate::reward_scale::RewardScaler;

/// Version of the checkpoint layout; a checkpoint of another format is refused.
pub const CHECKPOINT_FORMAT: u32 = 1;

/// File names inside a checkpoint directory.
pub const POLICY_FILE: &str = "policy.safetensors";
/// The value network's file.
pub const VALUE_FILE: &str = "value.safetensors";
pub use trgail_nets::checkpoint::{META_FILE, OPTIMIZER_FILE};

/// The contents of `meta.json`.
#[derive(Debug, Serialize, Deserialize)]
struct Meta {
    format: u32,
    config: PpoConfig,
    spec: NetSpec,
    version: u64,
    env_steps: u64,
    adam_step: u64,
    obs_norm: NormJson,
    reward_scaler: ScalerJson,
    #[serde(default)]
    extra: serde_json::Value,
}

/// An f64 as the shortest decimal string that parses back to the same bits.
#[derive(Debug, Clone, Copy)]
struct Exact(f64);

impl Serialize for Exact {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(&format_args!("{:?}", self.0))
    }
}

impl<'de> Deserialize<'de> for Exact {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let text = String::deserialize(d)?;
        text.parse::<f64>()
            .map(Exact)
            .map_err(|e| serde::de::Error::custom(format!("{text:?} is not a number: {e}")))
    }
}

fn exact(v: &[f64]) -> Vec<Exact> {
    v.iter().map(|&x| Exact(x)).collect()
}

fn plain(v: &[Exact]) -> Vec<f64> {
    v.iter().map(|x| x.0).collect()
}

/// [`ObsNormState`] with exact floats.
#[derive(Debug, Serialize, Deserialize)]
struct NormJson {
    count: Exact,
    mean: Vec<Exact>,
    var: Vec<Exact>,
    clip: f32,
}

impl From<&ObsNormState> for NormJson {
    fn from(s: &ObsNormState) -> Self {
        Self {
            count: Exact(s.count),
            mean: exact(&s.mean),
            var: exact(&s.var),
            clip: s.clip,
        }
    }
}

impl From<&NormJson> for ObsNormState {
    fn from(s: &NormJson) -> Self {
        Self {
            count: s.count.0,
            mean: plain(&s.mean),
            var: plain(&s.var),
            clip: s.clip,
        }
    }
}

/// [`RewardScaler`] with exact floats.
#[derive(Debug, Serialize, Deserialize)]
struct ScalerJson {
    gamma: Exact,
    clip: Exact,
    count: Exact,
    mean: Exact,
    var: Exact,
    returns: BTreeMap<String, Vec<Exact>>,
}

impl From<&RewardScaler> for ScalerJson {
    fn from(s: &RewardScaler) -> Self {
        Self {
            gamma: Exact(s.gamma),
            clip: Exact(s.clip),
            count: Exact(s.count),
            mean: Exact(s.mean),
            var: Exact(s.var),
            returns: s
                .returns
                .iter()
                .map(|(k, v)| (k.clone(), exact(v)))
                .collect(),
        }
    }
}

impl From<&ScalerJson> for RewardScaler {
    fn from(s: &ScalerJson) -> Self {
        Self {
            gamma: s.gamma.0,
            clip: s.clip.0,
            count: s.count.0,
            mean: s.mean.0,
            var: s.var.0,
            returns: s
                .returns
                .iter()
                .map(|(k, v)| (k.clone(), plain(v)))
                .collect(),
        }
    }
}

impl Ppo {
    /// Writes a checkpoint into `dir` (created if missing; an older checkpoint there is
    /// replaced). `extra` is stored as is in `meta.json` and handed back by
    /// [`Self::load_checkpoint`].
    pub fn save_checkpoint(
        &self,
        dir: &Path,
        extra: serde_json::Value,
    ) -> Result<(), LearnerError> {
        create_dir(dir)?;
        write_vars(&dir.join(POLICY_FILE), &self.policy_vars)?;
        write_vars(&dir.join(VALUE_FILE), &self.value_vars)?;
        write_tensors(&dir.join(OPTIMIZER_FILE), &self.adam.moments()?)?;
        let meta = Meta {
            format: CHECKPOINT_FORMAT,
            config: self.cfg.clone(),
            spec: self.spec.clone(),
            version: self.version,
            env_steps: self.env_steps,
            adam_step: self.adam.step_count(),
            obs_norm: self.obs_norm.state().into(),
            reward_scaler: (&self.reward_scaler).into(),
            extra,
        };
        Ok(write_json(&dir.join(META_FILE), &meta)?)
    }

    /// Restores a learner from a checkpoint directory: weights, Adam moments and step count,
    /// normalizer and scaler state, version and env steps, and the config it was trained
    /// with. Returns it with the `extra` metadata. A missing or corrupt file is an error
    /// naming the file.
    pub fn load_checkpoint(dir: &Path) -> Result<(Ppo, serde_json::Value), LearnerError> {
        let meta_path = dir.join(META_FILE);
        let meta: Meta = read_meta(&meta_path, &CHECKPOINT_FORMAT)?;
        let corrupt = CheckpointError::corrupt(&meta_path);
        let mut ppo = Ppo::new(meta.config, meta.spec).map_err(|e| corrupt(e.to_string()))?;
        read_vars(
            &mut ppo.policy_vars,
            &dir.join(POLICY_FILE),
            &ppo.spec.policy_tensors(),
        )?;
        read_vars(
            &mut ppo.value_vars,
            &dir.join(VALUE_FILE),
            &ppo.spec.value_tensors(),
        )?;
        let moments = read_tensors(&dir.join(OPTIMIZER_FILE), &ppo.adam.moment_names())?;
        ppo.adam.restore(&moments, meta.adam_step)?;

        ppo.obs_norm = ObsNormalizer::from_state((&meta.obs_norm).into(), ppo.spec.obs_dim)
            .map_err(|e| corrupt(format!("observation normalizer: {e}")))?;
        let s = RewardScaler::from(&meta.reward_scaler);
        if !(s.count.is_finite()
            && s.count > 0.0
            && s.var.is_finite()
            && s.var >= 0.0
            && s.mean.is_finite())
        {
            return Err(corrupt(format!(
                "reward scaler: count {}, mean {}, var {}",
                s.count, s.mean, s.var
            ))
            .into());
        }
        ppo.reward_scaler = s;
        ppo.version = meta.version;
        ppo.env_steps = meta.env_steps;
        Ok((ppo, meta.extra))
    }
}
