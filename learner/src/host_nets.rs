//! [`HostNets`]: the minibatch step's two networks on the host. Both MLPs' forward and
//! backward passes run through [`HostMlp`] (register-blocked products, no tensors), reading
//! the weights from the optimizer's host copy ([`Adam::value`]) and leaving the gradients in
//! its parameter order for [`Adam::step_host`]:
//!
//! ```text
//! rows of the batch ─ gather ─► X ─ policy ─► μ [B × A]     (log σ read from Adam)
//!                                 └ value  ─► V [B]
//! ∂L/∂μ, ∂L/∂log σ, ∂L/∂V ─ backward ─► every parameter's gradient, in Adam's order
//! ```

use trgail_nets::gemm::{copy_short, pad_rows, zeroed};
use trgail_nets::{gaussian, with_layer_grads, Adam, HostMlp, LayerParams};
use trgail_proto::NetSpec;

use crate::error::LearnerError;
use crate::loss::{ppo_loss_direct, LossCoefs, LossGrads, LossSlices};

/// A minibatch's samples besides the observations ([`HostNets::load_rows`]), in the same
/// order: what the PPO loss compares the networks' outputs with.
#[derive(Debug, Clone, Copy)]
pub struct Targets<'a> {
    /// The actions taken, [B × A] row-major.
    pub actions: &'a [f32],
    /// The behaviour policy's recorded log π(a | s), [B].
    pub old_logp: &'a [f32],
    /// Advantages (already normalized, if that is wanted), [B].
    pub advantages: &'a [f32],
    /// V(s) before the update, [B].
    pub old_values: &'a [f32],
    /// Value targets, [B].
    pub returns: &'a [f32],
}

/// Rows per forward pass of [`HostNets::values_of`]: its buffers stay in cache.
pub const VALUE_CHUNK: usize = 256;

/// One network's passes and where its layers' parameters sit in the optimizer.
#[derive(Debug, Clone)]
struct Net {
    mlp: HostMlp,
    /// Per layer (the head last): the optimizer positions of its weight and bias.
    layers: Vec<(usize, usize)>,
    /// The gradient of the output, `[rows × output_stride]`.
    d_out: Vec<f32>,
}

impl Net {
    fn new(tensors: &[(String, Vec<usize>)], dims: &[(usize, usize)], adam: &Adam) -> Result<Self, LearnerError> {
        Ok(Self { mlp: HostMlp::new(dims), layers: adam.layer_positions(tensors)?, d_out: Vec::new() })
    }

    fn params<'a>(&self, adam: &'a Adam) -> Vec<LayerParams<'a>> {
        adam.layer_params(&self.layers)
    }

    /// This network's gradients from `self.d_out` into `grads` (the optimizer's order).
    fn backward(&mut self, adam: &Adam, x: &[f32], grads: &mut [Vec<f32>]) {
        let params = adam.layer_params(&self.layers);
        let (mlp, d_out) = (&mut self.mlp, &self.d_out);
        with_layer_grads(grads, &self.layers, |views| mlp.backward(&params, x, d_out, views));
    }
}

/// The policy and value networks' minibatch passes on the host, with their buffers.
#[derive(Debug, Clone)]
pub struct HostNets {
    policy: Net,
    value: Net,
    /// The optimizer position of `policy.log_std`.
    log_std: usize,
    obs_dim: usize,
    act_dim: usize,
    rows: usize,
    /// The minibatch's observations, `[rows × input_stride]`.
    x: Vec<f32>,
    /// μ `[rows × act]`, V `[rows]`: the last forward pass's outputs.
    mean: Vec<f32>,
    values: Vec<f32>,
    /// Every parameter's gradient, in the optimizer's order.
    grads: Vec<Vec<f32>>,
}

