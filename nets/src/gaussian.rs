//! The diagonal Gaussian policy's log-density on plain slices, and its chain rule: the
//! learner's minibatch step computes log π(a | s) and the loss's gradient with respect to
//! the mean and log σ here, outside the autograd graph, and hands only those gradients to
//! backpropagation through the network (what [`gaussian_log_prob`](crate::gaussian_log_prob)
//! and [`gaussian_entropy`](crate::gaussian_entropy) give through autograd, without their
//! graph's dozen small tensors per minibatch).

use crate::policy::LN_2PI;

/// log N(a | μ, diag(e^{2s})) of each row: `mean` and `actions` are [B × A] row-major,
/// `log_std` is [A].
pub fn log_prob_rows(mean: &[f32], log_std: &[f32], actions: &[f32]) -> Vec<f32> {
    let a = log_std.len();
    let inv_var: Vec<f64> = log_std.iter().map(|&s| (-2.0 * f64::from(s)).exp()).collect();
    let norm = log_std.iter().map(|&s| f64::from(s)).sum::<f64>() + 0.5 * a as f64 * LN_2PI;
    mean.chunks_exact(a)
        .zip(actions.chunks_exact(a))
        .map(|(m, x)| {
            let quad: f64 = (0..a).map(|j| (f64::from(x[j]) - f64::from(m[j])).powi(2) * inv_var[j]).sum();
            (-0.5 * quad - norm) as f32
        })
        .collect()
}

/// The entropy of the Gaussian: Σ_j (s_j + ½ (1 + ln 2π)).
pub fn entropy(log_std: &[f32]) -> f32 {
    log_std.iter().map(|&s| f64::from(s) + 0.5 * (1.0 + LN_2PI)).sum::<f64>() as f32
}

/// Given `d_logp[b]` = ∂L/∂ log π(a_b | s_b), the gradients ∂L/∂μ ([B × A]) and ∂L/∂s ([A]):
/// ∂ log π_b / ∂μ_bj = (a_bj − μ_bj) e^{−2 s_j}, ∂ log π_b / ∂s_j = (a_bj − μ_bj)² e^{−2 s_j} − 1.
pub fn log_prob_backward(mean: &[f32], log_std: &[f32], actions: &[f32], d_logp: &[f32]) -> (Vec<f32>, Vec<f32>) {
    let a = log_std.len();
    let inv_var: Vec<f64> = log_std.iter().map(|&s| (-2.0 * f64::from(s)).exp()).collect();
    let mut d_mean = vec![0.0f32; mean.len()];
    let mut d_log_std = vec![0.0f64; a];
    for (b, &g) in d_logp.iter().enumerate() {
        let g = f64::from(g);
        for j in 0..a {
            let i = b * a + j;
            let z = (f64::from(actions[i]) - f64::from(mean[i])) * inv_var[j];
            d_mean[i] = (g * z) as f32;
            d_log_std[j] += g * (z * (f64::from(actions[i]) - f64::from(mean[i])) - 1.0);
        }
    }
    (d_mean, d_log_std.into_iter().map(|v| v as f32).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{gaussian_entropy, gaussian_log_prob};
    use candle_core::{Device, Tensor, Var};
    use rand::{Rng, SeedableRng};

    fn close(a: &[f32], b: &[f32], tol: f32) {
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() <= tol * (1.0 + y.abs()), "{a:?} vs {b:?}");
        }
    }

    #[test]
    fn values_and_gradients_match_autograd() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(3);
        let (rows, a) = (9, 4);
        let mut r = |n: usize, s: f32| -> Vec<f32> { (0..n).map(|_| rng.random_range(-s..s)).collect() };
        let (mean, log_std, actions, d_logp) = (r(rows * a, 1.0), r(a, 0.7), r(rows * a, 1.5), r(rows, 0.3));
        let dev = Device::Cpu;
        let mean_v = Var::from_slice(&mean, (rows, a), &dev).unwrap();
        let std_v = Var::from_slice(&log_std, a, &dev).unwrap();
        let act = Tensor::from_slice(&actions, (rows, a), &dev).unwrap();
        let lp = gaussian_log_prob(mean_v.as_tensor(), std_v.as_tensor(), &act).unwrap();
        close(&log_prob_rows(&mean, &log_std, &actions), &lp.to_vec1::<f32>().unwrap(), 1e-6);
        let h: f32 = gaussian_entropy(std_v.as_tensor()).unwrap().to_scalar().unwrap();
        close(&[entropy(&log_std)], &[h], 1e-6);
        // L = Σ_b d_logp[b] · log π_b: autograd's gradients against the closed forms.
        let g = Tensor::from_slice(&d_logp, rows, &dev).unwrap();
        let grads = (lp * g).unwrap().sum_all().unwrap().backward().unwrap();
        let (dm, ds) = log_prob_backward(&mean, &log_std, &actions, &d_logp);
        let auto_m = grads.get(mean_v.as_tensor()).unwrap().flatten_all().unwrap().to_vec1::<f32>().unwrap();
        let auto_s = grads.get(std_v.as_tensor()).unwrap().to_vec1::<f32>().unwrap();
        close(&dm, &auto_m, 1e-5);
        close(&ds, &auto_s, 1e-5);
    }
}
