//! The candle layers every trained network is made of: [`Linear`] (`x · Wᵀ + b` through the
//! fused [`linear`] op) and [`Mlp`] (tanh hidden layers, then a linear head), built from a
//! `VarBuilder` path so the path is the checkpoint schema
//! ([`mlp_tensors`](trgail_proto::mlp_tensors): `l{i}.weight`, `l{i}.bias`, `<head>.weight`,
//! `<head>.bias`). The policy, the value network and the discriminator all use these.

use candle_core::Tensor;
use candle_nn::VarBuilder;

use crate::linear::linear;
use crate::tanh::tanh;

/// A dense layer `y = x · Wᵀ + b`: `weight` [out, in], `bias` [out].
#[derive(Debug, Clone)]
pub struct Linear {
    weight: Tensor,
    bias: Tensor,
}

impl Linear {
    /// The layer's variables `weight` [out, in] and `bias` [out] under `vb`.
    pub fn new(vb: &VarBuilder, input: usize, output: usize) -> candle_core::Result<Self> {
        Ok(Self {
            weight: vb.get((output, input), "weight")?,
            bias: vb.get(output, "bias")?,
        })
    }

    /// x: [B, in] → [B, out], through [`linear`] (one op with a lean backward).
    pub fn forward(&self, x: &Tensor) -> candle_core::Result<Tensor> {
        linear(x, &self.weight, &self.bias)
    }

    /// weight: [out, in].
    pub fn weight(&self) -> &Tensor {
        &self.weight
    }
}

/// An MLP: hidden layers `l0, l1, …` with tanh, then a linear head.
#[derive(Debug, Clone)]
pub struct Mlp {
    hidden: Vec<Linear>,
    head: Linear,
}

impl Mlp {
    /// Layers of `dims` (`(in, out)`, the last one the head, named `head`) under `vb`.
    pub fn new(vb: &VarBuilder, dims: &[(usize, usize)], head: &str) -> candle_core::Result<Self> {
        let (&(h_in, h_out), rest) = dims
            .split_last()
            .ok_or_else(|| candle_core::Error::Msg("an MLP needs a head".into()))?;
        let hidden = rest
            .iter()
            .enumerate()
            .map(|(i, &(input, output))| Linear::new(&vb.pp(format!("l{i}")), input, output))
            .collect::<candle_core::Result<_>>()?;
        Ok(Self {
            hidden,
            head: Linear::new(&vb.pp(head), h_in, h_out)?,
        })
    }

    /// x: [B, in] → [B, out].
    pub fn forward(&self, x: &Tensor) -> candle_core::Result<Tensor> {
        let mut h = x.clone();
        for layer in &self.hidden {
            h = tanh(&layer.forward(&h)?)?;
        }
        self.head.forward(&h)
    }

    /// x: [B, in] → the output [B, out] and every hidden layer's activation (after tanh),
    /// input side first: what an analytic input gradient needs.
    pub fn forward_hidden(&self, x: &Tensor) -> candle_core::Result<(Tensor, Vec<Tensor>)> {
        let mut h = x.clone();
        let mut acts = Vec::with_capacity(self.hidden.len());
        for layer in &self.hidden {
            h = tanh(&layer.forward(&h)?)?;
            acts.push(h.clone());
        }
        Ok((self.head.forward(&h)?, acts))
    }

    /// The hidden layers, input side first.
    pub fn hidden(&self) -> &[Linear] {
        &self.hidden
    }

    /// The output layer.
    pub fn head(&self) -> &Linear {
        &self.head
    }
}
