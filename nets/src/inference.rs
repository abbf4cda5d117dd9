//! [`InferencePolicy`]: a policy snapshot loaded for acting, with a plain-Rust batch forward
//! pass (no tensor allocations, no thread pool) for the actors' hot loop.
//!
//! Loading goes through the same [`PolicyNet::new`] the learner uses, from tensors checked
//! name by name and shape by shape against the snapshot's [`NetSpec`]; the weights are then
//! copied into transposed row-major arrays for the forward pass:
//!
//! ```text
//! obs [n, obs] ─ normalize ─► x ─ (x·Wᵀ + b, tanh) × hidden ─ x·Wᵀ + b ─► mean [n, act]
//! action = mean + exp(log_std) · ε,  ε ~ N(0, I) drawn or given   (deterministic: action = mean)
//! logp   = −½ Σ ε² − Σ log_std − ½ act · ln 2π
//! ```

use candle_nn::VarBuilder;
use rand::Rng;
use rand_distr::StandardNormal;

use crate::error::NetError;
use crate::normalize::ObsNormalizer;
use crate::policy::{PolicyNet, LN_2PI};
use trgail_proto::{NetSpec, ObsNormState, PolicySnapshot, POLICY_PREFIX};
use crate::tanh::tanh_in_place;
use crate::weights::{load_checked, to_candle, F32Tensor};

/// A dense layer for the forward pass: `y = x · Wᵀ + b` (also the discriminator scorer's).
#[derive(Debug, Clone)]
pub(crate) struct Dense {
    /// w: [output, input] f32, as stored: rows for the dot-product form.
    w: Vec<f32>,
    /// wt: [input, output] f32, `W` transposed: contiguous outputs for the blocked form.
    wt: Vec<f32>,
    /// bias: \[output\] f32.
    bias: Vec<f32>,
}

impl Dense {
    /// From a `[output, input]` weight and an `[output]` bias.
    pub(crate) fn new(weight: &F32Tensor, bias: &F32Tensor) -> Self {
        let (output, input) = (weight.shape[0], weight.shape[1]);
        let mut wt = vec![0.0; input * output];
        for o in 0..output {
            for i in 0..input {
                wt[i * output + o] = weight.data[o * input + i];
            }
        }
        Self {
            w: weight.data.clone(),
            wt,
            bias: bias.data.clone(),
        }
    }

    pub(crate) fn output(&self) -> usize {
        self.bias.len()
    }

    /// y = x · Wᵀ + b for one row: x [input], y [output].
    ///
    /// Outputs go [`LANES`] at a time with accumulators in registers, each lane summing
    /// `b_j + x_0 W[j, 0] + x_1 W[j, 1] + …` in this order; the last `output % LANES` outputs
    /// (all of a small head) are dot products with [`DOT_LANES`] partial sums. Either way the
    /// order of operations is fixed by this code, not by the vector width the compiler picks,
    /// so every build computes the same bits.
    #[inline(always)]
    pub(crate) fn forward(&self, x: &[f32], y: &mut [f32]) {
        let out = self.output();
        let blocked = out - out % LANES;
        for j0 in (0..blocked).step_by(LANES) {
            let mut acc = [0.0f32; LANES];
            acc.copy_from_slice(&self.bias[j0..j0 + LANES]);
            for (&xi, row) in x.iter().zip(self.wt.chunks_exact(out)) {
                if let Ok(w) = <&[f32; LANES]>::try_from(&row[j0..j0 + LANES]) {
                    for k in 0..LANES {
                        acc[k] += xi * w[k];
                    }
                }
            }
            y[j0..j0 + LANES].copy_from_slice(&acc);
        }
        let tail = y[blocked..].iter_mut().zip(&self.bias[blocked..]);
        for ((yj, &bj), row) in tail.zip(self.w.chunks_exact(x.len().max(1)).skip(blocked)) {
            *yj = bj + dot(x, row);
        }
    }
}