impl HostNets {
    /// The passes of `spec`'s policy and value networks, whose parameters `adam` optimizes
    /// under the names of [`NetSpec::policy_tensors`] and [`NetSpec::value_tensors`].
    pub fn new(spec: &NetSpec, adam: &Adam) -> Result<Self, LearnerError> {
        let (obs_dim, act_dim) = (spec.obs_dim as usize, spec.act_dim as usize);
        let policy_tensors = spec.policy_tensors();
        let (log_std_name, mlp_tensors) = policy_tensors.split_last().ok_or_else(|| LearnerError::Config {
            field: "spec",
            reason: "has no policy tensors".into(),
        })?;
        let policy = Net::new(mlp_tensors, &spec.layer_dims(act_dim), adam)?;
        let value = Net::new(&spec.value_tensors(), &spec.layer_dims(1), adam)?;
        let log_std = adam.position(&log_std_name.0).ok_or_else(|| LearnerError::Config {
            field: "optimizer",
            reason: format!("has no parameter {}", log_std_name.0),
        })?;
        let grads = (0..adam.len()).map(|i| vec![0.0; adam.value(i).len()]).collect();
        Ok(Self {
            policy,
            value,
            log_std,
            obs_dim,
            act_dim,
            rows: 0,
            x: Vec::new(),
            mean: Vec::new(),
            values: Vec::new(),
            grads,
        })
    }

    /// Loads the minibatch: rows `rows` of `obs` (`[n × obs_dim]`, normalized), in order.
    ///
    /// # Panics
    ///
    /// If a row index is out of `obs` (the caller's permutation is of its own batch).
    pub fn load_rows(&mut self, obs: &[f32], rows: &[u32]) {
        let (od, stride) = (self.obs_dim, self.policy.mlp.input_stride());
        self.rows = rows.len();
        pad_rows(rows.iter().map(|&r| &obs[r as usize * od..(r as usize + 1) * od]), stride, &mut self.x);
    }

    /// The forward pass of both networks on the loaded rows, with the optimizer's current
    /// weights; read the outputs with [`Self::mean`], [`Self::values`], [`Self::log_std`].
    pub fn forward(&mut self, adam: &Adam) {
        let (rows, ad) = (self.rows, self.act_dim);
        let params = self.policy.params(adam);
        let so = self.policy.mlp.output_stride();
        let out = self.policy.mlp.forward(&params, &self.x, rows);
        zeroed(&mut self.mean, rows * ad);
        for (mean, row) in self.mean.chunks_exact_mut(ad.max(1)).zip(out.chunks_exact(so)) {
            copy_short(mean, &row[..ad]);
        }
        let params = self.value.params(adam);
        let so = self.value.mlp.output_stride();
        let out = self.value.mlp.forward(&params, &self.x, rows);
        self.values.clear();
        self.values.extend(out.chunks_exact(so).map(|row| row[0]));
    }

    /// The forward pass ([`Self::forward`]) and the PPO loss of the loaded rows against `t`,
    /// with the loss's gradient with respect to log π and V ([`ppo_loss_direct`]).
    pub fn loss(&mut self, adam: &Adam, t: &Targets, coefs: &LossCoefs) -> LossGrads {
        self.forward(adam);
        let log_std = self.log_std(adam);
        let new_logp = gaussian::log_prob_rows(&self.mean, log_std, t.actions);
        ppo_loss_direct(
            &LossSlices {
                new_logp: &new_logp,
                old_logp: t.old_logp,
                advantages: t.advantages,
                new_values: &self.values,
                old_values: t.old_values,
                returns: t.returns,
                entropy: gaussian::entropy(log_std),
            },
            coefs,
        )
    }

