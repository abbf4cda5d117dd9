//! [`HostStep`]: the discriminator's training loss and its gradient on the host, through
//! [`HostMlp`] and [`gemm`] (no tensors), with the weights read from and the gradients left in
//! the optimizer's parameter order.
//!
//! The loss of a batch of `n` rows, the first `half` expert (label `t`), the rest agent
//! (label 0), logits `y`:
//!
//! ```text
//! L = mean_i [softplus(y_i) − t_i y_i] − β · mean_i H(σ(y_i)) + λ · mean_{expert} ‖∂y/∂x‖²
//! ```
//!
//! `∂L/∂y` of the first two terms goes back through the MLP as usual. The gradient penalty
//! needs the input gradient as a function of the weights: with `H_l` the hidden activations
//! (`S_l = 1 − H_l²`), `G_L = w` (the head's weights), `D_l = G_l ⊙ S_l` and
//! `G_{l−1} = D_l · W_l`, `G_0 = ∂y/∂x`. Its gradient runs that chain backwards
//! (`Ḡ_0 = 2λ/half · G_0`; per layer `∂W_l += D_lᵀ Ḡ_{l−1}`, `D̄_l = Ḡ_{l−1} W_lᵀ`,
//! `Ḡ_l = D̄_l ⊙ S_l`, and through `S_l` the extra `∂L/∂H_l = −2 H_l ⊙ D̄_l ⊙ G_l`, which
//! [`HostMlp::backward_with`] adds on the way back; `∂w += Σ_rows Ḡ_L`). The tests hold all
//! of it equal to candle's autograd of the same loss.

use trgail_nets::gemm::{gemm, pad_rows, padded, zeroed, RowMajor, Strided};
use trgail_nets::{with_layer_grads, Adam, HostMlp};

use crate::error::DiscError;

/// The loss's weights and the batch's layout.
#[derive(Debug, Clone, Copy)]
pub struct LossTerms {
    /// Rows in the batch; the first `half` are expert rows.
    pub rows: usize,
    /// Expert rows.
    pub half: usize,
    /// The expert rows' target (1 − label smoothing).
    pub expert_label: f32,
    /// β, the entropy bonus's weight.
    pub entropy_bonus: f64,
    /// λ, the gradient penalty's weight.
    pub grad_penalty: f64,
}

/// The passes of one discriminator MLP and their buffers.
#[derive(Debug, Clone)]
pub struct HostStep {
    mlp: HostMlp,
    /// `(in, out)` per layer, the head last.
    dims: Vec<(usize, usize)>,
    /// Optimizer positions of each layer's `(weight, bias)`.
    layers: Vec<(usize, usize)>,
    /// Every parameter's gradient, in the optimizer's order.
    grads: Vec<Vec<f32>>,
    x: Vec<f32>,
    d_out: Vec<f32>,
    /// The penalty chain per hidden layer: `G_l`, `D_l` (expert rows, padded).
    g: Vec<Vec<f32>>,
    d: Vec<Vec<f32>>,
    /// `∂L/∂H_l` through `S_l`, per hidden layer, all rows (agent rows 0).
    extra: Vec<Vec<f32>>,
    /// The first layer's weight with rows padded to whole vectors.
    w0: Vec<f32>,
    /// Scratch of the penalty's backward chain (`Ḡ`, `D̄`) and its weight gradients, kept
    /// between steps so a step allocates nothing once the shapes have been seen.
    g_bar: Vec<f32>,
    d_bar: Vec<f32>,
    dw: Vec<f32>,
}


impl HostStep {
    /// The passes of a discriminator with layers `dims` whose parameters `adam` optimizes
    /// under the names `tensors` (pairs, the head last).
    pub fn new(dims: &[(usize, usize)], tensors: &[(String, Vec<usize>)], adam: &Adam) -> Result<Self, DiscError> {
        let layers = adam.layer_positions(tensors)?;
        Ok(Self {
            mlp: HostMlp::new(dims),
            dims: dims.to_vec(),
            layers,
            grads: (0..adam.len()).map(|i| vec![0.0; adam.value(i).len()]).collect(),
            x: Vec::new(),
            d_out: Vec::new(),
            g: Vec::new(),
            d: Vec::new(),
            extra: Vec::new(),
            w0: Vec::new(),
            g_bar: Vec::new(),
            d_bar: Vec::new(),
            dw: Vec::new(),
        })
    }

