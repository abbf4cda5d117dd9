//! The learner's roofline for `trgail bench train`: how many FLOPs a PPO update does per
//! sample and epoch, and how fast a bare loop of matrix products runs on exactly the update's
//! shapes (one thread, as the learner runs) — candle's matmul and the learner's own
//! register-blocked kernels ([`trgail_nets::gemm`]) — so the update's throughput can be read
//! as a fraction of that limit; and how long a bare loop of the update's element-wise work
//! takes ([`host_elementwise_s`]: the activations, their derivatives, the bias sums, Adam's
//! step), so products and element-wise work together give the update's floor on this machine.

use candle_core::{Device, Tensor, Var};
use rand::{Rng, SeedableRng};
use std::time::Instant;
use crate::run::cpu::ThreadStart;
use trgail_nets::gemm::{column_sums, gemm, padded, vector_cols, RowMajor, Strided};
use trgail_nets::{tanh_backward_in_place, tanh_into, Adam};
use trgail_proto::NetSpec;

/// The `(inputs, outputs)` of every linear layer of the policy and the value network.
pub fn layer_shapes(spec: &NetSpec) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for head in [spec.act_dim as usize, 1] {
        let mut widths = vec![spec.obs_dim as usize];
        widths.extend(spec.hidden.iter().map(|&h| h as usize));
        widths.push(head);
        out.extend(widths.windows(2).map(|w| (w[0], w[1])));
    }
    out
}

/// FLOPs of one sample through one epoch of the update: per layer, the forward product and
/// the weight gradient, and the input gradient for every layer but the first (whose input is
/// data), 2 FLOPs per multiply-add each. Element-wise work (activations, loss, Adam) is left
/// out: it is what a GEMM cannot show.
pub fn update_flops_per_sample_epoch(spec: &NetSpec) -> f64 {
    products(spec).iter().map(|p| 2.0 * (p.i * p.o) as f64 * if p.first { 2.0 } else { 3.0 }).sum()
}

/// One linear layer of the update: its shape and whether its input is the data.
struct Layer {
    i: usize,
    o: usize,
    first: bool,
}

fn products(spec: &NetSpec) -> Vec<Layer> {
    let mut out = Vec::new();
    let per_net = spec.hidden.len() + 1;
    for (n, (i, o)) in layer_shapes(spec).into_iter().enumerate() {
        out.push(Layer { i, o, first: n % per_net == 0 });
    }
    out
}

/// GFLOP/s of candle's matmul doing the update's products for `rows`-row minibatches
/// (forward `x·Wᵀ`, backward `dYᵀ·x` for every layer and `dY·W` for all but the first),
/// looped for about `seconds`.
pub fn gemm_gflops(spec: &NetSpec, rows: usize, seconds: f64) -> candle_core::Result<f64> {
    let dev = Device::Cpu;
    let mut ops = Vec::new();
    for Layer { i, o, first } in products(spec) {
        let x = Tensor::randn(0f32, 1.0, (rows, i), &dev)?;
        let w = Tensor::randn(0f32, 1.0, (o, i), &dev)?;
        let dy = Tensor::randn(0f32, 1.0, (rows, o), &dev)?;
        ops.push((x, w, dy, first));
    }
    let per_round = update_flops_per_sample_epoch(spec) * rows as f64;
    let start = Instant::now();
    let mut rounds = 0u64;
    // As a linear layer and its backward pass multiply: through transposed views.
    while rounds == 0 || start.elapsed().as_secs_f64() < seconds {
        for (x, w, dy, first) in &ops {
            std::hint::black_box(x.matmul(&w.t()?)?);
            if !first {
                std::hint::black_box(dy.matmul(w)?);
            }
            std::hint::black_box(dy.t()?.matmul(x)?);
        }
        rounds += 1;
    }
    Ok(per_round * rounds as f64 / start.elapsed().as_secs_f64() / 1e9)
}

/// GFLOP per CPU second of [`trgail_nets::gemm`] doing the same products as
/// [`gemm_gflops`] in the learner's layouts (forward `X · Wᵀ` with `Wᵀ` stored and padded to
/// whole vectors, `∂Y · W`, `∂Yᵀ · X`; each computing the columns the learner computes,
/// [`vector_cols`]), looped for about `seconds` of wall time; FLOPs counted as there, without
/// the padding. Per CPU second of the looping thread (as the learner's update is measured),
/// so the figure also holds when other threads share the cores: alone it is the wall rate.
pub fn host_gemm_gflops(spec: &NetSpec, rows: usize, seconds: f64) -> f64 {
    let mut rng = rand::rngs::StdRng::seed_from_u64(1);
    let mut r = |n: usize| -> Vec<f32> { (0..n).map(|_| rng.random_range(-1.0..1.0)).collect() };
    // Per layer: X [rows × pad(i)], Wᵀ [i × pad(o)], W [o × i], ∂Y [rows × pad(o)], and the
    // outputs Y [rows × pad(o)], ∂X [rows × pad(i)], ∂W [o × pad(i)].
    let ops: Vec<_> = products(spec)
        .into_iter()
        .map(|Layer { i, o, first }| {
            let (pi, po) = (padded(i), padded(o));
            (i, o, first, r(rows * pi), r(i * po), r(o * i), r(rows * po))
        })
        .collect();
    let mut out = vec![0.0f32; rows * ops.iter().map(|o| padded(o.0).max(padded(o.1))).max().unwrap_or(0)];
    let mut dw = vec![0.0f32; ops.iter().map(|o| o.1 * padded(o.0)).max().unwrap_or(0)];
    let per_round = update_flops_per_sample_epoch(spec) * rows as f64;
    let (start, cpu) = (Instant::now(), ThreadStart::now());
    let mut rounds = 0u64;
    while rounds == 0 || start.elapsed().as_secs_f64() < seconds {
        for (i, o, first, x, wt, w, dy) in &ops {
            let (pi, po) = (padded(*i), padded(*o));
            gemm(Strided::rows(x, rows, *i, pi), RowMajor { data: wt, stride: po }, vector_cols(*o), &mut out, po, None);
            if !first {
                gemm(Strided::rows(dy, rows, *o, po), RowMajor { data: w, stride: *i }, *i, &mut out, pi, None);
            }
            gemm(Strided::transposed(dy, *o, rows, po), RowMajor { data: x, stride: pi }, vector_cols(*i), &mut dw, pi, None);
            std::hint::black_box((&out, &dw));
        }
        rounds += 1;
    }
    per_round * rounds as f64 / cpu.elapsed().0.max(1e-9) / 1e9
}

