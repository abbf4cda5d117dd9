//! The discriminator's weights schema and [`DiscScorer`]: a
//! [`DiscriminatorSnapshot`] loaded for scoring, with a plain-Rust batch forward pass (no
//! tensors, no thread pool) for the learner, which scores every transition of an update.
//!
//! ```text
//! obs [n, obs] ─ normalize ─┐
//! act [n, act] ─ disc_action ┴► x [n, obs+act] ─ (x·Wᵀ + b, tanh) × hidden ─ x·wᵀ + b ─► logit [n]
//! ```
//!
//! A discriminator of the observation alone (the discriminator's `inputs = "obs"`) has a first
//! layer `obs` wide and takes `x = normalize(obs)`; the snapshot's `act_dim` and action range
//! still describe the task's actions, and the scorer tells the two kinds apart by that width.
//!
//! The discriminator crate trains the same network with candle (`linear` then [`tanh`] per
//! hidden layer, a linear head); this module computes the same function with the same
//! activation ([`tanh_f32`], which the candle op applies elementwise), the same normalizer code
//! and the same action scaling ([`disc_action`]), so only the order of the dot products' sums
//! differs (a few ulps).
//!
//! [`tanh`]: crate::tanh()
//! [`tanh_f32`]: crate::tanh_f32

use crate::error::NetError;
use crate::inference::Dense;
use crate::normalize::ObsNormalizer;
use crate::tanh::tanh_in_place;
use crate::weights::{check_tensors, parse_f32_tensors};
use trgail_proto::{mlp_dims, mlp_tensors, DiscriminatorSnapshot, Message};

/// Path of the discriminator's tensors (`disc.l0.weight`, …).
pub const DISC_PREFIX: &str = "disc";
/// Name of the output layer (`disc.logit.weight [1, h_last]`, `disc.logit.bias [1]`).
pub const DISC_HEAD: &str = "logit";

/// `(name, shape)` of every tensor of a discriminator whose input is `in_dim` wide
/// (`obs_dim + act_dim`) with hidden widths `hidden`: `disc.l{i}.weight [h_i, in_i]`,
/// `disc.l{i}.bias [h_i]`, `disc.logit.weight [1, h_last]`, `disc.logit.bias [1]`. This is
/// the schema snapshots and checkpoints are checked against.
pub fn disc_tensors(in_dim: usize, hidden: &[usize]) -> Vec<(String, Vec<usize>)> {
    mlp_tensors(DISC_PREFIX, DISC_HEAD, &disc_layer_dims(in_dim, hidden))
}

/// `(in, out)` of every layer of a discriminator with input width `in_dim` and hidden widths
/// `hidden`, the one-logit head last.
pub fn disc_layer_dims(in_dim: usize, hidden: &[usize]) -> Vec<(usize, usize)> {
    mlp_dims(in_dim, hidden.iter().copied(), 1)
}

/// An action component as the discriminator sees it: clipped to the control range `[lo, hi]`
/// and mapped linearly onto `[-1, 1]` (`lo` → −1, `hi` → 1), so that every action input is on
/// the scale of the normalized observations whatever the task's torque limits (Pusher ±2,
/// Thrower ±15). NaN becomes the range's centre (0); a range with `hi <= lo` gives 0. Never
/// panics.
#[inline(always)]
pub fn disc_action(v: f32, lo: f32, hi: f32) -> f32 {
    let half = 0.5 * (hi - lo);
    if v.is_nan() || half.is_nan() || half <= 0.0 {
        return 0.0;
    }
    let mid = 0.5 * (hi + lo);
    ((v.max(lo).min(hi) - mid) / half).clamp(-1.0, 1.0)
}