    /// The backward pass of [`Self::loss`]'s result `parts`: the Gaussian's chain rule gives
    /// ∂L/∂μ and ∂L/∂log σ (plus the entropy bonus, −`ent_coef` per log σ), then
    /// [`Self::backward`] every parameter's gradient, in the optimizer's order.
    pub fn loss_backward(&mut self, adam: &Adam, t: &Targets, parts: &LossGrads, ent_coef: f64) -> &[Vec<f32>] {
        let (d_mean, mut d_log_std) = gaussian::log_prob_backward(&self.mean, self.log_std(adam), t.actions, &parts.d_logp);
        // The entropy bonus: the total has −ent_coef · Σ_j (s_j + const).
        for d in &mut d_log_std {
            *d -= ent_coef as f32;
        }
        self.backward(adam, &d_mean, &parts.d_values, &d_log_std)
    }

    /// V(s) of every row of `obs` (`[n × obs_dim]`, normalized), [`VALUE_CHUNK`] rows at a
    /// time (the loaded minibatch is replaced).
    pub fn values_of(&mut self, adam: &Adam, obs: &[f32]) -> Vec<f32> {
        let od = self.obs_dim;
        let (stride, so) = (self.value.mlp.input_stride(), self.value.mlp.output_stride());
        let params = self.value.params(adam);
        let mut out = Vec::with_capacity(obs.len() / od.max(1));
        for chunk in obs.chunks(VALUE_CHUNK * od.max(1)) {
            let rows = chunk.len() / od.max(1);
            pad_rows(chunk.chunks_exact(od.max(1)), stride, &mut self.x);
            let y = self.value.mlp.forward(&params, &self.x, rows);
            out.extend(y.chunks_exact(so).map(|row| row[0]));
        }
        self.rows = 0;
        out
    }

    /// μ `[rows × act]` of the last forward pass.
    pub fn mean(&self) -> &[f32] {
        &self.mean
    }

    /// V `[rows]` of the last forward pass.
    pub fn values(&self) -> &[f32] {
        &self.values
    }

