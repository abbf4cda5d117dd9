//! An MLP's training passes on plain slices: [`HostMlp`] runs the forward pass of an [`Mlp`]
//! (tanh hidden layers, linear head, the same [`tanh_f32`](crate::tanh_f32)) keeping its
//! activations, and the backward pass from the output's gradient to every weight's and bias's,
//! through the register-blocked products of [`gemm`](crate::gemm) — the learner's minibatch
//! step without a tensor per operation.
//!
//! ```text
//! forward:  H₀ = X;  H_l = tanh(H_{l−1} · W_lᵀ + b_l);  Y = H_{L−1} · W_headᵀ + b_head
//! backward: ∂Z = ∂Y;  for each layer, output side first:
//!           ∂W = ∂Zᵀ · H_in,  ∂b = Σ_rows ∂Z,  ∂Z ← (∂Z · W) ⊙ (1 − H_in²)
//! ```
//!
//! Matrices are row-major with rows padded to [`padded`] columns, so every product runs in
//! whole vectors; the padding columns of the output are 0 and those of a gradient are never
//! read. The weights are read from the caller's slices (`[out × in]`, as stored) at each
//! forward pass.
//!
//! [`Mlp`]: crate::Mlp

use crate::gemm::{column_sums, gemm, padded, vector_cols, zeroed, RowMajor, Strided};
use crate::transpose::transpose_into;
use crate::tanh::{tanh_backward_in_place, tanh_into};

/// One layer's parameters: weight `[out × in]` row-major, bias `[out]`.
pub type LayerParams<'a> = (&'a [f32], &'a [f32]);

/// One layer's gradients, shaped as its parameters.
pub type LayerGrads<'a> = (&'a mut [f32], &'a mut [f32]);

/// The forward and backward passes of one MLP, with their buffers (allocated once per row
/// count).
#[derive(Debug, Clone)]
pub struct HostMlp {
    /// `(in, out)` of every layer, the head last.
    dims: Vec<(usize, usize)>,
    rows: usize,
    /// Per layer: `Wᵀ` `[in × padded(out)]`, rebuilt from the weights at each forward pass.
    wt: Vec<Vec<f32>>,
    /// Per layer: the bias padded to `padded(out)`.
    bias: Vec<Vec<f32>>,
    /// Per layer: its output `[rows × padded(out)]` (after tanh for the hidden layers).
    outs: Vec<Vec<f32>>,
    /// A hidden layer's pre-activation `[rows × padded(out)]`.
    z: Vec<f32>,
    /// Two gradient buffers `[rows × padded(widest)]`, used in turn.
    grad_a: Vec<f32>,
    grad_b: Vec<f32>,
    /// A weight gradient `[out × padded(in)]` when `in` is not a whole number of vectors.
    dw: Vec<f32>,
}

impl HostMlp {
    /// The passes of an MLP with layers `dims` (`(in, out)`, the head last, each layer's `in`
    /// the previous one's `out`), as [`NetSpec::layer_dims`](trgail_proto::NetSpec::layer_dims)
    /// gives them.
    pub fn new(dims: &[(usize, usize)]) -> Self {
        Self {
            dims: dims.to_vec(),
            rows: 0,
            wt: dims.iter().map(|&(i, o)| vec![0.0; i * padded(o)]).collect(),
            bias: dims.iter().map(|&(_, o)| vec![0.0; padded(o)]).collect(),
            outs: vec![Vec::new(); dims.len()],
            z: Vec::new(),
            grad_a: Vec::new(),
            grad_b: Vec::new(),
            dw: Vec::new(),
        }
    }

    /// Hidden layer `l`'s output (after tanh) of the last forward pass,
    /// `[rows × padded(out_l)]`.
    pub fn hidden(&self, l: usize) -> &[f32] {
        &self.outs[l]
    }

    /// Layer `l`'s `Wᵀ` `[in × padded(out)]` as the last forward pass used it.
    pub fn weight_t(&self, l: usize) -> &[f32] {
        &self.wt[l]
    }

    /// The input's width padded: the row stride [`Self::forward`] expects of `x`.
    pub fn input_stride(&self) -> usize {
        self.dims.first().map_or(0, |&(i, _)| padded(i))
    }

