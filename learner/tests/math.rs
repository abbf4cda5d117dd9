//! The shared math the learner relies on, against direct computations: the Gaussian
//! log-density and entropy of `trgail_nets`, and the observation normalizer's merged
//! moments.

use candle_core::{Device, Tensor};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use trgail_nets::{gaussian_entropy, gaussian_log_prob, ObsNormalizer, LN_2PI};
use trgail_proto::INITIAL_COUNT;

#[test]
fn gaussian_log_prob_and_entropy_match_the_closed_form() {
    let mut rng = StdRng::seed_from_u64(0);
    let (b, a) = (9, 7);
    let mean: Vec<f32> = (0..b * a).map(|_| rng.random_range(-2.0..2.0)).collect();
    let act: Vec<f32> = (0..b * a).map(|_| rng.random_range(-3.0..3.0)).collect();
    let log_std: Vec<f32> = (0..a).map(|_| rng.random_range(-1.5..1.0)).collect();
    let dev = Device::Cpu;
    let lp = gaussian_log_prob(
        &Tensor::from_slice(&mean, (b, a), &dev).unwrap(),
        &Tensor::from_slice(&log_std, a, &dev).unwrap(),
        &Tensor::from_slice(&act, (b, a), &dev).unwrap(),
    )
    .unwrap()
    .to_vec1::<f32>()
    .unwrap();
    for i in 0..b {
        // log N(x; μ, σ²) = −(x − μ)² / (2σ²) − ln σ − ½ ln 2π, summed over dimensions.
        let want: f64 = (0..a)
            .map(|j| {
                let (m, x, s) = (
                    f64::from(mean[i * a + j]),
                    f64::from(act[i * a + j]),
                    f64::from(log_std[j]),
                );
                -(x - m).powi(2) / (2.0 * (2.0 * s).exp()) - s - 0.5 * LN_2PI
            })
            .sum();
        assert!(
            (f64::from(lp[i]) - want).abs() < 1e-4 * (1.0 + want.abs()),
            "{} vs {want}",
            lp[i]
        );
    }
    // H = Σ ½ ln(2πe σ²) = Σ (½ (1 + ln 2π) + ln σ).
    let h: f32 = gaussian_entropy(&Tensor::from_slice(&log_std, a, &dev).unwrap())
        .unwrap()
        .to_scalar()
        .unwrap();
    let want: f64 = log_std
        .iter()
        .map(|&s| 0.5 * (1.0 + LN_2PI) + f64::from(s))
        .sum();
    assert!((f64::from(h) - want).abs() < 1e-5, "{h} vs {want}");
}

#[test]
fn normalizer_update_matches_direct_mean_and_variance() {
    let mut rng = StdRng::seed_from_u64(1);
    let dim = 3;
    let batches: Vec<Vec<f32>> = [5usize, 17, 40]
        .iter()
        .map(|&n| {
            (0..n * dim)
                .map(|i| rng.random_range(-4.0..4.0) + (i % dim) as f32 * 10.0)
                .collect()
        })
        .collect();
    let mut norm = ObsNormalizer::new(dim, 10.0);
    for b in &batches {
        norm.update(b);
    }
    let all: Vec<f32> = batches.concat();
    let n = (all.len() / dim) as f64;
    let total = n + INITIAL_COUNT;
    let s = norm.state();
    for j in 0..dim {
        let xs: Vec<f64> = all
            .iter()
            .skip(j)
            .step_by(dim)
            .map(|&x| f64::from(x))
            .collect();
        let mean = xs.iter().sum::<f64>() / n;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
        // The prior is a pseudo-sample of weight 1e-4 with mean 0 and variance 1:
        // mean' = n·mean / N, var' = (1e-4·1 + n·var + mean²·1e-4·n / N) / N with N = n + 1e-4.
        let want_mean = n * mean / total;
        let want_var = (INITIAL_COUNT + n * var + mean * mean * INITIAL_COUNT * n / total) / total;
        assert!(
            (s.mean[j] - want_mean).abs() < 1e-9 * (1.0 + mean.abs()),
            "{j}: {} vs {want_mean}",
            s.mean[j]
        );
        assert!(
            (s.var[j] - want_var).abs() < 1e-9 * (1.0 + var),
            "{j}: {} vs {want_var}",
            s.var[j]
        );
    }
    assert!((s.count - total).abs() < 1e-9);
}
