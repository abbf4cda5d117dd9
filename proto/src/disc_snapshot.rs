//! [`DiscriminatorSnapshot`]: a versioned discriminator as the discriminator
//! service publishes it for the learner's reward.

use serde::{Deserialize, Serialize};

use crate::error::ValidationError;
use crate::header::Header;
use crate::message::{kind, Message};
use crate::obs_norm::ObsNormState;
use crate::validate::{check_dim, check_finite, check_len};
use crate::{MAX_ACT_DIM, MAX_OBS_DIM};

/// One version of D(s, a): weights, the observation normalizer its inputs go
/// through, and the control range that actions are clipped to and scaled by (onto [−1, 1]) before use.
///
/// Key: `trgail/<run>/disc` ([`Keys::disc`](crate::Keys::disc)); kind
/// [`kind::DISCRIMINATOR_SNAPSHOT`]; protocol version 1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DiscriminatorSnapshot {
    /// Sender, run, sequence number, time.
    pub header: Header,
    /// Discriminator version (training steps so far).
    pub version: u64,
    /// Observation width.
    pub obs_dim: u32,
    /// Action width.
    pub act_dim: u32,
    /// Hidden layer widths of the MLP.
    pub hidden: Vec<u32>,
    /// safetensors bytes of the network (`disc.l0.weight`, …, `disc.logit.bias`).
    pub weights: Vec<u8>,
    /// The observation normalizer D's inputs go through.
    pub obs_norm: ObsNormState,
    /// act_low: \[act_dim\] f32, lower control limit (maps to −1).
    pub act_low: Vec<f32>,
    /// act_high: \[act_dim\] f32, upper control limit (maps to 1; ≥ act_low).
    pub act_high: Vec<f32>,
}

impl Message for DiscriminatorSnapshot {
    const KIND: u8 = kind::DISCRIMINATOR_SNAPSHOT;
    const NAME: &'static str = "DiscriminatorSnapshot";

    fn header(&self) -> &Header {
        &self.header
    }

    fn validate(&self) -> Result<(), ValidationError> {
        self.header.validate()?;
        check_dim("obs_dim", self.obs_dim, 1, MAX_OBS_DIM)?;
        check_dim("act_dim", self.act_dim, 1, MAX_ACT_DIM)?;
        if self.hidden.len() > 8 {
            return Err(ValidationError::Dim { field: "hidden", value: self.hidden.len() as u32, min: 0, max: 8 });
        }
        for &h in &self.hidden {
            check_dim("hidden", h, 1, 4096)?;
        }
        if self.weights.is_empty() {
            return Err(ValidationError::Empty { field: "weights" });
        }
        self.obs_norm.validate(self.obs_dim)?;
        check_len("act_low", self.act_low.len(), self.act_dim as u64)?;
        check_len("act_high", self.act_high.len(), self.act_dim as u64)?;
        check_finite("act_low", &self.act_low)?;
        check_finite("act_high", &self.act_high)?;
        if let Some(i) = (0..self.act_low.len()).find(|&i| self.act_high[i] < self.act_low[i]) {
            return Err(ValidationError::Range {
                field: "act_high",
                index: i,
                value: self.act_high[i] as f64,
                expected: ">= act_low",
            });
        }
        Ok(())
    }

    fn size_hint(&self) -> usize {
        self.weights.len() + 16 * self.obs_norm.mean.len() + 8 * self.act_low.len() + 256
    }
}

#[cfg(any(test, feature = "testing"))]
impl DiscriminatorSnapshot {
    /// A valid snapshot with random contents (the weights bytes are opaque here).
    pub fn random<R: rand::Rng + ?Sized>(rng: &mut R) -> Self {
        let obs_dim = rng.random_range(1..=23u32);
        let act_dim = rng.random_range(1..=7u32);
        let d = obs_dim as usize;
        let low: Vec<f32> = (0..act_dim).map(|_| rng.random_range(-3.0..0.0)).collect();
        let high: Vec<f32> = low.iter().map(|l| l + rng.random_range(0.0..6.0)).collect();
        Self {
            header: Header::random(rng),
            version: rng.random_range(0..1_000_000),
            obs_dim,
            act_dim,
            hidden: (0..rng.random_range(0..=2)).map(|_| rng.random_range(1..=64)).collect(),
            weights: (0..rng.random_range(1..200)).map(|_| rng.random()).collect(),
            obs_norm: ObsNormState {
                count: rng.random_range(1e-4..1e6),
                mean: (0..d).map(|_| rng.random_range(-5.0..5.0)).collect(),
                var: (0..d).map(|_| rng.random_range(0.0..10.0)).collect(),
                clip: rng.random_range(1.0..20.0),
            },
            act_low: low,
            act_high: high,
        }
    }
}
