//! [`NetSpec`]: the architecture a snapshot's weights belong to, and the tensor names and shapes
//! it implies (the checkpoint schema).

use serde::{Deserialize, Serialize};

use crate::error::ValidationError;
use crate::fragment::{MAX_ACT_DIM, MAX_OBS_DIM};
use crate::validate::check_dim;

/// Path of the policy's tensors (`policy.l0.weight`, …): the prefix of
/// [`NetSpec::policy_tensors`].
pub const POLICY_PREFIX: &str = "policy";
/// Path of the value network's tensors (`value.l0.weight`, …).
pub const VALUE_PREFIX: &str = "value";

/// Most hidden layers a [`NetSpec`] may have.
pub const MAX_HIDDEN_LAYERS: usize = 8;
/// Widest hidden layer a [`NetSpec`] may have.
pub const MAX_HIDDEN_WIDTH: u32 = 4096;

/// Hidden-layer nonlinearity.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[non_exhaustive]
pub enum Activation {
    /// `tanh` (the networks compute it with a rational approximation within 1e-6 of it).
    #[default]
    Tanh,
}

/// The architecture of the policy and value MLPs: `obs_dim → hidden[0] → … → out`.
///
/// Valid when `1 <= obs_dim <= MAX_OBS_DIM`, `1 <= act_dim <= MAX_ACT_DIM`, at most
/// [`MAX_HIDDEN_LAYERS`] hidden layers, each `1..=MAX_HIDDEN_WIDTH` wide.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct NetSpec {
    /// Observation width (the network's input).
    pub obs_dim: u32,
    /// Action width (the policy's output).
    pub act_dim: u32,
    /// Hidden-layer widths, input side first; default `[64, 64]`.
    #[serde(default = "default_hidden")]
    pub hidden: Vec<u32>,
    /// Hidden-layer nonlinearity.
    #[serde(default)]
    pub activation: Activation,
}

impl Default for NetSpec {
    /// `NetSpec::new(1, 1)`: set `obs_dim` and `act_dim`.
    fn default() -> Self {
        Self::new(1, 1)
    }
}

fn default_hidden() -> Vec<u32> {
    vec![64, 64]
}

impl NetSpec {
    /// A spec of the default architecture (`[64, 64]`, tanh) for these dimensions.
    pub fn new(obs_dim: u32, act_dim: u32) -> Self {
        Self {
            obs_dim,
            act_dim,
            hidden: default_hidden(),
            activation: Activation::Tanh,
        }
    }

    /// Checks every dimension against its bound.
    pub fn validate(&self) -> Result<(), ValidationError> {
        check_dim("spec.obs_dim", self.obs_dim, 1, MAX_OBS_DIM)?;
        check_dim("spec.act_dim", self.act_dim, 1, MAX_ACT_DIM)?;
        let layers = u32::try_from(self.hidden.len()).unwrap_or(u32::MAX);
        check_dim("spec.hidden.len", layers, 0, MAX_HIDDEN_LAYERS as u32)?;
        for &width in &self.hidden {
            check_dim("spec.hidden", width, 1, MAX_HIDDEN_WIDTH)?;
        }
        Ok(())
    }

    /// `(in, out)` of every layer of an MLP with `out_dim` outputs, hidden layers first.
    pub fn layer_dims(&self, out_dim: usize) -> Vec<(usize, usize)> {
        mlp_dims(
            self.obs_dim as usize,
            self.hidden.iter().map(|&h| h as usize),
            out_dim,
        )
    }

    /// Every tensor of the policy, `(name, shape)`, as the policy network (`trgail_nets::PolicyNet`)
    /// names them: `policy.l{i}.weight [h_i, in]`, `policy.l{i}.bias [h_i]`,
    /// `policy.mean.weight [act, h_last]`, `policy.mean.bias [act]`, `policy.log_std [act]`.
    pub fn policy_tensors(&self) -> Vec<(String, Vec<usize>)> {
        let act = self.act_dim as usize;
        let mut out = mlp_tensors(POLICY_PREFIX, "mean", &self.layer_dims(act));
        out.push((format!("{}.log_std", POLICY_PREFIX), vec![act]));
        out
    }