/// Outputs a [`Dense::forward`] keeps in registers at once.
const LANES: usize = 16;
/// Partial sums of [`dot`].
const DOT_LANES: usize = 8;

/// Σ a_i b_i with [`DOT_LANES`] partial sums, combined pairwise, then the tail in order.
#[inline(always)]
fn dot(a: &[f32], b: &[f32]) -> f32 {
    let mut acc = [0.0f32; DOT_LANES];
    let (mut ca, mut cb) = (a.chunks_exact(DOT_LANES), b.chunks_exact(DOT_LANES));
    for (x, y) in (&mut ca).zip(&mut cb) {
        for k in 0..DOT_LANES {
            acc[k] += x[k] * y[k];
        }
    }
    let mut s = ((acc[0] + acc[4]) + (acc[2] + acc[6])) + ((acc[1] + acc[5]) + (acc[3] + acc[7]));
    for (x, y) in ca.remainder().iter().zip(cb.remainder()) {
        s += x * y;
    }
    s
}

/// A policy snapshot ready to act.
#[derive(Debug, Clone)]
pub struct InferencePolicy {
    version: u64,
    spec: NetSpec,
    norm: ObsNormalizer,
    /// Hidden layers, then the mean head.
    layers: Vec<Dense>,
    /// std: \[act\] f32, `exp(log_std)`.
    std: Vec<f32>,
    /// `−Σ log_std − ½ act · ln 2π`: the log-density at the mean.
    logp_at_mean: f32,
    /// The same weights as a candle network, for batched tensor use (evaluation, tests).
    net: PolicyNet,
}

impl InferencePolicy {
    /// Loads a snapshot: checks the spec, the normalizer state against it, and every weight's
    /// name, shape, dtype and finiteness. Any mismatch is a [`NetError`], never a panic.
    pub fn from_snapshot(snapshot: &PolicySnapshot) -> Result<Self, NetError> {
        Self::from_parts(
            snapshot.version,
            &snapshot.spec,
            &snapshot.weights,
            &snapshot.obs_norm,
        )
    }

    /// [`Self::from_snapshot`] from the pieces of a snapshot.
    pub fn from_parts(
        version: u64,
        spec: &NetSpec,
        weights: &[u8],
        obs_norm: &ObsNormState,
    ) -> Result<Self, NetError> {
        spec.validate().map_err(NetError::Spec)?;
        let norm =
            ObsNormalizer::from_state(obs_norm.clone(), spec.obs_dim).map_err(NetError::ObsNorm)?;
        let tensors = load_checked(weights, &spec.policy_tensors())?;
        let vb = VarBuilder::from_tensors(
            to_candle(&tensors)?,
            candle_core::DType::F32,
            &candle_core::Device::Cpu,
        );
        let net = PolicyNet::new(&vb, spec)
            .map_err(NetError::candle("building the policy from its weights"))?;

        let p = POLICY_PREFIX;
        let get = |name: String| tensors.get(&name).ok_or(NetError::MissingTensor { name });
        let mut layers = Vec::with_capacity(spec.hidden.len() + 1);
        for i in 0..spec.hidden.len() {
            layers.push(Dense::new(
                get(format!("{p}.l{i}.weight"))?,
                get(format!("{p}.l{i}.bias"))?,
            ));
        }
        layers.push(Dense::new(
            get(format!("{p}.mean.weight"))?,
            get(format!("{p}.mean.bias"))?,
        ));
        let log_std = &get(format!("{p}.log_std"))?.data;
        let log_std_sum: f64 = log_std.iter().map(|&v| f64::from(v)).sum();
        Ok(Self {
            version,
            spec: spec.clone(),
            norm,
            layers,
            std: log_std.iter().map(|&v| v.exp()).collect(),
            logp_at_mean: (-log_std_sum - 0.5 * log_std.len() as f64 * LN_2PI) as f32,
            net,
        })
    }