    /// The loss of the batch `x` (`[rows × in]` row-major, expert rows first) and every
    /// parameter's gradient (in the optimizer's order, see [`Self::grads`]); returns the loss
    /// and the logits.
    pub fn loss(&mut self, adam: &Adam, x: &[f32], t: &LossTerms) -> (f32, Vec<f32>) {
        let (n, half) = (t.rows, t.half.min(t.rows));
        let width = self.dims[0].0;
        pad_rows(x.chunks_exact(width).take(n), self.mlp.input_stride(), &mut self.x);
        let params = adam.layer_params(&self.layers);
        let so = self.mlp.output_stride();
        let logits: Vec<f32> = self.mlp.forward(&params, &self.x, n).chunks_exact(so).map(|r| r[0]).collect();

        // The per-row terms and ∂L/∂y.
        let inv_n = 1.0 / n.max(1) as f64;
        let mut loss = 0.0f64;
        self.d_out.resize(n * so, 0.0);
        for (i, &y) in logits.iter().enumerate() {
            let y = f64::from(y);
            let label = if i < half { f64::from(t.expert_label) } else { 0.0 };
            let sp = y.max(0.0) + (-y.abs()).exp().ln_1p();
            let sig = 1.0 / (1.0 + (-y).exp());
            let mut dy = sig - label;
            loss += sp - label * y;
            if t.entropy_bonus > 0.0 {
                // H = softplus(y) − y σ(y); ∂H/∂y = −y σ (1 − σ).
                loss -= t.entropy_bonus * (sp - y * sig);
                dy += t.entropy_bonus * y * sig * (1.0 - sig);
            }
            self.d_out[i * so] = (dy * inv_n) as f32;
        }
        loss *= inv_n;
        let hidden = self.dims.len() - 1;
        let penalty = t.grad_penalty > 0.0 && half > 0 && hidden > 0;
        if penalty {
            loss += self.penalty(&params, n, half, t.grad_penalty);
        }
        let extra: Vec<&[f32]> = if penalty { self.extra.iter().map(|e| e.as_slice()).collect() } else { Vec::new() };
        let (mlp, xs, d_out) = (&mut self.mlp, &self.x, &self.d_out);
        with_layer_grads(&mut self.grads, &self.layers, |views| mlp.backward_with(&params, xs, d_out, &extra, views));
        if penalty {
            self.add_penalty_weight_grads(&params, half);
        }
        (loss as f32, logits)
    }

