//! The policy (Gaussian MLP with a state-independent log-std) and value networks, built from a
//! `VarBuilder` path: the path is the checkpoint schema (see
//! [`NetSpec::policy_tensors`](trgail_proto::NetSpec::policy_tensors)).
//!
//! ```text
//! policy: obs_norm [B, obs] ─ l0 ─ tanh ─ l1 ─ tanh ─ mean ─► mean [B, act];  log_std [act]
//! value:  obs_norm [B, obs] ─ l0 ─ tanh ─ l1 ─ tanh ─ out  ─► value [B]
//! ```

use candle_core::{DType, Device, Tensor};
use candle_nn::{VarBuilder, VarMap};
use rand::Rng;

use crate::error::NetError;
use crate::init::{init_mlp, POLICY_HEAD_GAIN, VALUE_HEAD_GAIN};
use crate::layers::Mlp;
use trgail_proto::{NetSpec, POLICY_PREFIX, VALUE_PREFIX};

/// ln(2π).
pub const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// The Gaussian policy: `a ~ N(mean(obs_norm), diag(exp(log_std))²)`.
#[derive(Debug, Clone)]
pub struct PolicyNet {
    body: Mlp,
    log_std: Tensor,
    spec: NetSpec,
}

impl PolicyNet {
    /// The policy under `vb.pp("policy")` (`l{i}`, `mean`, `log_std`), shaped by `spec`.
    pub fn new(vb: &VarBuilder, spec: &NetSpec) -> candle_core::Result<Self> {
        let vb = vb.pp(POLICY_PREFIX);
        let act = spec.act_dim as usize;
        Ok(Self {
            body: Mlp::new(&vb, &spec.layer_dims(act), "mean")?,
            log_std: vb.get(act, "log_std")?,
            spec: spec.clone(),
        })
    }

    /// A new policy in `varmap` (which should hold no policy yet), orthogonally initialised:
    /// gain √2 hidden, 0.01 head, zero biases, `log_std` 0.
    pub fn init<R: Rng + ?Sized>(
        varmap: &mut VarMap,
        spec: &NetSpec,
        rng: &mut R,
    ) -> Result<Self, NetError> {
        spec.validate().map_err(NetError::Spec)?;
        let vb = VarBuilder::from_varmap(varmap, DType::F32, &Device::Cpu);
        let net =
            Self::new(&vb, spec).map_err(NetError::candle("creating the policy variables"))?;
        init_mlp(
            varmap,
            &spec.policy_tensors(),
            "mean",
            POLICY_HEAD_GAIN,
            rng,
        )?;
        Ok(net)
    }

    /// obs_norm: [B, obs_dim] f32 → mean: [B, act_dim].
    pub fn mean(&self, obs_norm: &Tensor) -> candle_core::Result<Tensor> {
        self.body.forward(obs_norm)
    }

    /// log_std: [act_dim].
    pub fn log_std(&self) -> &Tensor {
        &self.log_std
    }

    /// obs_norm: [B, obs_dim], actions: [B, act_dim] → log π(a | s): [B].
    pub fn log_prob(&self, obs_norm: &Tensor, actions: &Tensor) -> candle_core::Result<Tensor> {
        gaussian_log_prob(&self.mean(obs_norm)?, &self.log_std, actions)
    }

    /// Entropy of the (state-independent) action distribution: scalar.
    pub fn entropy(&self) -> candle_core::Result<Tensor> {
        gaussian_entropy(&self.log_std)
    }

    /// The architecture.
    pub fn spec(&self) -> &NetSpec {
        &self.spec
    }
}

/// The state-value network.
#[derive(Debug, Clone)]
pub struct ValueNet {
    body: Mlp,
}

impl ValueNet {
    /// The value network under `vb.pp("value")` (`l{i}`, `out`), shaped by `spec`.
    pub fn new(vb: &VarBuilder, spec: &NetSpec) -> candle_core::Result<Self> {
        let vb = vb.pp(VALUE_PREFIX);
        Ok(Self {
            body: Mlp::new(&vb, &spec.layer_dims(1), "out")?,
        })
    }

    /// A new value network in `varmap`, orthogonally initialised (gain √2 hidden, 1 head).
    pub fn init<R: Rng + ?Sized>(
        varmap: &mut VarMap,
        spec: &NetSpec,
        rng: &mut R,
    ) -> Result<Self, NetError> {
        spec.validate().map_err(NetError::Spec)?;
        let vb = VarBuilder::from_varmap(varmap, DType::F32, &Device::Cpu);
        let net = Self::new(&vb, spec).map_err(NetError::candle("creating the value variables"))?;
        init_mlp(varmap, &spec.value_tensors(), "out", VALUE_HEAD_GAIN, rng)?;
        Ok(net)
    }

    /// obs_norm: [B, obs_dim] f32 → V(s): [B].
    pub fn forward(&self, obs_norm: &Tensor) -> candle_core::Result<Tensor> {
        self.body.forward(obs_norm)?.squeeze(1)
    }
}

/// Diagonal Gaussian log-density: mean [B, A], log_std [A], actions [B, A] → [B]:
///
/// ```text
/// log π(a) = Σ_i −½ ((a_i − μ_i) / σ_i)² − log σ_i − ½ ln 2π
/// ```
///
/// The weighted sum of squares is a matrix product `(a − μ)² · exp(−2 log σ)`, so its backward
/// is two small GEMMs instead of candle's slow strided reductions.
pub fn gaussian_log_prob(
    mean: &Tensor,
    log_std: &Tensor,
    actions: &Tensor,
) -> candle_core::Result<Tensor> {
    let act = log_std.dim(0)?;
    let inv_var = (log_std * -2.0)?.exp()?.reshape((act, 1))?;
    let quad = (actions - mean)?.sqr()?.matmul(&inv_var)?.squeeze(1)?;
    let norm = (log_std.sum_all()? + 0.5 * act as f64 * LN_2PI)?;
    (quad * -0.5)?.broadcast_sub(&norm)
}