    /// The output's width padded: the row stride of [`Self::forward`]'s result and of the
    /// gradient [`Self::backward`] takes.
    pub fn output_stride(&self) -> usize {
        self.dims.last().map_or(0, |&(_, o)| padded(o))
    }

    fn resize(&mut self, rows: usize) {
        if rows == self.rows {
            return;
        }
        // Zeroed at the new size; the allocations stay (the row count alternates within an
        // update: value chunks, then minibatches), so they only grow to the largest seen.
        self.rows = rows;
        for (out, &(_, o)) in self.outs.iter_mut().zip(&self.dims) {
            zeroed(out, rows * padded(o));
        }
        let widest = self.dims.iter().map(|&(i, o)| padded(i).max(padded(o))).max().unwrap_or(0);
        for buf in [&mut self.grad_a, &mut self.z, &mut self.grad_b] {
            zeroed(buf, rows * widest);
        }
    }

    /// The forward pass of `rows` rows of `x` (`[rows × input_stride]`, the first `in`
    /// columns used) with `params` (one per layer, the head last): the output
    /// `[rows × output_stride]`, its first `out` columns the MLP's output.
    ///
    /// # Panics
    ///
    /// If `params` or `x` do not fit the layer sizes (a caller's bug: the sizes come from a
    /// validated spec).
    pub fn forward(&mut self, params: &[LayerParams], x: &[f32], rows: usize) -> &[f32] {
        assert_eq!(params.len(), self.dims.len(), "host MLP: one (weight, bias) per layer");
        self.resize(rows);
        let (layers, x_stride) = (self.dims.len(), self.input_stride());
        for (l, (&(w, b), &(input, output))) in params.iter().zip(&self.dims).enumerate() {
            assert!(w.len() == input * output && b.len() == output, "host MLP: layer {l} is not [{output} × {input}]");
            let ld = padded(output);
            let wt = &mut self.wt[l];
            transpose_into(w, output, input, wt, ld);
            self.bias[l][..output].copy_from_slice(b);
            let (done, rest) = self.outs.split_at_mut(l);
            let (h, stride) = match done.last() {
                Some(prev) => (prev.as_slice(), padded(input)),
                None => (x, x_stride),
            };
            let a = Strided::rows(h, rows, input, stride);
            let (wt, bias) = (RowMajor { data: wt, stride: ld }, Some(self.bias[l].as_slice()));
            let out = &mut rest[0];
            if l + 1 < layers {
                let z = &mut self.z[..rows * ld];
                gemm(a, wt, ld, z, ld, bias);
                tanh_into(z, out);
            } else {
                // The head's columns past the 8-float vector of its outputs stay as zeroed.
                gemm(a, wt, vector_cols(output), out, ld, bias);
            }
        }
        self.outs.last().map_or(&[], |o| o.as_slice())
    }

    /// The backward pass after [`Self::forward`] on the same `params`, `x` and rows: from
    /// `d_out` (`[rows × output_stride]`, ∂L/∂output in its first `out` columns) to every
    /// layer's `(∂W [out × in], ∂b [out])` in `grads`, overwritten.
    ///
    /// # Panics
    ///
    /// As [`Self::forward`]; also if `grads` do not fit the layers.
    pub fn backward(&mut self, params: &[LayerParams], x: &[f32], d_out: &[f32], grads: &mut [LayerGrads]) {
        self.backward_with(params, x, d_out, &[], grads);
    }

