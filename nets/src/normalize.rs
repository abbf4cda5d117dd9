//! Running observation normalization, as in the well-known `NormalizeObservation` wrapper:
//! running mean and variance merged batch by batch (Chan et al.'s parallel algorithm), then
//! `clip((obs − mean) / sqrt(var + 1e-8), −clip, clip)`.
//!
//! The learner updates it; its [`ObsNormState`] travels in every
//! [`PolicySnapshot`](trgail_proto::PolicySnapshot), and actors normalize with exactly the same
//! code ([`ObsNormalizer::normalize`]), so both sides feed the network the same numbers.

use trgail_proto::{ObsNormState, ValidationError};

/// Added to the variance before the square root.
pub const NORM_EPS: f64 = 1e-8;
/// Default clip of normalized observations.
pub const DEFAULT_OBS_CLIP: f32 = 10.0;

/// Mean and population variance of the rows of `rows` ([n, dim] f32), in f64: `(n, mean, var)`.
/// `n` is 0 (and the moments 0) for an empty batch.
pub fn batch_moments(rows: &[f32], dim: usize) -> (usize, Vec<f64>, Vec<f64>) {
    let mut mean = vec![0.0f64; dim];
    let mut var = vec![0.0f64; dim];
    if dim == 0 {
        return (0, mean, var);
    }
    let n = rows.len() / dim;
    if n == 0 {
        return (0, mean, var);
    }
    for row in rows.chunks_exact(dim) {
        for (m, &x) in mean.iter_mut().zip(row) {
            *m += f64::from(x);
        }
    }
    mean.iter_mut().for_each(|m| *m /= n as f64);
    for row in rows.chunks_exact(dim) {
        for ((v, &m), &x) in var.iter_mut().zip(&mean).zip(row) {
            let d = f64::from(x) - m;
            *v += d * d;
        }
    }
    var.iter_mut().for_each(|v| *v /= n as f64);
    (n, mean, var)
}

/// Merges a batch's moments into running ones, in place (Chan et al.):
///
/// ```text
/// δ = batch_mean − mean,  N = count + batch_count
/// mean' = mean + δ · batch_count / N
/// var'  = (var · count + batch_var · batch_count + δ² · count · batch_count / N) / N
/// count' = N
/// ```
///
/// `mean`, `var`, `batch_mean`, `batch_var` have the same length; a `batch_count` of 0 changes
/// nothing.
pub fn merge_moments(
    count: &mut f64,
    mean: &mut [f64],
    var: &mut [f64],
    batch_count: f64,
    batch_mean: &[f64],
    batch_var: &[f64],
) {
    if batch_count <= 0.0 {
        return;
    }
    let total = *count + batch_count;
    for (((m, v), &bm), &bv) in mean
        .iter_mut()
        .zip(var.iter_mut())
        .zip(batch_mean)
        .zip(batch_var)
    {
        let delta = bm - *m;
        *m += delta * batch_count / total;
        let m2 = *v * *count + bv * batch_count + delta * delta * *count * batch_count / total;
        *v = m2 / total;
    }
    *count = total;
}

/// An observation normalizer: an [`ObsNormState`] plus its f32 `mean` and `1/sqrt(var + eps)`
/// cached for the hot path.
#[derive(Debug, Clone, PartialEq)]
pub struct ObsNormalizer {
    state: ObsNormState,
    mean: Vec<f32>,
    inv_std: Vec<f32>,
}

impl ObsNormalizer {
    /// A fresh normalizer (see [`ObsNormState::new`]).
    pub fn new(obs_dim: usize, clip: f32) -> Self {
        Self::from_valid(ObsNormState::new(obs_dim, clip))
    }

    /// A normalizer in `state`, after checking it against `obs_dim`.
    pub fn from_state(state: ObsNormState, obs_dim: u32) -> Result<Self, ValidationError> {
        state.validate(obs_dim)?;
        Ok(Self::from_valid(state))
    }

    fn from_valid(state: ObsNormState) -> Self {
        let mut n = Self {
            state,
            mean: Vec::new(),
            inv_std: Vec::new(),
        };
        n.refresh();
        n
    }

    /// Recomputes the f32 caches from the state.
    fn refresh(&mut self) {
        self.mean = self.state.mean.iter().map(|&m| m as f32).collect();
        self.inv_std = self
            .state
            .var
            .iter()
            .map(|&v| (1.0 / (v + NORM_EPS).sqrt()) as f32)
            .collect();
    }

    /// The state, for snapshots and checkpoints.
    pub fn state(&self) -> &ObsNormState {
        &self.state
    }

    /// Observation width.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Merges the rows of `obs` ([n, dim] f32, raw) into the running moments. A trailing partial
    /// row is ignored.
    pub fn update(&mut self, obs: &[f32]) {
        let (n, batch_mean, batch_var) = batch_moments(obs, self.dim());
        let s = &mut self.state;
        merge_moments(
            &mut s.count,
            &mut s.mean,
            &mut s.var,
            n as f64,
            &batch_mean,
            &batch_var,
        );
        self.refresh();
    }

