//! [`LearnerError`]: every way the learner can refuse input or fail, matchable.

use thiserror::Error;
use trgail_nets::{CheckpointError, NetError};
use trgail_proto::{SendError, ValidationError};

/// A learner call failed. Nothing is half-applied: an update that fails leaves the networks,
/// optimizer and normalizers as they were, except where a variant says otherwise.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum LearnerError {
    /// A configuration value is out of range.
    #[error("invalid config: {field} {reason}")]
    Config {
        /// The [`PpoConfig`](crate::PpoConfig) field.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// A network or weights operation failed.
    #[error(transparent)]
    Net(#[from] NetError),
    /// A tensor operation failed; `context` says doing what.
    #[error("{context}: {source}")]
    Candle {
        /// What was being done.
        context: &'static str,
        /// candle's error (boxed: it is large, and errors travel by value).
        #[source]
        source: Box<candle_core::Error>,
    },
    /// An array passed to a learner function has the wrong length.
    #[error("{what} has {got} elements, expected {expected}")]
    Length {
        /// Which array.
        what: &'static str,
        /// Its length.
        got: usize,
        /// The length needed.
        expected: usize,
    },
    /// Rollout fragment `index` of an update does not fit the learner (dimensions, shape).
    #[error("fragment {index}: {reason}")]
    Fragment {
        /// Position in the `fragments` slice.
        index: usize,
        /// What does not fit.
        reason: String,
    },
    /// Rollout fragment `index` failed validation.
    #[error("fragment {index}: {source}")]
    InvalidFragment {
        /// Position in the `fragments` slice.
        index: usize,
        /// The validation failure.
        #[source]
        source: ValidationError,
    },
    /// The training losses became NaN or infinite (the update was abandoned midway: the
    /// networks may hold the last finite step's values).
    #[error("{what} is not finite in epoch {epoch}, minibatch {minibatch}")]
    NonFinite {
        /// Which quantity.
        what: &'static str,
        /// Epoch index.
        epoch: usize,
        /// Minibatch index.
        minibatch: usize,
    },
    /// A checkpoint file could not be read or written, or is corrupt (the error names it).
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    /// The reward needs a discriminator snapshot and none has arrived (is the discriminator
    /// service running, with the expert stream?).
    #[error("the imitation reward needs a discriminator snapshot and none has arrived: is the discriminator (and the expert stream) running?")]
    NoDiscriminator,
    /// A discriminator snapshot did not load, or could not score a fragment.
    #[error("discriminator: {0}")]
    Discriminator(#[source] NetError),
    /// A discriminator snapshot is for other dimensions than the policy's.
    #[error("discriminator for obs {disc_obs} act {disc_act}, the policy has obs {obs} act {act}")]
    DiscriminatorDims {
        /// The snapshot's observation width.
        disc_obs: u32,
        /// The snapshot's action width.
        disc_act: u32,
        /// The policy's observation width.
        obs: u32,
        /// The policy's action width.
        act: u32,
    },
    /// The transport refused to carry a message (from a [`LearnerIo`](crate::LearnerIo)).
    #[error("transport: {0}")]
    Transport(#[from] SendError),
    /// Behaviour-cloning demonstrations are unusable: empty, shaped unlike the learner's
    /// observation and action widths, or holding NaN or infinite values.
    #[error("demonstrations: {reason}")]
    Demos {
        /// What is wrong with them.
        reason: String,
    },
    /// A [`Bc`](crate::Bc) was asked to train a learner other than the one it was built for.
    #[error("behaviour cloning: {reason}")]
    Bc {
        /// What does not match.
        reason: String,
    },
}

impl LearnerError {
    /// A closure wrapping a candle error with `context`, for `map_err`.
    pub(crate) fn candle(context: &'static str) -> impl FnOnce(candle_core::Error) -> Self {
        move |source| Self::Candle { context, source: Box::new(source) }
    }
}