    /// [`Self::backward`] for a loss that also depends on the hidden activations directly:
    /// `extra[l]` (`[rows × padded(out_l)]`, or empty for none) is added to ∂L/∂H_l before it
    /// goes back through that layer's tanh. A gradient penalty on ∂logit/∂x needs it.
    pub fn backward_with(&mut self, params: &[LayerParams], x: &[f32], d_out: &[f32], extra: &[&[f32]], grads: &mut [LayerGrads]) {
        assert!(params.len() == self.dims.len() && grads.len() == self.dims.len(), "host MLP: one gradient per layer");
        let rows = self.rows;
        let (mut cur, mut next) = (std::mem::take(&mut self.grad_a), std::mem::take(&mut self.grad_b));
        for l in (0..self.dims.len()).rev() {
            let (input, output) = self.dims[l];
            let ld_out = padded(output);
            // ∂Z of this layer: the caller's ∂Y for the head, else the buffer filled below.
            let dz: &[f32] = if l + 1 == self.dims.len() { d_out } else { &cur };
            let (h, ld_in) = match l {
                0 => (x, self.input_stride()),
                _ => (self.outs[l - 1].as_slice(), padded(input)),
            };
            let (dw, db) = &mut grads[l];
            assert!(dw.len() == input * output && db.len() == output, "host MLP: gradient {l} is not [{output} × {input}]");
            // ∂W = ∂Zᵀ · H_in, straight into ∂W when its rows need no padding.
            let dz_t = Strided::transposed(dz, output, rows, ld_out);
            let h_rows = RowMajor { data: h, stride: ld_in };
            if ld_in == input {
                gemm(dz_t, h_rows, input, dw, input, None);
            } else {
                self.dw.resize(output * ld_in, 0.0);
                gemm(dz_t, h_rows, vector_cols(input), &mut self.dw, ld_in, None);
                for (dst, src) in dw.chunks_exact_mut(input.max(1)).zip(self.dw.chunks_exact(ld_in)) {
                    dst.copy_from_slice(&src[..input]);
                }
            }
            column_sums(dz, rows, ld_out, db);
            if l > 0 {
                // ∂H_in = ∂Z · W, then through the tanh that made H_in.
                let w = params[l].0;
                gemm(Strided::rows(dz, rows, output, ld_out), RowMajor { data: w, stride: input }, input, &mut next, ld_in, None);
                if let Some(add) = extra.get(l - 1).filter(|e| !e.is_empty()) {
                    for (g, &e) in next[..rows * ld_in].iter_mut().zip(*add) {
                        *g += e;
                    }
                }
                tanh_backward_in_place(&mut next[..rows * ld_in], &self.outs[l - 1][..rows * ld_in]);
                std::mem::swap(&mut cur, &mut next);
            }
        }
        (self.grad_a, self.grad_b) = (cur, next);
    }
}

