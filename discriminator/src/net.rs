//! [`DiscriminatorNet`]: an MLP on `[normalized obs ‖ action scaled onto [−1, 1]]` (or on the
//! normalized obs alone, [`DiscInputs::Obs`]) giving one logit per row. Observation columns
//! it is told to ignore enter as 0, and its first layer's weights on them are 0.

use candle_core::{DType, Device, Tensor};
use candle_nn::{VarBuilder, VarMap};
use rand::Rng;
use trgail_nets::{disc_action, disc_layer_dims, disc_tensors, init_mlp, Mlp, DISC_HEAD, DISC_PREFIX};

use crate::config::DiscConfig;
use crate::error::DiscError;
use crate::settings::DiscInputs;

/// The discriminator MLP (nets' [`Mlp`]): hidden layers `disc.l{i}` (tanh), head `disc.logit`.
#[derive(Debug, Clone)]
pub struct DiscriminatorNet {
    mlp: Mlp,
    obs_dim: usize,
    act_dim: usize,
    act_low: Vec<f32>,
    act_high: Vec<f32>,
    inputs: DiscInputs,
    /// Observation columns fed to the net as 0 (distinct, each below `obs_dim`).
    ignored_obs: Vec<usize>,
}

impl DiscriminatorNet {
    /// The net's variables under `vb.pp("disc")`, shaped by `cfg` after checking it with
    /// [`DiscConfig::validate`]: its observation width, its action range (actions are clipped
    /// to `[act_low[j], act_high[j]]` and mapped onto [−1, 1] before use; its length is the
    /// task's action width, even when D does not read actions), and its settings' `hidden`,
    /// `inputs` and `ignore_obs` (those observation columns are fed to the net as 0).
    pub fn new(vb: &VarBuilder, cfg: &DiscConfig) -> Result<Self, DiscError> {
        cfg.validate()?;
        let (obs_dim, hidden, inputs) = (cfg.obs_dim, &cfg.settings.hidden, cfg.settings.inputs);
        let (act_low, act_high) = (cfg.act_low.clone(), cfg.act_high.clone());
        let act_dim = act_low.len();
        let ignored_obs = cfg.settings.ignore_obs.clone();
        let dims = disc_layer_dims(inputs.width(obs_dim, act_dim), hidden);
        Ok(Self {
            mlp: Mlp::new(&vb.pp(DISC_PREFIX), &dims, DISC_HEAD)?,
            obs_dim,
            act_dim,
            act_low,
            act_high,
            inputs,
            ignored_obs,
        })
    }

    /// A new net in `varmap` (which should hold no `disc.*` yet), orthogonally initialised:
    /// gain √2 hidden, 1 on the logit head, zero biases; then the first layer's weights on the
    /// `ignored_obs` columns are set to 0. Those columns enter every training batch as 0, so
    /// their weights get no gradient (neither the loss's nor the gradient penalty's) and stay
    /// 0: a snapshot, scored on the raw columns, ignores them too.
    pub fn init<R: Rng + ?Sized>(varmap: &mut VarMap, cfg: &DiscConfig, rng: &mut R) -> Result<Self, DiscError> {
        let vb = VarBuilder::from_varmap(varmap, DType::F32, &Device::Cpu);
        let net = Self::new(&vb, cfg)?;
        let tensors = disc_tensors(net.in_dim(), &cfg.settings.hidden);
        init_mlp(varmap, &tensors, DISC_HEAD, 1.0, rng)?;
        if !net.ignored_obs.is_empty() {
            net.zero_ignored_weights(varmap, &tensors[0].0)?;
        }
        Ok(net)
    }

