//! [`ObsNormState`]: the running observation normalizer's state as plain data. It travels in
//! every [`PolicySnapshot`](crate::PolicySnapshot) and
//! [`DiscriminatorSnapshot`](crate::DiscriminatorSnapshot); the normalizer that applies it
//! (`ObsNormalizer`) lives in the `trgail-nets` crate, so the learner and the actors normalize
//! with the same numbers.

use serde::{Deserialize, Serialize};

use crate::error::ValidationError;

/// Pseudo-count of a fresh normalizer (mean 0, variance 1), as in the well-known wrapper.
pub const INITIAL_COUNT: f64 = 1e-4;

/// The state of an observation normalizer (`trgail_nets::ObsNormalizer`): plain data, serialized in snapshots and checkpoints.
///
/// Valid when `mean` and `var` have `obs_dim` entries, all finite, `var >= 0`, `count > 0`
/// and finite, and `clip > 0` and finite.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObsNormState {
    /// Number of observations merged so far, plus [`INITIAL_COUNT`].
    pub count: f64,
    /// mean: \[obs_dim\] f64, the running mean.
    pub mean: Vec<f64>,
    /// var: \[obs_dim\] f64, the running (population) variance.
    pub var: Vec<f64>,
    /// Normalized observations are clipped to `[-clip, clip]`.
    pub clip: f32,
}

impl ObsNormState {
    /// A fresh state: count [`INITIAL_COUNT`], mean 0, variance 1.
    pub fn new(obs_dim: usize, clip: f32) -> Self {
        Self {
            count: INITIAL_COUNT,
            mean: vec![0.0; obs_dim],
            var: vec![1.0; obs_dim],
            clip,
        }
    }

    /// Checks lengths against `obs_dim` and the invariants above. Fields are named
    /// `obs_norm.*` in errors.
    pub fn validate(&self, obs_dim: u32) -> Result<(), ValidationError> {
        for (field, values) in [("obs_norm.mean", &self.mean), ("obs_norm.var", &self.var)] {
            if values.len() as u64 != u64::from(obs_dim) {
                return Err(ValidationError::Length {
                    field,
                    got: values.len() as u64,
                    expected: u64::from(obs_dim),
                });
            }
            if let Some((index, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(ValidationError::NonFinite {
                    field,
                    index,
                    value: value as f32,
                });
            }
        }
        if let Some((index, &value)) = self.var.iter().enumerate().find(|(_, v)| **v < 0.0) {
            return Err(ValidationError::Range {
                field: "obs_norm.var",
                index,
                value,
                expected: ">= 0",
            });
        }
        if !(self.count.is_finite() && self.count > 0.0) {
            return Err(ValidationError::Range {
                field: "obs_norm.count",
                index: 0,
                value: self.count,
                expected: "finite and > 0",
            });
        }
        if !(self.clip.is_finite() && self.clip > 0.0) {
            return Err(ValidationError::Range {
                field: "obs_norm.clip",
                index: 0,
                value: f64::from(self.clip),
                expected: "finite and > 0",
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invalid_states_are_named() {
        let good = ObsNormState::new(3, 10.0);
        assert_eq!(good.validate(3), Ok(()));
        assert!(matches!(
            good.validate(4),
            Err(ValidationError::Length {
                field: "obs_norm.mean",
                ..
            })
        ));
        let mut s = good.clone();
        s.var[1] = -1.0;
        assert!(matches!(
            s.validate(3),
            Err(ValidationError::Range {
                field: "obs_norm.var",
                index: 1,
                ..
            })
        ));
        let mut s = good.clone();
        s.mean[2] = f64::NAN;
        assert!(matches!(
            s.validate(3),
            Err(ValidationError::NonFinite {
                field: "obs_norm.mean",
                index: 2,
                ..
            })
        ));
        let mut s = good.clone();
        s.count = 0.0;
        assert!(matches!(
            s.validate(3),
            Err(ValidationError::Range {
                field: "obs_norm.count",
                ..
            })
        ));
        let mut s = good;
        s.clip = f32::INFINITY;
        assert!(matches!(
            s.validate(3),
            Err(ValidationError::Range {
                field: "obs_norm.clip",
                ..
            })
        ));
    }
}