    /// The gradient penalty's value; fills `g`, `d` and `extra` for its gradient.
    fn penalty(&mut self, params: &[trgail_nets::LayerParams], n: usize, half: usize, lambda: f64) -> f64 {
        let hidden = self.dims.len() - 1;
        let (w_head, _) = params[hidden];
        self.g.resize(hidden + 1, Vec::new());
        self.d.resize(hidden + 1, Vec::new());
        self.extra.resize(hidden, Vec::new());
        // G_L = w on every expert row.
        let ld_l = padded(self.dims[hidden].0);
        let g_top = &mut self.g[hidden];
        zeroed(g_top, half * ld_l);
        for row in g_top.chunks_exact_mut(ld_l) {
            row[..w_head.len()].copy_from_slice(w_head);
        }
        // Down the chain: D_l = G_l ⊙ S_l, G_{l−1} = D_l · W_l (layer l is index l − 1 here).
        for l in (1..=hidden).rev() {
            let (input, output) = self.dims[l - 1];
            let (ld_out, ld_in) = (padded(output), padded(input));
            let mut d = std::mem::take(&mut self.d[l]);
            d.clear();
            d.extend(self.g[l].iter().zip(self.mlp.hidden(l - 1)).map(|(&g, &y)| g * (1.0 - y * y)));
            let mut below = std::mem::take(&mut self.g[l - 1]);
            zeroed(&mut below, half * ld_in);
            let w = self.padded_weight(params, l - 1);
            gemm(Strided::rows(&d, half, output, ld_out), RowMajor { data: w, stride: ld_in }, ld_in, &mut below, ld_in, None);
            self.d[l] = d;
            self.g[l - 1] = below;
        }
        let ld0 = padded(self.dims[0].0);
        let width = self.dims[0].0;
        let sq: f64 = self.g[0].chunks_exact(ld0).map(|r| r[..width].iter().map(|&v| f64::from(v) * f64::from(v)).sum::<f64>()).sum();
        // Back up the chain: Ḡ_0 = 2λ/half · G_0.
        let scale = (2.0 * lambda / half as f64) as f32;
        let mut g_bar = std::mem::take(&mut self.g_bar);
        g_bar.clear();
        g_bar.extend(self.g[0].iter().map(|&v| v * scale));
        let mut d_bar = std::mem::take(&mut self.d_bar);
        for l in 1..=hidden {
            let (input, output) = self.dims[l - 1];
            let (ld_out, ld_in) = (padded(output), padded(input));
            // D̄_l = Ḡ_{l−1} · W_lᵀ.
            zeroed(&mut d_bar, half * ld_out);
            gemm(Strided::rows(&g_bar, half, input, ld_in), RowMajor { data: self.mlp.weight_t(l - 1), stride: ld_out }, ld_out, &mut d_bar, ld_out, None);
            let h = self.mlp.hidden(l - 1);
            let extra = &mut self.extra[l - 1];
            zeroed(extra, n * ld_out);
            // G_{l−1} is spent (layer l − 1 used it already): its buffer takes Ḡ_l.
            let mut next = std::mem::take(&mut self.g[l - 1]);
            zeroed(&mut next, half * ld_out);
            for i in 0..half * ld_out {
                let y = h[i];
                next[i] = d_bar[i] * (1.0 - y * y);
                extra[i] = -2.0 * y * d_bar[i] * self.g[l][i];
            }
            // Keep Ḡ_{l−1} for the weight gradient (∂W_l += D_lᵀ Ḡ_{l−1}).
            self.g[l - 1] = std::mem::replace(&mut g_bar, next);
        }
        // Now g[l − 1] holds Ḡ_{l−1} for each layer l, and g_bar is Ḡ_L; G_L's buffer is
        // kept for the next step's Ḡ_0.
        self.g_bar = std::mem::replace(&mut self.g[hidden], g_bar);
        self.d_bar = d_bar;
        lambda * sq / half as f64
    }

    /// Adds the penalty's direct weight gradients, `∂W_l += D_lᵀ Ḡ_{l−1}` and
    /// `∂w += Σ_rows Ḡ_L`, after the backward pass wrote the rest.
    fn add_penalty_weight_grads(&mut self, params: &[trgail_nets::LayerParams], half: usize) {
        let hidden = self.dims.len() - 1;
        for l in 1..=hidden {
            let (input, output) = self.dims[l - 1];
            let (ld_out, ld_in) = (padded(output), padded(input));
            zeroed(&mut self.dw, output * ld_in);
            gemm(Strided::transposed(&self.d[l], output, half, ld_out), RowMajor { data: &self.g[l - 1], stride: ld_in }, ld_in, &mut self.dw, ld_in, None);
            let dst = &mut self.grads[self.layers[l - 1].0];
            for (row, src) in dst.chunks_exact_mut(input).zip(self.dw.chunks_exact(ld_in)) {
                for (a, &b) in row.iter_mut().zip(src) {
                    *a += b;
                }
            }
        }
        let ld_l = padded(self.dims[hidden].0);
        let head = &mut self.grads[self.layers[hidden].0];
        debug_assert_eq!(head.len(), params[hidden].0.len());
        for row in self.g[hidden].chunks_exact(ld_l).take(half) {
            for (a, &b) in head.iter_mut().zip(row) {
                *a += b;
            }
        }
    }

    /// Layer `l`'s weight `[out × in]` with its rows padded to whole vectors (a copy only when
    /// `in` is not a whole number of them).
    fn padded_weight<'a>(&'a mut self, params: &'a [trgail_nets::LayerParams], l: usize) -> &'a [f32] {
        let (input, output) = self.dims[l];
        let ld = padded(input);
        let w = params[l].0;
        if ld == input {
            return w;
        }
        pad_rows(w.chunks_exact(input).take(output), ld, &mut self.w0);
        &self.w0
    }