    /// Sets the columns `ignored_obs` of the first layer's weight (`name`, `[h, in_dim]`) in
    /// `varmap` to 0.
    fn zero_ignored_weights(&self, varmap: &mut VarMap, name: &str) -> Result<(), DiscError> {
        let w = {
            let data = varmap.data().lock().unwrap_or_else(|e| e.into_inner());
            let var = data
                .get(name)
                .ok_or_else(|| DiscError::Config(format!("no variable {name}")))?;
            var.as_tensor().clone()
        };
        let (rows, cols) = w.dims2()?;
        let mut values = w.flatten_all()?.to_vec1::<f32>()?;
        for row in values.chunks_exact_mut(cols) {
            for &c in &self.ignored_obs {
                row[c] = 0.0;
            }
        }
        let zeroed = Tensor::from_vec(values, (rows, cols), &Device::Cpu)?;
        varmap.set_one(name, &zeroed)?;
        Ok(())
    }

    /// Observation width.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// Action width (of the transitions: D reads it only with [`DiscInputs::ObsAction`]).
    pub fn act_dim(&self) -> usize {
        self.act_dim
    }

    /// What D reads.
    pub fn inputs(&self) -> DiscInputs {
        self.inputs
    }

    /// The observation columns fed to the net as 0 (the settings' `ignore_obs`).
    pub fn ignored_obs(&self) -> &[usize] {
        &self.ignored_obs
    }

    /// D's input width: `obs_dim + act_dim`, or `obs_dim` when it reads the obs alone.
    pub fn in_dim(&self) -> usize {
        self.inputs.width(self.obs_dim, self.act_dim)
    }

    /// The input rows `[n × in_dim]` row-major: rows of `obs_norm` (already normalized, the
    /// ignored columns set to 0), each followed (when D reads actions) by its row of `act` through [`disc_action`]
    /// (clipped to the control range and mapped onto [−1, 1]). The caller checked that both
    /// hold `n` whole rows.
    pub fn input_rows(&self, obs_norm: &[f32], act: &[f32], n: usize) -> Vec<f32> {
        let mut x = Vec::with_capacity(n * self.in_dim());
        for (o, a) in obs_norm
            .chunks_exact(self.obs_dim)
            .zip(act.chunks_exact(self.act_dim))
            .take(n)
        {
            let start = x.len();
            x.extend_from_slice(o);
            for &c in &self.ignored_obs {
                x[start + c] = 0.0;
            }
            if !self.inputs.uses_action() {
                continue;
            }
            x.extend(
                a.iter()
                    .zip(self.act_low.iter().zip(&self.act_high))
                    .map(|(&v, (&lo, &hi))| disc_action(v, lo, hi)),
            );
        }
        x
    }

    /// [`Self::input_rows`] as a tensor `[n, in_dim]`.
    pub fn input(&self, obs_norm: &[f32], act: &[f32], n: usize) -> Result<Tensor, DiscError> {
        Ok(Tensor::from_vec(self.input_rows(obs_norm, act, n), (n, self.in_dim()), &Device::Cpu)?)
    }

    /// x: `[B, in_dim]` (from [`Self::input`]) → logits `[B]`.
    pub fn forward(&self, x: &Tensor) -> Result<Tensor, DiscError> {
        Ok(self.mlp.forward(x)?.squeeze(1)?)
    }

    /// Logits `[B]` and `∂logit/∂x` `[B, in_dim]`, the latter written out analytically
    /// (back through the tanh layers with plain tensor ops) so a penalty on it can itself be
    /// differentiated: candle has no double backward. The reference the host step's
    /// gradient-penalty chain is tested against (training uses `HostStep`).
    #[cfg(test)]
    pub(crate) fn forward_with_input_grad(&self, x: &Tensor) -> Result<(Tensor, Tensor), DiscError> {
        let (logits, acts) = self.mlp.forward_hidden(x)?;
        let b = x.dim(0)?;
        let head = self.mlp.head().weight();
        // g: ∂logit/∂h_last, [B, h_last].
        let mut g = head.broadcast_as((b, head.dim(1)?))?;
        for (layer, h) in self.mlp.hidden().iter().zip(&acts).rev() {
            // Through tanh (1 − h²), then through the layer's weight [out, in].
            let dpre = (g * (1.0 - h.sqr()?)?)?;
            g = dpre.matmul(layer.weight())?;
        }
        Ok((logits.squeeze(1)?, g))
    }
}
