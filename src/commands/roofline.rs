//! The learner's roofline for `trgail bench train`: how many FLOPs a PPO update does per
//! sample and epoch, and how fast candle's own matrix multiply runs on exactly the update's
//! shapes (one thread, as the learner runs), so the update's throughput can be read as a
//! fraction of that limit.

use candle_core::{Device, Tensor};
use std::time::Instant;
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

/// FLOPs of one sample through one epoch of the update: per layer, the forward product
/// and the two backward ones (input and weight gradients), 2 FLOPs per multiply-add each.
/// Element-wise work (activations, loss, Adam) is left out: it is what a GEMM cannot show.
pub fn update_flops_per_sample_epoch(spec: &NetSpec) -> f64 {
    layer_shapes(spec).iter().map(|&(i, o)| 6.0 * (i * o) as f64).sum()
}

/// GFLOP/s of candle's matmul doing the update's products for `rows`-row minibatches
/// (forward `x·Wᵀ`, backward `dY·W` and `dYᵀ·x` for every layer), looped for about
/// `seconds`.
pub fn gemm_gflops(spec: &NetSpec, rows: usize, seconds: f64) -> candle_core::Result<f64> {
    let dev = Device::Cpu;
    let mut ops = Vec::new();
    for (i, o) in layer_shapes(spec) {
        let x = Tensor::randn(0f32, 1.0, (rows, i), &dev)?;
        let w = Tensor::randn(0f32, 1.0, (o, i), &dev)?;
        let dy = Tensor::randn(0f32, 1.0, (rows, o), &dev)?;
        ops.push((x, w, dy));
    }
    let per_round = update_flops_per_sample_epoch(spec) * rows as f64;
    let start = Instant::now();
    let mut rounds = 0u64;
    // As a linear layer and its backward pass multiply: through transposed views.
    while rounds == 0 || start.elapsed().as_secs_f64() < seconds {
        for (x, w, dy) in &ops {
            std::hint::black_box(x.matmul(&w.t()?)?);
            std::hint::black_box(dy.matmul(w)?);
            std::hint::black_box(dy.t()?.matmul(x)?);
        }
        rounds += 1;
    }
    Ok(per_round * rounds as f64 / start.elapsed().as_secs_f64() / 1e9)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_networks_do_70k_flops_per_sample_and_epoch() {
        let spec = NetSpec::new(23, 7);
        assert_eq!(layer_shapes(&spec), [(23, 64), (64, 64), (64, 7), (23, 64), (64, 64), (64, 1)]);
        // 6 × (23·64 + 64·64 + 64·7 + 23·64 + 64·64 + 64·1)
        assert_eq!(update_flops_per_sample_epoch(&spec), 69_888.0);
        let g = gemm_gflops(&spec, 64, 0.01).unwrap();
        assert!(g.is_finite() && g > 0.0, "{g}");
    }
}