    /// `out = clip((obs − mean) · inv_std, −clip, clip)` row by row; obs and out: [n, dim] f32 of
    /// the same length (a trailing partial row is left untouched).
    #[inline(always)]
    pub fn normalize(&self, obs: &[f32], out: &mut [f32]) {
        let clip = self.state.clip;
        let dim = self.dim().max(1);
        for (o_row, x_row) in out.chunks_exact_mut(dim).zip(obs.chunks_exact(dim)) {
            for (((o, &x), &m), &s) in o_row
                .iter_mut()
                .zip(x_row)
                .zip(&self.mean)
                .zip(&self.inv_std)
            {
                *o = ((x - m) * s).max(-clip).min(clip);
            }
        }
    }

    /// [`Self::normalize`] into a new vector.
    pub fn normalized(&self, obs: &[f32]) -> Vec<f32> {
        let mut out = vec![0.0; obs.len()];
        self.normalize(obs, &mut out);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use trgail_proto::INITIAL_COUNT;

    #[test]
    fn merging_batches_equals_the_direct_moments() {
        // Data: dim 2, rows (1, 10), (2, 20), (3, 30), (4, 40), (5, 50).
        let rows: Vec<f32> = (1..=5).flat_map(|i| [i as f32, 10.0 * i as f32]).collect();
        // Merge in two batches (2 rows, then 3) into a fresh normalizer.
        let mut n = ObsNormalizer::new(2, 10.0);
        n.update(&rows[..4]);
        n.update(&rows[4..]);
        let s = n.state();
        // Direct: mean (3, 30), population var (2, 200), over 5 rows plus the 1e-4 prior
        // (mean 0, var 1): the prior shifts the mean by −3 · 1e-4 / 5.0001 ≈ −6.0e-5.
        let total = 5.0 + INITIAL_COUNT;
        assert!((s.count - total).abs() < 1e-12);
        let want_mean = [3.0 * 5.0 / total, 30.0 * 5.0 / total];
        // var = (1 · 1e-4 + var_data · 5 + mean_data² · 1e-4 · 5 / total) / total.
        let want_var = [
            (INITIAL_COUNT + 2.0 * 5.0 + 9.0 * INITIAL_COUNT * 5.0 / total) / total,
            (INITIAL_COUNT + 200.0 * 5.0 + 900.0 * INITIAL_COUNT * 5.0 / total) / total,
        ];
        for i in 0..2 {
            assert!((s.mean[i] - want_mean[i]).abs() < 1e-9, "{:?}", s.mean);
            assert!((s.var[i] - want_var[i]).abs() < 1e-9, "{:?}", s.var);
        }
        assert!((s.mean[0] - 3.0).abs() < 1e-4 && (s.var[1] - 200.0).abs() < 0.1);
    }

    #[test]
    fn merge_is_exact_against_a_direct_computation() {
        // Three batches of sizes 3, 1, 4 against one batch of all 8 (no prior: count 0 start).
        let xs = [0.5f32, -1.0, 2.0, 7.0, 3.0, 3.0, -2.5, 0.0];
        let (mut count, mut mean, mut var) = (0.0, vec![0.0], vec![0.0]);
        for part in [&xs[..3], &xs[3..4], &xs[4..]] {
            let (n, bm, bv) = batch_moments(part, 1);
            merge_moments(&mut count, &mut mean, &mut var, n as f64, &bm, &bv);
        }
        let (n, dm, dv) = batch_moments(&xs, 1);
        assert_eq!(count, n as f64);
        // mean = 12 / 8 = 1.5; var = Σx²/8 − mean² = 78.5/8 − 2.25 = 9.8125 − 2.25 = 7.5625
        assert!((mean[0] - 1.5).abs() < 1e-12 && (dm[0] - 1.5).abs() < 1e-12);
        assert!((var[0] - 7.5625).abs() < 1e-12 && (dv[0] - 7.5625).abs() < 1e-12);
    }

    #[test]
    fn normalize_centres_scales_and_clips() {
        let state = ObsNormState {
            count: 10.0,
            mean: vec![1.0, -2.0],
            var: vec![4.0, 0.0],
            clip: 5.0,
        };
        let n = ObsNormalizer::from_state(state, 2).unwrap();
        // Row 0: (3 − 1) / sqrt(4 + 1e-8) ≈ 1 and (−2 − −2) / sqrt(1e-8) = 0.
        // Row 1: (1 − 1) / 2 = 0 and (−1.998 + 2) / 1e-4 = 20, clipped to 5.
        let out = n.normalized(&[3.0, -2.0, 1.0, -1.998]);
        assert!((out[0] - 1.0).abs() < 1e-6 && out[1] == 0.0);
        assert_eq!(&out[2..], &[0.0, 5.0]);
        // An empty batch changes nothing.
        let mut m = n.clone();
        m.update(&[]);
        assert_eq!(m, n);
    }
}