    /// The same policy with its action noise multiplied by `factor`: std ← factor · std (the
    /// mean is untouched), and the log-densities [`Self::act`] reports are the scaled
    /// Gaussian's (the candle network of [`Self::net`] keeps the file's std). `trgail
    /// expert record --std-scale` samples a quieter expert this way.
    /// Fails with [`NetError::StdScale`] unless `factor` is finite and above 0.
    pub fn with_std_scaled(mut self, factor: f32) -> Result<Self, NetError> {
        if !(factor.is_finite() && factor > 0.0) {
            return Err(NetError::StdScale { factor });
        }
        for s in &mut self.std {
            *s *= factor;
        }
        self.logp_at_mean -= self.std.len() as f32 * factor.ln();
        Ok(self)
    }

    /// The snapshot's policy version.
    pub fn version(&self) -> u64 {
        self.version
    }

    /// The architecture.
    pub fn spec(&self) -> &NetSpec {
        &self.spec
    }

    /// The observation normalizer the policy was trained with.
    pub fn normalizer(&self) -> &ObsNormalizer {
        &self.norm
    }

    /// The same policy as a candle network (it takes normalized observations).
    pub fn net(&self) -> &PolicyNet {
        &self.net
    }

    /// Acts for `n = logp.len()` observations at once.
    ///
    /// - obs: [n, obs_dim] f32, raw (this normalizes them);
    /// - actions: [n, act_dim] f32, written: the unclipped sample `mean + std · ε`, or the mean
    ///   when `deterministic`;
    /// - logp: \[n\] f32, written: log π(action | obs).
    ///
    /// Fails with [`NetError::Length`] if the lengths disagree; then nothing is written.
    pub fn act<R: Rng + ?Sized>(
        &self,
        obs: &[f32],
        deterministic: bool,
        rng: &mut R,
        actions: &mut [f32],
        logp: &mut [f32],
    ) -> Result<(), NetError> {
        let noise = if deterministic { Noise::Mean } else { Noise::Sampled(rng) };
        self.act_checked(obs, noise, actions, logp)
    }

    /// Acts like [`Self::act`] with the standard-normal draws given: `eps` is [n, act_dim],
    /// the ε of `action = mean + std · ε`, and logp is the Gaussian's log-density of the
    /// action (its marginal, whatever made ε). The actors pass temporally correlated ε
    /// here (each ε still N(0, 1) on its own).
    ///
    /// Fails with [`NetError::Length`] if the lengths disagree; then nothing is written.
    pub fn act_with_noise(&self, obs: &[f32], eps: &[f32], actions: &mut [f32], logp: &mut [f32]) -> Result<(), NetError> {
        check_len("eps", eps.len(), actions.len())?;
        self.act_checked::<dyn rand::RngCore>(obs, Noise::Given(eps), actions, logp)
    }