/// Runs `f` on the layers' gradient buffers at `positions` (`(weight, bias)` indices into
/// `grads`, one pair per layer, as [`Adam::layer_positions`](crate::Adam::layer_positions)
/// gives them), as the [`LayerGrads`] that [`HostMlp::backward`] fills.
///
/// # Panics
///
/// If a position is out of `grads`.
pub fn with_layer_grads<R>(grads: &mut [Vec<f32>], positions: &[(usize, usize)], f: impl FnOnce(&mut [LayerGrads]) -> R) -> R {
    let mut taken: Vec<(Vec<f32>, Vec<f32>)> =
        positions.iter().map(|&(w, b)| (std::mem::take(&mut grads[w]), std::mem::take(&mut grads[b]))).collect();
    let mut views: Vec<LayerGrads> = taken.iter_mut().map(|(w, b)| (w.as_mut_slice(), b.as_mut_slice())).collect();
    let out = f(&mut views);
    for (&(w, b), (gw, gb)) in positions.iter().zip(taken) {
        (grads[w], grads[b]) = (gw, gb);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layers::Mlp;
    use candle_core::{DType, Device, Tensor};
    use candle_nn::{VarBuilder, VarMap};
    use rand::{Rng, SeedableRng};

    /// The candle MLP (autograd) and the host passes agree on outputs and every gradient.
    #[test]
    fn matches_the_candle_mlp_and_its_autograd() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(21);
        for dims in [vec![(23, 64), (64, 64), (64, 7)], vec![(5, 20), (20, 1)], vec![(16, 3)]] {
            let rows = 37;
            let vm = VarMap::new();
            let vb = VarBuilder::from_varmap(&vm, DType::F32, &Device::Cpu);
            let mlp = Mlp::new(&vb, &dims, "head").unwrap();
            // Random weights (VarMap's default init is not what matters here).
            let mut names: Vec<String> = vm.data().lock().unwrap().keys().cloned().collect();
            names.sort();
            for n in &names {
                let var = vm.data().lock().unwrap()[n].clone();
                let count = var.as_tensor().elem_count();
                let v: Vec<f32> = (0..count).map(|_| rng.random_range(-0.4..0.4)).collect();
                var.set(&Tensor::from_vec(v, var.as_tensor().shape(), &Device::Cpu).unwrap()).unwrap();
            }
            let read = |name: &str| -> Vec<f32> { vm.data().lock().unwrap()[name].as_tensor().flatten_all().unwrap().to_vec1().unwrap() };
            let layer_names: Vec<String> = (0..dims.len() - 1).map(|i| format!("l{i}")).chain(["head".to_string()]).collect();
            let weights: Vec<(Vec<f32>, Vec<f32>)> = layer_names.iter().map(|l| (read(&format!("{l}.weight")), read(&format!("{l}.bias")))).collect();
            let params: Vec<LayerParams> = weights.iter().map(|(w, b)| (w.as_slice(), b.as_slice())).collect();

            let (input, output) = (dims[0].0, dims[dims.len() - 1].1);
            let x: Vec<f32> = (0..rows * input).map(|_| rng.random_range(-2.0..2.0)).collect();
            let g: Vec<f32> = (0..rows * output).map(|_| rng.random_range(-1.0..1.0)).collect();
            let mut host = HostMlp::new(&dims);
            let (si, so) = (host.input_stride(), host.output_stride());
            let mut xp = vec![0.0; rows * si];
            for r in 0..rows {
                xp[r * si..r * si + input].copy_from_slice(&x[r * input..(r + 1) * input]);
            }
            let mut gp = vec![f32::NAN; rows * so];
            for r in 0..rows {
                gp[r * so..r * so + output].copy_from_slice(&g[r * output..(r + 1) * output]);
            }
            let y_host: Vec<f32> = host.forward(&params, &xp, rows).chunks_exact(so).flat_map(|r| r[..output].to_vec()).collect();

            let xt = Tensor::from_vec(x.clone(), (rows, input), &Device::Cpu).unwrap();
            let y = mlp.forward(&xt).unwrap();
            let y_candle: Vec<f32> = y.flatten_all().unwrap().to_vec1().unwrap();
            let close = |a: &[f32], b: &[f32], what: &str| {
                assert_eq!(a.len(), b.len(), "{what}");
                for (i, (p, q)) in a.iter().zip(b).enumerate() {
                    assert!((p - q).abs() <= 2e-5 * (1.0 + q.abs()), "{dims:?} {what}[{i}]: {p} vs {q}");
                }
            };
            close(&y_host, &y_candle, "output");

            let mut grads: Vec<(Vec<f32>, Vec<f32>)> = weights.iter().map(|(w, b)| (vec![f32::NAN; w.len()], vec![f32::NAN; b.len()])).collect();
            let mut gs: Vec<LayerGrads> = grads.iter_mut().map(|(w, b)| (w.as_mut_slice(), b.as_mut_slice())).collect();
            host.backward(&params, &xp, &gp, &mut gs);
            let gt = Tensor::from_vec(g.clone(), (rows, output), &Device::Cpu).unwrap();
            let store = (y * gt).unwrap().sum_all().unwrap().backward().unwrap();
            let data = vm.data().lock().unwrap();
            for (l, (dw, db)) in layer_names.iter().zip(&grads) {
                let auto = |n: &str| -> Vec<f32> { store.get(data[n].as_tensor()).unwrap().flatten_all().unwrap().to_vec1().unwrap() };
                close(dw, &auto(&format!("{l}.weight")), &format!("{l}.weight"));
                close(db, &auto(&format!("{l}.bias")), &format!("{l}.bias"));
            }
        }
    }

    #[test]
    fn a_second_pass_on_fewer_rows_reuses_nothing_stale() {
        let dims = [(3, 16), (16, 2)];
        let w0: Vec<f32> = (0..48).map(|i| (i as f32 * 0.37).sin() * 0.3).collect();
        let w1: Vec<f32> = (0..32).map(|i| (i as f32 * 0.11).cos() * 0.3).collect();
        let (b0, b1) = (vec![0.1f32; 16], vec![-0.2f32; 2]);
        let params = [(w0.as_slice(), b0.as_slice()), (w1.as_slice(), b1.as_slice())];
        let mut host = HostMlp::new(&dims);
        let x: Vec<f32> = (0..10 * 16).map(|i| (i as f32 * 0.07).sin()).collect();
        let first: Vec<f32> = host.forward(&params, &x, 10)[..16 * 4].to_vec();
        let again = host.forward(&params, &x[..4 * 16], 4).to_vec();
        assert_eq!(first, again);
    }
}