/// CPU seconds of one minibatch step's element-wise work on `rows` rows, looped for about
/// `seconds` of wall time on this thread (per CPU second, as [`host_gemm_gflops`]): for both
/// networks, tanh of every hidden unit and its derivative `g · (1 − y²)` (the same
/// [`tanh_into`] and [`tanh_backward_in_place`] the learner runs), every layer's bias
/// gradient ([`column_sums`]), then [`Adam::step_host`] on every parameter (the gradient
/// norm, the clip and the moments). The loss, the Gaussian and the copies are left out:
/// what is timed is work any implementation of the update must do per element.
///
/// # Errors
///
/// If the optimizer or its variables cannot be made.
pub fn host_elementwise_s(spec: &NetSpec, rows: usize, seconds: f64) -> anyhow::Result<f64> {
    let mut rng = rand::rngs::StdRng::seed_from_u64(2);
    let mut r = |n: usize, s: f32| -> Vec<f32> { (0..n).map(|_| rng.random_range(-s..s)).collect() };
    // One set of buffers per hidden layer of each network: the pre-activation, its tanh, a
    // gradient.
    let widths = spec.hidden.iter().chain(&spec.hidden).map(|&h| padded(h as usize));
    let mut bufs: Vec<_> = widths.map(|w| (r(rows * w, 3.0), vec![0.0f32; rows * w], r(rows * w, 1.0))).collect();
    // Every layer's output gradient, `[rows × padded(out)]`, whose column sums are its bias's.
    let layers: Vec<_> = layer_shapes(spec).into_iter().map(|(_, o)| (padded(o), o, r(rows * padded(o), 1.0))).collect();
    let mut tensors = spec.policy_tensors();
    tensors.extend(spec.value_tensors());
    let vars = tensors
        .into_iter()
        .map(|(name, shape)| {
            let n = shape.iter().product::<usize>();
            Ok((name, Var::from_slice(&r(n, 0.1), shape.as_slice(), &Device::Cpu)?))
        })
        .collect::<candle_core::Result<Vec<_>>>()?;
    let mut adam = Adam::new(vars, 1e-5)?;
    let grads: Vec<Vec<f32>> = (0..adam.len()).map(|i| r(adam.value(i).len(), 0.01)).collect();
    let mut bias_grad = vec![0.0f32; layers.iter().map(|l| l.1).max().unwrap_or(0)];
    let (start, cpu) = (Instant::now(), ThreadStart::now());
    let mut rounds = 0u64;
    while rounds == 0 || start.elapsed().as_secs_f64() < seconds {
        for (z, y, g) in &mut bufs {
            tanh_into(z, y);
            tanh_backward_in_place(g, y);
        }
        for (ld, o, d) in &layers {
            column_sums(d, rows, *ld, &mut bias_grad[..*o]);
        }
        // A tiny rate: the weights stay where they started over any number of rounds.
        adam.step_host(&grads, 1e-12, 0.5)?;
        std::hint::black_box((&bufs, &bias_grad));
        rounds += 1;
    }
    Ok(cpu.elapsed().0 / rounds as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_networks_do_64k_flops_per_sample_and_epoch() {
        let spec = NetSpec::new(23, 7);
        assert_eq!(layer_shapes(&spec), [(23, 64), (64, 64), (64, 7), (23, 64), (64, 64), (64, 1)]);
        // 6 × (23·64 + 64·64 + 64·7 + 23·64 + 64·64 + 64·1), less the two first layers' input
        // gradients (2 × 2 · 23·64)
        assert_eq!(update_flops_per_sample_epoch(&spec), 64_000.0);
        let g = gemm_gflops(&spec, 64, 0.01).unwrap();
        assert!(g.is_finite() && g > 0.0, "{g}");
        let h = host_gemm_gflops(&spec, 64, 0.01);
        assert!(h.is_finite() && h > 0.0, "{h}");
        let e = host_elementwise_s(&spec, 64, 0.01).unwrap();
        assert!(e.is_finite() && e > 0.0, "{e}");
    }
}