/// A discriminator snapshot ready to score (obs, action) pairs.
#[derive(Debug, Clone)]
pub struct DiscScorer {
    version: u64,
    obs_dim: usize,
    act_dim: usize,
    /// Whether D reads the action (its first layer is `obs_dim + act_dim` wide) or the
    /// observation alone (`obs_dim` wide).
    uses_action: bool,
    norm: ObsNormalizer,
    act_low: Vec<f32>,
    act_high: Vec<f32>,
    /// Hidden layers, then the one-output head.
    layers: Vec<Dense>,
}

impl DiscScorer {
    /// Loads a snapshot: validates it (dimensions, hidden widths, normalizer, action range),
    /// then checks every weight's name, shape, dtype and finiteness against
    /// [`disc_tensors`] of its `obs_dim + act_dim` (D of observation and action) or else of
    /// its `obs_dim` (D of the observation alone) and `hidden`. Any mismatch is a
    /// [`NetError`] (the one against `obs_dim + act_dim`), never a panic.
    pub fn from_snapshot(snap: &DiscriminatorSnapshot) -> Result<Self, NetError> {
        snap.validate().map_err(NetError::DiscSnapshot)?;
        let (obs_dim, act_dim) = (snap.obs_dim as usize, snap.act_dim as usize);
        let hidden: Vec<usize> = snap.hidden.iter().map(|&h| h as usize).collect();
        // Parsed once, then checked against D(s, a)'s schema or else D(s)'s.
        let tensors = parse_f32_tensors(&snap.weights)?;
        let uses_action = match check_tensors(&tensors, &disc_tensors(obs_dim + act_dim, &hidden)) {
            Ok(()) => true,
            Err(full) => {
                check_tensors(&tensors, &disc_tensors(obs_dim, &hidden)).map_err(|_| full)?;
                false
            }
        };
        let norm = ObsNormalizer::from_state(snap.obs_norm.clone(), snap.obs_dim)
            .map_err(NetError::ObsNorm)?;
        let get = |name: String| tensors.get(&name).ok_or(NetError::MissingTensor { name });
        let layer = |name: &str| -> Result<Dense, NetError> {
            Ok(Dense::new(
                get(format!("{DISC_PREFIX}.{name}.weight"))?,
                get(format!("{DISC_PREFIX}.{name}.bias"))?,
            ))
        };
        let mut layers = (0..hidden.len())
            .map(|i| layer(&format!("l{i}")))
            .collect::<Result<Vec<_>, _>>()?;
        layers.push(layer(DISC_HEAD)?);
        Ok(Self {
            version: snap.version,
            obs_dim,
            act_dim,
            uses_action,
            norm,
            act_low: snap.act_low.clone(),
            act_high: snap.act_high.clone(),
            layers,
        })
    }

    /// The snapshot's discriminator version.
    pub fn version(&self) -> u64 {
        self.version
    }

    /// Observation width.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// Action width (of the rows [`Self::logits`] takes, whether or not D reads them).
    pub fn act_dim(&self) -> usize {
        self.act_dim
    }

    /// Whether D reads the action, or the observation alone.
    pub fn uses_action(&self) -> bool {
        self.uses_action
    }

    /// The observation normalizer the snapshot's inputs go through.
    pub fn normalizer(&self) -> &ObsNormalizer {
        &self.norm
    }