    /// log σ `[act]`, from the optimizer.
    pub fn log_std<'a>(&self, adam: &'a Adam) -> &'a [f32] {
        adam.value(self.log_std)
    }

    /// Holds every entry of the policy's log σ within `floor..=ceiling` (either optional), in
    /// the optimizer's host copy (PPO's `min_log_std` and `pin_log_std`); the ceiling wins
    /// where they cross.
    pub fn bound_log_std(&self, adam: &mut Adam, floor: Option<f32>, ceiling: Option<f32>) {
        for s in adam.value_mut(self.log_std) {
            if let Some(f) = floor {
                *s = s.max(f);
            }
            if let Some(c) = ceiling {
                *s = s.min(c);
            }
        }
    }

    /// The backward pass after [`Self::forward`]: from ∂L/∂μ `[rows × act]`, ∂L/∂V `[rows]`
    /// and ∂L/∂log σ `[act]` to every parameter's gradient, in the optimizer's order.
    ///
    /// # Panics
    ///
    /// If a gradient's length does not match the forward pass (a caller's bug).
    pub fn backward(&mut self, adam: &Adam, d_mean: &[f32], d_values: &[f32], d_log_std: &[f32]) -> &[Vec<f32>] {
        let (rows, ad) = (self.rows, self.act_dim);
        assert!(d_mean.len() == rows * ad && d_values.len() == rows && d_log_std.len() == ad, "host nets: gradient shapes");
        pad_rows(d_mean.chunks_exact(ad), self.policy.mlp.output_stride(), &mut self.policy.d_out);
        pad_rows(d_values.chunks_exact(1), self.value.mlp.output_stride(), &mut self.value.d_out);
        self.policy.backward(adam, &self.x, &mut self.grads);
        self.value.backward(adam, &self.x, &mut self.grads);
        self.grads[self.log_std].copy_from_slice(d_log_std);
        &self.grads
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::PpoConfig;
    use crate::loss::{ppo_loss, LossInputs};
    use candle_core::{Device, Tensor};
    use candle_nn::VarMap;
    use rand::{Rng, SeedableRng};
    use trgail_nets::{gaussian_entropy, PolicyNet, ValueNet};

    /// The host step's loss and every gradient against candle's networks and autograd
    /// through `ppo_loss`, on the default networks with a non-trivial log σ and value head.
    #[test]
    fn loss_and_gradients_match_candle_autograd() {
        let cfg = PpoConfig { ent_coef: 0.01, ..PpoConfig::default() };
        let spec = cfg.net_spec(23, 7);
        let mut rng = rand::rngs::StdRng::seed_from_u64(4);
        let mut vm = VarMap::new();
        let policy = PolicyNet::init(&mut vm, &spec, &mut rng).unwrap();
        let value = ValueNet::init(&mut vm, &spec, &mut rng).unwrap();
        let log_std: Vec<f32> = (0..7).map(|_| rng.random_range(-1.0..0.3)).collect();
        vm.set_one("policy.log_std", Tensor::from_slice(&log_std, 7, &Device::Cpu).unwrap()).unwrap();
        let vars: Vec<_> = vm.data().lock().unwrap().iter().map(|(k, v)| (k.clone(), v.clone())).collect();
        let adam = Adam::new(vars, 1e-5).unwrap();
        let rows = 50;
        let mut r = |n: usize, s: f32| -> Vec<f32> { (0..n).map(|_| rng.random_range(-s..s)).collect() };
        let obs = r(2 * rows * 23, 2.0);
        let order: Vec<u32> = (0..rows as u32).rev().map(|i| 2 * i).collect();
        let (actions, old_logp, adv, old_values, returns) = (r(rows * 7, 1.5), r(rows, 1.0), r(rows, 1.5), r(rows, 1.0), r(rows, 1.5));
        let old_logp: Vec<f32> = old_logp.iter().map(|x| x - 6.0).collect();
        let t = Targets { actions: &actions, old_logp: &old_logp, advantages: &adv, old_values: &old_values, returns: &returns };
        let coefs = LossCoefs::from(&cfg);
        let mut nets = HostNets::new(&spec, &adam).unwrap();
        nets.load_rows(&obs, &order);
        let parts = nets.loss(&adam, &t, &coefs);
        let grads = nets.loss_backward(&adam, &t, &parts, coefs.ent_coef).to_vec();

        let dev = Device::Cpu;
        let picked: Vec<f32> = order.iter().flat_map(|&i| obs[i as usize * 23..(i as usize + 1) * 23].to_vec()).collect();
        let x = Tensor::from_vec(picked, (rows, 23), &dev).unwrap();
        let v = |s: &[f32]| Tensor::from_slice(s, s.len(), &dev).unwrap();
        let act = Tensor::from_slice(&actions, (rows, 7), &dev).unwrap();
        let reference = ppo_loss(
            &LossInputs {
                new_logp: &policy.log_prob(&x, &act).unwrap(),
                old_logp: &v(&old_logp),
                advantages: &v(&adv),
                new_values: &value.forward(&x).unwrap(),
                old_values: &v(&old_values),
                returns: &v(&returns),
                entropy: &gaussian_entropy(policy.log_std()).unwrap(),
            },
            &coefs,
        )
        .unwrap();
        let total: f32 = reference.total.to_scalar().unwrap();
        assert!((parts.total - total).abs() < 1e-5 * (1.0 + total.abs()), "{} vs {total}", parts.total);
        let store = reference.total.backward().unwrap();
        let data = vm.data().lock().unwrap();
        let mut names: Vec<&String> = data.keys().collect();
        names.sort();
        assert_eq!(names.len(), grads.len());
        for (name, g) in names.iter().zip(&grads) {
            let auto: Vec<f32> = store.get(data[*name].as_tensor()).unwrap().flatten_all().unwrap().to_vec1().unwrap();
            let scale = auto.iter().fold(0.0f32, |m, x| m.max(x.abs()));
            for (a, b) in g.iter().zip(&auto) {
                assert!((a - b).abs() <= 1e-4 * scale + 1e-7, "{name}: {a} vs {b} (largest {scale})");
            }
        }
    }
}
