//! [`PolicySnapshot`]: a versioned policy as the learner publishes it.

use serde::{Deserialize, Serialize};

use crate::error::ValidationError;
use crate::header::Header;
use crate::message::{kind, Message};
use crate::obs_norm::ObsNormState;
use crate::spec::NetSpec;

/// One version of the policy: architecture, weights and observation-normalizer state.
///
/// Key: `trgail/<run>/policy` ([`Keys::policy`](crate::Keys::policy)); kind
/// [`kind::POLICY_SNAPSHOT`]; protocol version 1.
///
/// The wire type holds plain data; `trgail_nets::InferencePolicy::from_snapshot`
/// turns it into a network, checking every tensor against `spec`. [`Message::validate`] checks
/// the header, the spec's bounds, that `weights` is not empty and that `obs_norm` fits
/// `spec.obs_dim` (finite mean and variance, variance >= 0, count > 0, clip > 0).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolicySnapshot {
    /// Sender, run, sequence number, time.
    pub header: Header,
    /// Policy version: 0 for the initial policy, +1 per PPO update. Fragments record it.
    pub version: u64,
    /// The architecture `weights` belong to.
    pub spec: NetSpec,
    /// safetensors bytes of the policy's tensors (`policy.l0.weight`, …, `policy.log_std`; see
    /// [`NetSpec::policy_tensors`]).
    pub weights: Vec<u8>,
    /// The observation normalizer the policy expects its inputs through.
    pub obs_norm: ObsNormState,
    /// Environment steps the learner had consumed when it made this version.
    pub env_steps: u64,
}

impl Message for PolicySnapshot {
    const KIND: u8 = kind::POLICY_SNAPSHOT;
    const NAME: &'static str = "PolicySnapshot";

    fn header(&self) -> &Header {
        &self.header
    }

    fn validate(&self) -> Result<(), ValidationError> {
        self.header.validate()?;
        self.spec.validate()?;
        if self.weights.is_empty() {
            return Err(ValidationError::Empty { field: "weights" });
        }
        self.obs_norm.validate(self.spec.obs_dim)
    }

    fn size_hint(&self) -> usize {
        let norm = 16 * self.obs_norm.mean.len();
        self.weights
            .len()
            .saturating_add(norm)
            .saturating_add(5 * self.spec.hidden.len())
            .saturating_add(256)
    }
}

#[cfg(any(test, feature = "testing"))]
impl PolicySnapshot {
    /// A valid snapshot of a small random architecture (obs_dim 1..=23, act_dim 1..=7, 0..=2
    /// hidden layers of width 1..=8) with a random normalizer state. The weights are opaque
    /// random bytes (this crate has no networks): `trgail_nets::random_policy_snapshot` gives
    /// loadable ones.
    pub fn random<R: rand::Rng + ?Sized>(rng: &mut R) -> Self {
        let layers = rng.random_range(0..=2);
        let spec = NetSpec {
            obs_dim: rng.random_range(1..=23),
            act_dim: rng.random_range(1..=7),
            hidden: (0..layers).map(|_| rng.random_range(1..=8)).collect(),
            activation: crate::spec::Activation::Tanh,
        };
        let weights = (0..rng.random_range(1..200)).map(|_| rng.random()).collect();
        let d = spec.obs_dim as usize;
        let obs_norm = ObsNormState {
            count: rng.random_range(1e-4..1e6),
            mean: (0..d).map(|_| rng.random_range(-5.0..5.0)).collect(),
            var: (0..d).map(|_| rng.random_range(0.0..10.0)).collect(),
            clip: rng.random_range(1.0..20.0),
        };
        Self {
            header: Header::random(rng),
            version: rng.random_range(0..1_000_000),
            spec,
            weights,
            obs_norm,
            env_steps: rng.random(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn random_snapshots_are_valid() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(3);
        for _ in 0..20 {
            assert_eq!(PolicySnapshot::random(&mut rng).validate(), Ok(()));
        }
    }

    #[test]
    fn invariants_are_checked() {
        let good = PolicySnapshot::random(&mut rand::rngs::StdRng::seed_from_u64(4));
        let mut s = good.clone();
        s.weights.clear();
        assert_eq!(
            s.validate(),
            Err(ValidationError::Empty { field: "weights" })
        );
        let mut s = good.clone();
        s.obs_norm.mean.push(0.0);
        assert!(matches!(
            s.validate(),
            Err(ValidationError::Length {
                field: "obs_norm.mean",
                ..
            })
        ));
        let mut s = good.clone();
        s.obs_norm.var[0] = f64::INFINITY;
        assert!(matches!(
            s.validate(),
            Err(ValidationError::NonFinite {
                field: "obs_norm.var",
                ..
            })
        ));
        let mut s = good.clone();
        s.spec.act_dim = 0;
        assert!(matches!(
            s.validate(),
            Err(ValidationError::Dim {
                field: "spec.act_dim",
                ..
            })
        ));
        let mut s = good;
        s.header.protocol += 1;
        assert!(matches!(
            s.validate(),
            Err(ValidationError::Protocol { .. })
        ));
    }
}
