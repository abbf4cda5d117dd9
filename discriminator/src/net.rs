//! [`DiscriminatorNet`]: an MLP on `[normalized obs ‖ action scaled onto [−1, 1]]` (or on the
//! normalized obs alone, [`DiscInputs::Obs`]) giving one logit per row.

use candle_core::{DType, Device, Tensor};
use candle_nn::{VarBuilder, VarMap};
use rand::Rng;
use trgail_nets::{disc_action, disc_layer_dims, disc_tensors, init_mlp, Mlp, DISC_HEAD, DISC_PREFIX};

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
}

impl DiscriminatorNet {
    /// The net's variables under `vb.pp("disc")`. Actions are clipped to
    /// `[act_low[j], act_high[j]]` (both of length `act_dim`, the task's action width, even
    /// when D does not read them) and mapped onto [−1, 1] before use.
    pub fn new(
        vb: &VarBuilder,
        obs_dim: usize,
        act_low: Vec<f32>,
        act_high: Vec<f32>,
        hidden: &[usize],
        inputs: DiscInputs,
    ) -> Result<Self, DiscError> {
        let act_dim = act_low.len();
        if act_high.len() != act_dim || act_dim == 0 || obs_dim == 0 {
            return Err(DiscError::Config(format!(
                "obs_dim {obs_dim}, act_low {act_dim} and act_high {} values",
                act_high.len()
            )));
        }
        if act_low
            .iter()
            .zip(&act_high)
            .any(|(l, h)| l.is_nan() || h.is_nan() || l > h)
        {
            return Err(DiscError::Config("act_low must be ≤ act_high".into()));
        }
        if hidden.is_empty() || hidden.contains(&0) {
            return Err(DiscError::Config(format!("hidden widths {hidden:?}")));
        }
        let dims = disc_layer_dims(inputs.width(obs_dim, act_dim), hidden);
        Ok(Self {
            mlp: Mlp::new(&vb.pp(DISC_PREFIX), &dims, DISC_HEAD)?,
            obs_dim,
            act_dim,
            act_low,
            act_high,
            inputs,
        })
    }

    /// A new net in `varmap` (which should hold no `disc.*` yet), orthogonally initialised:
    /// gain √2 hidden, 1 on the logit head, zero biases.
    pub fn init<R: Rng + ?Sized>(
        varmap: &mut VarMap,
        obs_dim: usize,
        act_low: Vec<f32>,
        act_high: Vec<f32>,
        hidden: &[usize],
        inputs: DiscInputs,
        rng: &mut R,
    ) -> Result<Self, DiscError> {
        let vb = VarBuilder::from_varmap(varmap, DType::F32, &Device::Cpu);
        let net = Self::new(&vb, obs_dim, act_low, act_high, hidden, inputs)?;
        init_mlp(
            varmap,
            &disc_tensors(net.in_dim(), hidden),
            DISC_HEAD,
            1.0,
            rng,
        )?;
        Ok(net)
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

    /// D's input width: `obs_dim + act_dim`, or `obs_dim` when it reads the obs alone.
    pub fn in_dim(&self) -> usize {
        self.inputs.width(self.obs_dim, self.act_dim)
    }

    /// The input rows `[n × in_dim]` row-major: rows of `obs_norm` (already normalized),
    /// each followed (when D reads actions) by its row of `act` through [`disc_action`]
    /// (clipped to the control range and mapped onto [−1, 1]). The caller checked that both
    /// hold `n` whole rows.
    pub fn input_rows(&self, obs_norm: &[f32], act: &[f32], n: usize) -> Vec<f32> {
        let mut x = Vec::with_capacity(n * self.in_dim());
        for (o, a) in obs_norm
            .chunks_exact(self.obs_dim)
            .zip(act.chunks_exact(self.act_dim))
            .take(n)
        {
            x.extend_from_slice(o);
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
