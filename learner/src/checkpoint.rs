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
//! mid-save leaves the previous checkpoint's `meta.json` and never a torn file.
//!
//! The normalizer's and scaler's f64 state is written as shortest-roundtrip decimal strings
//! (`"0.1234"`, `"1e-300"`): serde_json's default number parser is only accurate to about an
//! ulp, and a resumed run should continue bit for bit.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use candle_core::{Device, Tensor};
use candle_nn::VarMap;
use serde::{Deserialize, Serialize};
use trgail_proto::nets::{
    load_checked, tensors_to_bytes, varmap_to_bytes, NetSpec, ObsNormState, ObsNormalizer,
};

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
/// The optimizer's file.
pub const OPTIMIZER_FILE: &str = "optimizer.safetensors";
/// The metadata file.
pub const META_FILE: &str = "meta.json";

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
        std::fs::create_dir_all(dir).map_err(|source| LearnerError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
        write_atomic(&dir.join(POLICY_FILE), &varmap_to_bytes(&self.policy_vars)?)?;
        write_atomic(&dir.join(VALUE_FILE), &varmap_to_bytes(&self.value_vars)?)?;
        write_atomic(
            &dir.join(OPTIMIZER_FILE),
            &tensors_to_bytes(&self.adam.moments()?)?,
        )?;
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
        let path = dir.join(META_FILE);
        let json = serde_json::to_vec_pretty(&meta).map_err(|source| LearnerError::Json {
            path: path.clone(),
            source,
        })?;
        write_atomic(&path, &json)
    }

    /// Restores a learner from a checkpoint directory: weights, Adam moments and step count,
    /// normalizer and scaler state, version and env steps, and the config it was trained
    /// with. Returns it with the `extra` metadata. A missing or corrupt file is an error
    /// naming the file.
    pub fn load_checkpoint(dir: &Path) -> Result<(Ppo, serde_json::Value), LearnerError> {
        let meta_path = dir.join(META_FILE);
        let meta: Meta =
            serde_json::from_slice(&read(&meta_path)?).map_err(|source| LearnerError::Json {
                path: meta_path.clone(),
                source,
            })?;
        let corrupt = |reason: String| LearnerError::Checkpoint {
            path: meta_path.clone(),
            reason,
        };
        if meta.format != CHECKPOINT_FORMAT {
            return Err(corrupt(format!(
                "format {}, this build reads {CHECKPOINT_FORMAT}",
                meta.format
            )));
        }
        let mut ppo = Ppo::new(meta.config, meta.spec).map_err(|e| corrupt(e.to_string()))?;
        load_vars(
            &mut ppo.policy_vars,
            &dir.join(POLICY_FILE),
            &ppo.spec.policy_tensors(),
        )?;
        load_vars(
            &mut ppo.value_vars,
            &dir.join(VALUE_FILE),
            &ppo.spec.value_tensors(),
        )?;

        let opt_path = dir.join(OPTIMIZER_FILE);
        let moments =
            load_checked(&read(&opt_path)?, &ppo.adam.moment_names()).map_err(|source| {
                LearnerError::CheckpointWeights {
                    path: opt_path.clone(),
                    source,
                }
            })?;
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
            )));
        }
        ppo.reward_scaler = s;
        ppo.version = meta.version;
        ppo.env_steps = meta.env_steps;
        Ok((ppo, meta.extra))
    }
}

/// Sets every variable of `vars` from the safetensors file at `path`, checked against `expected`.
fn load_vars(
    vars: &mut VarMap,
    path: &Path,
    expected: &[(String, Vec<usize>)],
) -> Result<(), LearnerError> {
    let tensors =
        load_checked(&read(path)?, expected).map_err(|source| LearnerError::CheckpointWeights {
            path: path.to_path_buf(),
            source,
        })?;
    for (name, t) in tensors {
        let value = Tensor::from_vec(t.data, t.shape, &Device::Cpu)
            .map_err(LearnerError::candle("building a checkpoint tensor"))?;
        vars.set_one(&name, &value)
            .map_err(LearnerError::candle("restoring a checkpoint variable"))?;
    }
    Ok(())
}

fn read(path: &Path) -> Result<Vec<u8>, LearnerError> {
    std::fs::read(path).map_err(|source| LearnerError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Writes `bytes` to `path.tmp`, then renames it to `path`.
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), LearnerError> {
    let mut tmp: PathBuf = path.to_path_buf();
    tmp.as_mut_os_string().push(".tmp");
    std::fs::write(&tmp, bytes).map_err(|source| LearnerError::Io {
        path: tmp.clone(),
        source,
    })?;
    std::fs::rename(&tmp, path).map_err(|source| LearnerError::Io {
        path: path.to_path_buf(),
        source,
    })
}