/// Diagonal Gaussian entropy: log_std [A] → scalar `Σ_i ½ ln(2πe) + log σ_i`.
pub fn gaussian_entropy(log_std: &Tensor) -> candle_core::Result<Tensor> {
    (log_std + 0.5 * (1.0 + LN_2PI))?.sum_all()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn init_follows_the_ppo_convention() {
        let spec = NetSpec::new(5, 3);
        let mut vm = VarMap::new();
        let mut rng = rand::rngs::StdRng::seed_from_u64(0);
        let net = PolicyNet::init(&mut vm, &spec, &mut rng).unwrap();
        let data = vm.data().lock().unwrap();
        let mut names: Vec<_> = data.keys().cloned().collect();
        names.sort();
        let mut want: Vec<_> = spec.policy_tensors().into_iter().map(|(n, _)| n).collect();
        want.sort();
        assert_eq!(names, want);
        // Head rows have norm 0.01 (orthonormal rows × gain), l0 rows √2 (64 rows of length 5 are
        // too many to be orthonormal: columns are, so Σ of squares = 5 · 2 over the matrix).
        let head = data["policy.mean.weight"]
            .as_tensor()
            .sqr()
            .unwrap()
            .sum(1)
            .unwrap();
        for v in head.to_vec1::<f32>().unwrap() {
            assert!((v - 1e-4).abs() < 1e-8, "{v}");
        }
        let l0: f32 = data["policy.l0.weight"]
            .as_tensor()
            .sqr()
            .unwrap()
            .sum_all()
            .unwrap()
            .to_scalar()
            .unwrap();
        assert!((l0 - 10.0).abs() < 1e-4, "{l0}");
        let zeros = |n: &str| {
            data[n]
                .as_tensor()
                .abs()
                .unwrap()
                .sum_all()
                .unwrap()
                .to_scalar::<f32>()
                .unwrap()
        };
        assert_eq!(
            zeros("policy.l0.bias") + zeros("policy.mean.bias") + zeros("policy.log_std"),
            0.0
        );
        drop(data);
        // The net sees the written values: with a tiny head, mean ≈ 0.
        let obs = Tensor::ones((2, 5), DType::F32, &Device::Cpu).unwrap();
        let mean = net.mean(&obs).unwrap();
        assert_eq!(mean.dims(), [2, 3]);
        let m = mean
            .abs()
            .unwrap()
            .max_keepdim(1)
            .unwrap()
            .flatten_all()
            .unwrap()
            .to_vec1::<f32>()
            .unwrap();
        // |mean_i| <= ‖head row‖ · ‖h‖ <= 0.01 · √64 = 0.08 (Cauchy–Schwarz, |tanh| <= 1).
        assert!(m.iter().all(|&v| v > 0.0 && v <= 0.08), "{m:?}");
    }

    #[test]
    fn log_prob_and_entropy_match_the_closed_form() {
        // A = 2, mean (0, 1), log_std (0, ln 2), action (1, 2):
        // z = (1, 0.5); log π = −½(1 + 0.25) − (0 + ln 2) − ln 2π
        //               = −0.625 − 0.693147 − 1.837877 = −3.156024.
        let dev = Device::Cpu;
        let mean = Tensor::new(&[[0.0f32, 1.0], [1.0, 2.0]], &dev).unwrap();
        let log_std = Tensor::new(&[0.0f32, std::f32::consts::LN_2], &dev).unwrap();
        let actions = Tensor::new(&[[1.0f32, 2.0], [1.0, 2.0]], &dev).unwrap();
        let lp = gaussian_log_prob(&mean, &log_std, &actions)
            .unwrap()
            .to_vec1::<f32>()
            .unwrap();
        let ln2 = std::f64::consts::LN_2;
        let want0 = -0.625 - ln2 - LN_2PI;
        // Row 1 sits at the mean: log π = −ln 2 − ln 2π.
        let want1 = -ln2 - LN_2PI;
        assert!((f64::from(lp[0]) - want0).abs() < 1e-6, "{lp:?}");
        assert!((f64::from(lp[1]) - want1).abs() < 1e-6, "{lp:?}");
        // H = 2 · ½ ln(2πe) + ln 2 = (1 + 1.837877) + 0.693147 = 3.531024.
        let h: f32 = gaussian_entropy(&log_std).unwrap().to_scalar().unwrap();
        assert!((f64::from(h) - (1.0 + LN_2PI + ln2)).abs() < 1e-6, "{h}");
    }

    #[test]
    fn value_net_gives_one_value_per_row() {
        let spec = NetSpec {
            hidden: vec![8],
            ..NetSpec::new(3, 2)
        };
        let mut vm = VarMap::new();
        let v = ValueNet::init(&mut vm, &spec, &mut rand::rngs::StdRng::seed_from_u64(1)).unwrap();
        let obs = Tensor::zeros((4, 3), DType::F32, &Device::Cpu).unwrap();
        // Zero input and zero biases: every value is exactly 0.
        assert_eq!(v.forward(&obs).unwrap().to_vec1::<f32>().unwrap(), [0.0; 4]);
    }
}
