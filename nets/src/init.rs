//! Orthogonal initialisation, as `torch.nn.init.orthogonal_` does it: a Gaussian matrix made
//! orthonormal (Gram–Schmidt, here in f64), scaled by a gain. Seeded by the caller's RNG.
//!
//! The PPO convention: gain √2 on hidden layers, 0.01 on the policy's mean head, 1 on the value
//! head, zero biases, `log_std` 0.

use candle_core::Tensor;
use candle_nn::VarMap;
use rand::Rng;
use rand_distr::StandardNormal;

use crate::error::NetError;

/// Gain of hidden layers.
pub const HIDDEN_GAIN: f64 = std::f64::consts::SQRT_2;
/// Gain of the policy's mean head.
pub const POLICY_HEAD_GAIN: f64 = 0.01;
/// Gain of the value head.
pub const VALUE_HEAD_GAIN: f64 = 1.0;

/// A `[rows, cols]` row-major matrix with orthonormal rows (if `rows <= cols`) or columns
/// (otherwise), times `gain`.
///
/// Gram–Schmidt (twice, for stability) on the `min(rows, cols)` Gaussian vectors of length
/// `max(rows, cols)`; this equals QR with the signs fixed so `diag(R) > 0`, as torch does.
pub fn orthogonal<R: Rng + ?Sized>(rows: usize, cols: usize, gain: f64, rng: &mut R) -> Vec<f32> {
    let (long, short) = (rows.max(cols), rows.min(cols));
    // q[k]: the k-th orthonormal vector, of length `long`.
    let mut q: Vec<Vec<f64>> = Vec::with_capacity(short);
    while q.len() < short {
        let mut v: Vec<f64> = (0..long).map(|_| rng.sample(StandardNormal)).collect();
        for _ in 0..2 {
            for u in &q {
                let dot: f64 = v.iter().zip(u).map(|(a, b)| a * b).sum();
                v.iter_mut().zip(u).for_each(|(a, b)| *a -= dot * b);
            }
        }
        let norm = v.iter().map(|a| a * a).sum::<f64>().sqrt();
        // A (vanishingly unlikely) degenerate draw is simply redrawn.
        if norm > 1e-6 {
            v.iter_mut().for_each(|a| *a /= norm);
            q.push(v);
        }
    }
    let mut out = vec![0.0f32; rows * cols];
    for r in 0..rows {
        for c in 0..cols {
            // rows <= cols: row r is q[r]; otherwise column c is q[c].
            let x = if rows <= cols { q[r][c] } else { q[c][r] };
            out[r * cols + c] = (gain * x) as f32;
        }
    }
    out
}

/// Writes orthogonal weights and zero biases into the MLP tensors `tensors` of `varmap`
/// (`(name, shape)` pairs, as from [`NetSpec::policy_tensors`](trgail_proto::NetSpec::policy_tensors)):
/// `*.weight` of the layer named `head` gets `head_gain`, other weights [`HIDDEN_GAIN`];
/// everything else (biases, `log_std`) is set to 0.
pub fn init_mlp<R: Rng + ?Sized>(
    varmap: &mut VarMap,
    tensors: &[(String, Vec<usize>)],
    head: &str,
    head_gain: f64,
    rng: &mut R,
) -> Result<(), NetError> {
    let ctx = NetError::candle;
    for (name, shape) in tensors {
        let value = match shape.as_slice() {
            [rows, cols] if name.ends_with(".weight") => {
                let gain = if name.ends_with(&format!(".{head}.weight")) {
                    head_gain
                } else {
                    HIDDEN_GAIN
                };
                let w = orthogonal(*rows, *cols, gain, rng);
                Tensor::from_vec(w, (*rows, *cols), &candle_core::Device::Cpu)
                    .map_err(ctx("building an initial weight"))?
            }
            _ => Tensor::zeros(
                shape.as_slice(),
                candle_core::DType::F32,
                &candle_core::Device::Cpu,
            )
            .map_err(ctx("building an initial bias"))?,
        };
        varmap
            .set_one(name, &value)
            .map_err(ctx("writing an initial value into the VarMap"))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// `a · aᵀ` of a row-major `[rows, cols]` matrix.
    fn gram(a: &[f32], rows: usize, cols: usize) -> Vec<f64> {
        let mut g = vec![0.0; rows * rows];
        for i in 0..rows {
            for j in 0..rows {
                g[i * rows + j] = (0..cols)
                    .map(|k| f64::from(a[i * cols + k]) * f64::from(a[j * cols + k]))
                    .sum();
            }
        }
        g
    }

    #[test]
    fn rows_or_columns_are_orthonormal_times_the_gain() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(1);
        // Wide: W Wᵀ = gain² I (4 × 4).
        let w = orthogonal(4, 9, 2.0, &mut rng);
        let g = gram(&w, 4, 9);
        for i in 0..4 {
            for j in 0..4 {
                let want = if i == j { 4.0 } else { 0.0 };
                assert!((g[i * 4 + j] - want).abs() < 1e-5, "{g:?}");
            }
        }
        // Tall: Wᵀ W = gain² I; check via the transpose.
        let w = orthogonal(9, 4, 0.5, &mut rng);
        let wt: Vec<f32> = (0..4)
            .flat_map(|c| (0..9).map(move |r| (r, c)))
            .map(|(r, c)| w[r * 4 + c])
            .collect();
        let g = gram(&wt, 4, 9);
        for i in 0..4 {
            assert!((g[i * 4 + i] - 0.25).abs() < 1e-6);
        }
        // Seeded: the same seed gives the same matrix.
        let a = orthogonal(3, 3, 1.0, &mut rand::rngs::StdRng::seed_from_u64(5));
        let b = orthogonal(3, 3, 1.0, &mut rand::rngs::StdRng::seed_from_u64(5));
        assert_eq!(a, b);
    }
}