    /// Checks the lengths, then runs [`Self::act_rows`] (through AVX2 where the CPU has it).
    fn act_checked<R: Rng + ?Sized>(
        &self,
        obs: &[f32],
        noise: Noise<'_, R>,
        actions: &mut [f32],
        logp: &mut [f32],
    ) -> Result<(), NetError> {
        let n = logp.len();
        let (od, ad) = (self.spec.obs_dim as usize, self.spec.act_dim as usize);
        check_len("obs", obs.len(), n * od)?;
        check_len("actions", actions.len(), n * ad)?;
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: `act_avx2` only differs from `act_rows` in being compiled for AVX2, which
            // the CPU was just found to support.
            unsafe { self.act_avx2(obs, noise, actions, logp) };
            return Ok(());
        }
        self.act_rows(obs, noise, actions, logp);
        Ok(())
    }

    /// [`Self::act_rows`] compiled with AVX2 (8-wide) instead of the baseline SSE2. The results
    /// are bit-identical: every loop is lane-wise (no reductions across lanes) and Rust never
    /// fuses `*` and `+`.
    ///
    /// # Safety
    ///
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn act_avx2<R: Rng + ?Sized>(&self, obs: &[f32], noise: Noise<'_, R>, actions: &mut [f32], logp: &mut [f32]) {
        self.act_rows(obs, noise, actions, logp)
    }

    /// The body of [`Self::act`], on buffers whose lengths it has checked.
    #[inline(always)]
    fn act_rows<R: Rng + ?Sized>(&self, obs: &[f32], mut noise: Noise<'_, R>, actions: &mut [f32], logp: &mut [f32]) {
        let (od, ad) = (self.spec.obs_dim as usize, self.spec.act_dim as usize);
        let width = self
            .layers
            .iter()
            .map(Dense::output)
            .max()
            .unwrap_or(0)
            .max(od);
        let (mut x, mut h) = (vec![0.0f32; width], vec![0.0f32; width]);
        let mut drawn = vec![0.0f32; ad];
        let Some((head, hidden)) = self.layers.split_last() else {
            return;
        };
        for (row, ((o, a), lp)) in obs
            .chunks_exact(od)
            .zip(actions.chunks_exact_mut(ad))
            .zip(logp.iter_mut())
            .enumerate()
        {
            self.norm.normalize(o, &mut x[..od]);
            let mut input = od;
            for layer in hidden {
                let out = layer.output();
                layer.forward(&x[..input], &mut h[..out]);
                tanh_in_place(&mut h[..out]);
                std::mem::swap(&mut x, &mut h);
                input = out;
            }
            head.forward(&x[..input], a);
            // This row's ε, chosen once per row (the mean action needs none).
            let eps: &[f32] = match &mut noise {
                Noise::Mean => {
                    *lp = self.logp_at_mean;
                    continue;
                }
                Noise::Sampled(rng) => {
                    for e in &mut drawn {
                        *e = rng.sample(StandardNormal);
                    }
                    &drawn
                }
                Noise::Given(e) => &e[row * ad..(row + 1) * ad],
            };
            let mut sq = 0.0f32;
            for ((aj, &s), &e) in a.iter_mut().zip(&self.std).zip(eps) {
                *aj += s * e;
                sq += e * e;
            }
            *lp = self.logp_at_mean - 0.5 * sq;
        }
    }
}