    /// Every tensor of the value network, `(name, shape)`: `value.l{i}.*` and
    /// `value.out.weight [1, h_last]`, `value.out.bias [1]`.
    pub fn value_tensors(&self) -> Vec<(String, Vec<usize>)> {
        mlp_tensors(VALUE_PREFIX, "out", &self.layer_dims(1))
    }

    /// Number of policy parameters.
    pub fn policy_params(&self) -> usize {
        self.policy_tensors()
            .iter()
            .map(|(_, s)| s.iter().product::<usize>())
            .sum()
    }
}

/// `(in, out)` of every layer of an MLP from `input` through the widths `hidden` to `output`,
/// the head last.
pub fn mlp_dims(
    input: usize,
    hidden: impl IntoIterator<Item = usize>,
    output: usize,
) -> Vec<(usize, usize)> {
    let mut dims = Vec::new();
    let mut from = input;
    for h in hidden {
        dims.push((from, h));
        from = h;
    }
    dims.push((from, output));
    dims
}

/// `(name, shape)` of the weights and biases of the layers `dims` (`(in, out)`, the last one the
/// head) under `prefix`: `prefix.l{i}.weight [out, in]`, `prefix.l{i}.bias [out]`, then
/// `prefix.head.weight`, `prefix.head.bias`. The schema of every MLP the project saves.
pub fn mlp_tensors(prefix: &str, head: &str, dims: &[(usize, usize)]) -> Vec<(String, Vec<usize>)> {
    let mut out = Vec::with_capacity(2 * dims.len());
    for (i, &(input, output)) in dims.iter().enumerate() {
        let name = if i + 1 == dims.len() {
            head.to_string()
        } else {
            format!("l{i}")
        };
        out.push((format!("{prefix}.{name}.weight"), vec![output, input]));
        out.push((format!("{prefix}.{name}.bias"), vec![output]));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_spec_names_and_shapes() {
        let spec = NetSpec::new(23, 7);
        assert_eq!(spec.validate(), Ok(()));
        let names: Vec<_> = spec
            .policy_tensors()
            .into_iter()
            .map(|(n, s)| format!("{n}{s:?}"))
            .collect();
        assert_eq!(
            names,
            [
                "policy.l0.weight[64, 23]",
                "policy.l0.bias[64]",
                "policy.l1.weight[64, 64]",
                "policy.l1.bias[64]",
                "policy.mean.weight[7, 64]",
                "policy.mean.bias[7]",
                "policy.log_std[7]",
            ]
        );
        let value: Vec<_> = spec.value_tensors().into_iter().map(|(n, _)| n).collect();
        assert_eq!(value.last().map(String::as_str), Some("value.out.bias"));
        // 23*64+64 + 64*64+64 + 64*7+7 + 7
        assert_eq!(spec.policy_params(), 1536 + 4160 + 455 + 7);
    }

    #[test]
    fn bounds_are_checked() {
        let mut spec = NetSpec::new(0, 7);
        assert!(matches!(
            spec.validate(),
            Err(ValidationError::Dim {
                field: "spec.obs_dim",
                ..
            })
        ));
        spec.obs_dim = 3;
        spec.hidden = vec![64; MAX_HIDDEN_LAYERS + 1];
        assert!(matches!(
            spec.validate(),
            Err(ValidationError::Dim {
                field: "spec.hidden.len",
                ..
            })
        ));
        spec.hidden = vec![0];
        assert!(matches!(
            spec.validate(),
            Err(ValidationError::Dim {
                field: "spec.hidden",
                ..
            })
        ));
        spec.hidden = vec![];
        assert_eq!(spec.validate(), Ok(()));
        assert_eq!(spec.layer_dims(7), [(3, 7)]);
    }

    #[test]
    fn serde_defaults() {
        let spec: NetSpec = serde_json::from_str(r#"{"obs_dim": 4, "act_dim": 2}"#).unwrap();
        assert_eq!(spec, NetSpec::new(4, 2));
        let text = serde_json::to_string(&spec).unwrap();
        assert!(text.contains(r#""activation":"tanh""#), "{text}");
    }
}