    /// Every parameter's gradient from the last [`Self::loss`], in the optimizer's order.
    pub fn grads(&self) -> &[Vec<f32>] {
        &self.grads
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::net::DiscriminatorNet;
    use candle_core::{Device, Tensor};
    use candle_nn::VarMap;
    use rand::{Rng, SeedableRng};
    use trgail_nets::{disc_layer_dims, disc_tensors};

    fn softplus(x: &Tensor) -> Tensor {
        (x.relu().unwrap() + (x.abs().unwrap().neg().unwrap().exp().unwrap() + 1.0).unwrap().log().unwrap()).unwrap()
    }

    /// The same loss through candle's autograd, the input gradient written out with tensor
    /// ops (`forward_with_input_grad`), against the host step's value and every gradient.
    #[test]
    fn loss_and_gradients_match_candle_autograd() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(9);
        for (hidden, terms) in [
            (vec![64, 64], (0.0, 0.0, 10.0)),
            (vec![64, 64], (0.1, 1e-2, 10.0)),
            (vec![20], (0.0, 0.0, 3.0)),
            (vec![16, 24, 8], (0.05, 0.0, 1.0)),
            (vec![64, 64], (0.0, 0.0, 0.0)),
        ] {
            let (obs_dim, act_dim) = (23, 7);
            let mut vm = VarMap::new();
            let cfg = crate::DiscConfig { settings: crate::DiscSettings { hidden: hidden.clone(), ..Default::default() }, ..Default::default() };
            let net = DiscriminatorNet::init(&mut vm, &cfg, &mut rng).unwrap();
            let vars: Vec<_> = vm.data().lock().unwrap().iter().map(|(k, v)| (k.clone(), v.clone())).collect();
            let adam = Adam::new(vars, 1e-8).unwrap();
            let in_dim = obs_dim + act_dim;
            let mut host = HostStep::new(&disc_layer_dims(in_dim, &hidden), &disc_tensors(in_dim, &hidden), &adam).unwrap();
            let (n, half) = (40, 20);
            let x: Vec<f32> = (0..n * in_dim).map(|_| rng.random_range(-2.0..2.0)).collect();
            let (smoothing, beta, lambda) = terms;
            let t = LossTerms { rows: n, half, expert_label: 1.0 - smoothing, entropy_bonus: beta, grad_penalty: lambda };
            let (loss, logits) = host.loss(&adam, &x, &t);

            let xt = Tensor::from_vec(x.clone(), (n, in_dim), &Device::Cpu).unwrap();
            let (l, g) = net.forward_with_input_grad(&xt).unwrap();
            let labels: Vec<f32> = (0..n).map(|i| if i < half { 1.0 - smoothing } else { 0.0 }).collect();
            let y = Tensor::from_vec(labels, n, &Device::Cpu).unwrap();
            let mut total = (softplus(&l) - (&l * &y).unwrap()).unwrap().mean_all().unwrap();
            if beta > 0.0 {
                let p = candle_nn::ops::sigmoid(&l).unwrap();
                let ent = (softplus(&l) - (&l * &p).unwrap()).unwrap().mean_all().unwrap();
                total = (total - (ent * beta).unwrap()).unwrap();
            }
            if lambda > 0.0 {
                let gp = g.narrow(0, 0, half).unwrap().sqr().unwrap().sum(1).unwrap().mean_all().unwrap();
                total = (total + (gp * lambda).unwrap()).unwrap();
            }
            let want: f32 = total.to_scalar().unwrap();
            assert!((loss - want).abs() < 1e-4 * (1.0 + want.abs()), "{hidden:?} {terms:?}: loss {loss} vs {want}");
            let lc: Vec<f32> = l.to_vec1().unwrap();
            for (a, b) in logits.iter().zip(&lc) {
                assert!((a - b).abs() < 1e-4 * (1.0 + b.abs()), "logit {a} vs {b}");
            }
            let store = total.backward().unwrap();
            let data = vm.data().lock().unwrap();
            let mut names: Vec<&String> = data.keys().collect();
            names.sort();
            for (name, got) in names.iter().zip(host.grads()) {
                let auto: Vec<f32> = store.get(data[*name].as_tensor()).unwrap().flatten_all().unwrap().to_vec1().unwrap();
                let scale = auto.iter().fold(0.0f32, |m, v| m.max(v.abs()));
                for (a, b) in got.iter().zip(&auto) {
                    assert!((a - b).abs() <= 1e-3 * scale + 1e-6, "{hidden:?} {terms:?} {name}: {a} vs {b} (largest {scale})");
                }
            }
        }
    }
}