    /// Logits of D for `n = obs.len() / obs_dim` rows: obs [n, obs_dim] raw (normalized
    /// here), act [n, act_dim] (NaN → 0, then clipped to the snapshot's range; checked but not
    /// read by a D of the observation alone). `D = σ(logit)`
    /// and `log D = −softplus(−logit)`. Fails with [`NetError::Length`] when `obs` is not whole
    /// rows or `act` does not have the same number of rows.
    pub fn logits(&self, obs: &[f32], act: &[f32]) -> Result<Vec<f32>, NetError> {
        let n = obs.len() / self.obs_dim.max(1);
        if obs.len() != n * self.obs_dim {
            return Err(NetError::Length {
                what: "obs",
                got: obs.len(),
                expected: n * self.obs_dim,
            });
        }
        if act.len() != n * self.act_dim {
            return Err(NetError::Length {
                what: "act",
                got: act.len(),
                expected: n * self.act_dim,
            });
        }
        let mut out = vec![0.0f32; n];
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            unsafe { self.rows_avx2(obs, act, &mut out) };
            return Ok(out);
        }
        self.rows(obs, act, &mut out);
        Ok(out)
    }

    /// [`Self::rows`] compiled for AVX2 (bit-identical: every loop is lane-wise and Rust never
    /// fuses `*` and `+`).
    ///
    /// # Safety
    ///
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn rows_avx2(&self, obs: &[f32], act: &[f32], out: &mut [f32]) {
        self.rows(obs, act, out)
    }

    /// The forward pass over rows whose lengths [`Self::logits`] has checked.
    #[inline(always)]
    fn rows(&self, obs: &[f32], act: &[f32], out: &mut [f32]) {
        let (od, ad) = (self.obs_dim, self.act_dim);
        let width = self
            .layers
            .iter()
            .map(Dense::output)
            .max()
            .unwrap_or(1)
            .max(od + ad);
        let (mut x, mut h) = (vec![0.0f32; width], vec![0.0f32; width]);
        let Some((head, hidden)) = self.layers.split_last() else {
            return;
        };
        for ((o, a), logit) in obs
            .chunks_exact(od.max(1))
            .zip(act.chunks_exact(ad.max(1)))
            .zip(out.iter_mut())
        {
            self.norm.normalize(o, &mut x[..od]);
            let mut input = od;
            if self.uses_action {
                let clipped = self.act_low.iter().zip(&self.act_high);
                for ((xj, &v), (&lo, &hi)) in x[od..od + ad].iter_mut().zip(a).zip(clipped) {
                    *xj = disc_action(v, lo, hi);
                }
                input += ad;
            }
            for layer in hidden {
                let n = layer.output();
                layer.forward(&x[..input], &mut h[..n]);
                tanh_in_place(&mut h[..n]);
                std::mem::swap(&mut x, &mut h);
                input = n;
            }
            head.forward(&x[..input], std::slice::from_mut(logit));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use trgail_proto::{Header, ObsNormState};
    use crate::{tanh_f32, tensors_to_bytes};
    use candle_core::{Device, Tensor};

    /// A snapshot of obs 1, act 1, hidden `hidden`, with the given tensors.
    fn snapshot(
        hidden: Vec<u32>,
        tensors: &[(&str, Vec<usize>, Vec<f32>)],
    ) -> DiscriminatorSnapshot {
        let tensors: Vec<(String, Tensor)> = tensors
            .iter()
            .map(|(name, shape, data)| {
                let t = Tensor::from_slice(data, shape.as_slice(), &Device::Cpu).unwrap();
                (name.to_string(), t)
            })
            .collect();
        DiscriminatorSnapshot {
            header: Header::new("r", "disc", 0),
            version: 7,
            obs_dim: 1,
            act_dim: 1,
            hidden,
            weights: tensors_to_bytes(&tensors).unwrap(),
            obs_norm: ObsNormState {
                count: 5.0,
                mean: vec![1.0],
                var: vec![4.0],
                clip: 10.0,
            },
            act_low: vec![-1.0],
            act_high: vec![1.0],
        }
    }

    /// 2 inputs → 1 hidden unit → logit: h = tanh(x_o + 2 x_a + 0.5), logit = 3h − 1.
    fn tiny() -> DiscriminatorSnapshot {
        snapshot(
            vec![1],
            &[
                ("disc.l0.weight", vec![1, 2], vec![1.0, 2.0]),
                ("disc.l0.bias", vec![1], vec![0.5]),
                ("disc.logit.weight", vec![1, 1], vec![3.0]),
                ("disc.logit.bias", vec![1], vec![-1.0]),
            ],
        )
    }

    #[test]
    fn schema_names_every_tensor() {
        assert_eq!(
            disc_tensors(30, &[64, 32]),
            vec![
                ("disc.l0.weight".to_string(), vec![64, 30]),
                ("disc.l0.bias".to_string(), vec![64]),
                ("disc.l1.weight".to_string(), vec![32, 64]),
                ("disc.l1.bias".to_string(), vec![32]),
                ("disc.logit.weight".to_string(), vec![1, 32]),
                ("disc.logit.bias".to_string(), vec![1]),
            ]
        );
        assert_eq!(disc_action(f32::NAN, -1.0, 1.0), 0.0);
        assert_eq!(disc_action(5.0, -1.0, 1.0), 1.0);
        assert_eq!(disc_action(0.25, -1.0, 1.0), 0.25);
        // Thrower's ±15 and an asymmetric range map onto [−1, 1].
        assert_eq!(disc_action(7.5, -15.0, 15.0), 0.5);
        assert_eq!(disc_action(f32::NEG_INFINITY, -15.0, 15.0), -1.0);
        assert_eq!(disc_action(1.0, -2.0, 1.0), 1.0);
        assert_eq!(disc_action(-0.5, -2.0, 1.0), 0.0);
        // Never a panic, even for an inverted or empty range.
        assert_eq!(disc_action(0.3, 1.0, -1.0), 0.0);
        assert_eq!(disc_action(0.3, 1.0, 1.0), 0.0);
    }

    #[test]
    fn computes_the_hand_worked_logits() {
        let s = DiscScorer::from_snapshot(&tiny()).unwrap();
        assert_eq!((s.version(), s.obs_dim(), s.act_dim()), (7, 1, 1));
        // Obs 3 normalizes to (3 − 1) / sqrt(4 + 1e-8) ≈ 1. Actions: 0.25 as is, 5 clipped to
        // 1, NaN → 0.
        let l = s.logits(&[3.0, 3.0, 3.0], &[0.25, 5.0, f32::NAN]).unwrap();
        let inv_std = (1.0 / (4.0f64 + 1e-8).sqrt()) as f32;
        let xo = 2.0 * inv_std;
        for (got, a) in l.iter().zip([0.25f32, 1.0, 0.0]) {
            let want = 3.0 * tanh_f32(xo + 2.0 * a + 0.5) - 1.0;
            assert!((got - want).abs() < 1e-6, "{got} vs {want}");
        }
        assert!(s.logits(&[], &[]).unwrap().is_empty());
    }

    #[test]
    fn a_discriminator_of_the_observation_alone_ignores_the_action() {
        // 1 input → 1 hidden unit → logit: h = tanh(2 x_o + 0.5), logit = 3h − 1.
        let s = DiscScorer::from_snapshot(&snapshot(
            vec![1],
            &[
                ("disc.l0.weight", vec![1, 1], vec![2.0]),
                ("disc.l0.bias", vec![1], vec![0.5]),
                ("disc.logit.weight", vec![1, 1], vec![3.0]),
                ("disc.logit.bias", vec![1], vec![-1.0]),
            ],
        ))
        .unwrap();
        assert!(!s.uses_action() && DiscScorer::from_snapshot(&tiny()).unwrap().uses_action());
        let l = s.logits(&[3.0, 3.0], &[0.25, f32::NAN]).unwrap();
        let xo = 2.0 * (1.0 / (4.0f64 + 1e-8).sqrt()) as f32;
        let want = 3.0 * tanh_f32(2.0 * xo + 0.5) - 1.0;
        assert!(l.iter().all(|got| (got - want).abs() < 1e-6), "{l:?} vs {want}");
        // The rows still have to be whole.
        assert!(matches!(s.logits(&[3.0, 3.0], &[0.25]), Err(NetError::Length { what: "act", .. })));
    }

    #[test]
    fn bad_lengths_are_errors() {
        let s = DiscScorer::from_snapshot(&tiny()).unwrap();
        assert!(matches!(
            s.logits(&[1.0, 2.0], &[0.0]),
            Err(NetError::Length {
                what: "act",
                got: 1,
                expected: 2
            })
        ));
        let wide = DiscScorer::from_snapshot(&snapshot(
            vec![],
            &[
                ("disc.logit.weight", vec![1, 2], vec![1.0, 1.0]),
                ("disc.logit.bias", vec![1], vec![0.0]),
            ],
        ))
        .unwrap();
        // No hidden layer: a linear discriminator is allowed.
        assert_eq!(wide.logits(&[1.0], &[0.5]).unwrap().len(), 1);
        let mut two = tiny();
        two.obs_dim = 2;
        two.obs_norm = ObsNormState::new(2, 10.0);
        two.weights = snapshot(
            vec![1],
            &[
                ("disc.l0.weight", vec![1, 3], vec![1.0; 3]),
                ("disc.l0.bias", vec![1], vec![0.0]),
                ("disc.logit.weight", vec![1, 1], vec![1.0]),
                ("disc.logit.bias", vec![1], vec![0.0]),
            ],
        )
        .weights;
        let s2 = DiscScorer::from_snapshot(&two).unwrap();
        assert!(matches!(
            s2.logits(&[1.0, 2.0, 3.0], &[0.0]),
            Err(NetError::Length {
                what: "obs",
                got: 3,
                expected: 2
            })
        ));
    }

    #[test]
    fn mismatched_snapshots_are_refused() {
        // A weight of the wrong shape.
        let bad_shape = snapshot(
            vec![1],
            &[
                ("disc.l0.weight", vec![1, 3], vec![1.0, 2.0, 3.0]),
                ("disc.l0.bias", vec![1], vec![0.5]),
                ("disc.logit.weight", vec![1, 1], vec![3.0]),
                ("disc.logit.bias", vec![1], vec![-1.0]),
            ],
        );
        assert!(matches!(
            DiscScorer::from_snapshot(&bad_shape),
            Err(NetError::Shape { name, .. }) if name == "disc.l0.weight"
        ));
        // A misnamed tensor.
        let bad_name = snapshot(
            vec![1],
            &[
                ("disc.l0.weight", vec![1, 2], vec![1.0, 2.0]),
                ("disc.l0.bias", vec![1], vec![0.5]),
                ("disc.head.weight", vec![1, 1], vec![3.0]),
                ("disc.logit.bias", vec![1], vec![-1.0]),
            ],
        );
        assert!(matches!(
            DiscScorer::from_snapshot(&bad_name),
            Err(NetError::MissingTensor { name }) if name == "disc.logit.weight"
        ));
        // `hidden` that does not match the weights.
        let mut wider = tiny();
        wider.hidden = vec![2];
        assert!(matches!(
            DiscScorer::from_snapshot(&wider),
            Err(NetError::Shape { name, .. }) if name == "disc.l0.weight"
        ));
        let mut deeper = tiny();
        deeper.hidden = vec![1, 1];
        assert!(matches!(
            DiscScorer::from_snapshot(&deeper),
            Err(NetError::MissingTensor { name }) if name == "disc.l1.weight"
        ));
        let mut shallower = tiny();
        shallower.hidden = vec![];
        assert!(DiscScorer::from_snapshot(&shallower).is_err());
        // An invalid snapshot: inverted action range, wrong normalizer length, no weights.
        let mut inverted = tiny();
        inverted.act_low = vec![2.0];
        assert!(matches!(
            DiscScorer::from_snapshot(&inverted),
            Err(NetError::DiscSnapshot(_))
        ));
        let mut norm = tiny();
        norm.obs_norm = ObsNormState::new(3, 10.0);
        assert!(matches!(
            DiscScorer::from_snapshot(&norm),
            Err(NetError::DiscSnapshot(_))
        ));
        let mut garbage = tiny();
        garbage.weights = vec![1, 2, 3];
        assert!(matches!(
            DiscScorer::from_snapshot(&garbage),
            Err(NetError::Safetensors(_))
        ));
    }
}