/// Where [`InferencePolicy::act_rows`] takes its ε from.
enum Noise<'a, R: ?Sized> {
    /// None: the mean action (ε = 0).
    Mean,
    /// Fresh draws from the generator, row by row and dimension by dimension.
    Sampled(&'a mut R),
    /// Given, [n, act_dim].
    Given(&'a [f32]),
}

fn check_len(what: &'static str, got: usize, expected: usize) -> Result<(), NetError> {
    if got == expected {
        Ok(())
    } else {
        Err(NetError::Length {
            what,
            got,
            expected,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn scaling_the_std_scales_the_noise_and_keeps_the_mean() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(9);
        let spec = NetSpec::new(23, 7);
        let weights = crate::random_policy_weights(&spec, &mut rng);
        let p = InferencePolicy::from_parts(1, &spec, &weights, &ObsNormState::new(23, 10.0)).unwrap();
        let obs: Vec<f32> = (0..3 * 23).map(|_| rng.random_range(-3.0..3.0)).collect();
        let act = |p: &InferencePolicy, det: bool| {
            let (mut a, mut l) = (vec![0.0; 21], vec![0.0; 3]);
            p.act(&obs, det, &mut rand::rngs::StdRng::seed_from_u64(5), &mut a, &mut l).unwrap();
            (a, l)
        };
        let (mean, _) = act(&p, true);
        let (wide, logp_wide) = act(&p, false);
        let q = p.clone().with_std_scaled(0.25).unwrap();
        let (mean_q, _) = act(&q, true);
        let (narrow, logp_narrow) = act(&q, false);
        assert_eq!(mean, mean_q, "the mean action does not move");
        for i in 0..21 {
            // The same ε, a quarter of the noise.
            let want = 0.25 * (wide[i] - mean[i]);
            assert!((narrow[i] - mean[i] - want).abs() < 1e-5, "{i}: {} vs {want}", narrow[i] - mean[i]);
        }
        // Same ε: log π rises by act · ln 4 (the density of a 4× narrower Gaussian).
        for (w, n) in logp_wide.iter().zip(&logp_narrow) {
            assert!((n - w - 7.0 * 4f32.ln()).abs() < 1e-4, "{w} → {n}");
        }
        for bad in [0.0, -1.0, f32::NAN, f32::INFINITY] {
            assert!(matches!(p.clone().with_std_scaled(bad), Err(NetError::StdScale { .. })), "{bad}");
        }
    }

    #[test]
    fn every_code_path_computes_the_same_bits() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(4);
        // 23 → 64 → 40 → 7: blocked outputs, a 40 = 2·16 + 8 remainder, a dot-product head.
        let spec = NetSpec {
            hidden: vec![64, 40],
            ..NetSpec::new(23, 7)
        };
        let weights = crate::random_policy_weights(&spec, &mut rng);
        let p =
            InferencePolicy::from_parts(3, &spec, &weights, &ObsNormState::new(23, 10.0)).unwrap();
        let obs: Vec<f32> = (0..5 * 23).map(|_| rng.random_range(-3.0..3.0)).collect();
        let (mut a1, mut l1) = (vec![0.0; 35], vec![0.0; 5]);
        let (mut a2, mut l2) = (vec![0.0; 35], vec![0.0; 5]);
        // `act` dispatches (AVX2 where the CPU has it); `act_rows` is the baseline build.
        p.act(
            &obs,
            false,
            &mut rand::rngs::StdRng::seed_from_u64(1),
            &mut a1,
            &mut l1,
        )
        .unwrap();
        p.act_rows(
            &obs,
            Noise::Sampled(&mut rand::rngs::StdRng::seed_from_u64(1)),
            &mut a2,
            &mut l2,
        );
        assert_eq!((a1, l1), (a2, l2));
    }

    #[test]
    fn given_noise_acts_as_the_same_draws_sampled() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(4);
        let spec = NetSpec::new(23, 7);
        let weights = crate::random_policy_weights(&spec, &mut rng);
        let p = InferencePolicy::from_parts(1, &spec, &weights, &ObsNormState::new(23, 10.0)).unwrap();
        let obs: Vec<f32> = (0..4 * 23).map(|_| rng.random_range(-3.0..3.0)).collect();
        let (mut a1, mut l1) = (vec![0.0; 28], vec![0.0; 4]);
        p.act(&obs, false, &mut rand::rngs::StdRng::seed_from_u64(8), &mut a1, &mut l1).unwrap();
        let mut draws = rand::rngs::StdRng::seed_from_u64(8);
        let eps: Vec<f32> = (0..28).map(|_| draws.sample(StandardNormal)).collect();
        let (mut a2, mut l2) = (vec![0.0; 28], vec![0.0; 4]);
        p.act_with_noise(&obs, &eps, &mut a2, &mut l2).unwrap();
        assert_eq!((&a1, &l1), (&a2, &l2));
        // ε = 0 is the mean, at the mean's density.
        let (mut mean, mut lm) = (vec![0.0; 28], vec![0.0; 4]);
        p.act(&obs, true, &mut rng, &mut mean, &mut lm).unwrap();
        p.act_with_noise(&obs, &[0.0; 28], &mut a2, &mut l2).unwrap();
        assert_eq!((&mean, &lm), (&a2, &l2));
        // A short ε is refused, and nothing is written.
        let err = p.act_with_noise(&obs, &[0.0; 27], &mut a2, &mut l2).unwrap_err();
        assert!(err.to_string().contains("eps"), "{err}");
        assert_eq!(a2, mean);
    }
}
