//! [`DiscError`]: why a discriminator call failed.

use thiserror::Error;
use trgail_nets::{CheckpointError, NetError};
use trgail_proto::SendError;

/// A discriminator call was refused or a tensor op failed. Nothing is half-applied: a refused
/// call leaves the discriminator as it was, except where a variant says otherwise.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum DiscError {
    /// A candle tensor op failed (boxed: candle's error is large, and errors travel by value).
    #[error("tensor op failed: {0}")]
    Candle(#[source] Box<candle_core::Error>),
    /// Initialisation, the optimizer or weight handling in `trgail-nets` failed (a
    /// non-finite gradient norm is [`NetError::NonFiniteGradNorm`]: the step was refused, only
    /// the batch sampler's state advanced).
    #[error(transparent)]
    Net(#[from] NetError),
    /// The configuration is unusable.
    #[error("invalid discriminator config: {0}")]
    Config(String),
    /// `obs` and `act` slices do not hold the same whole number of rows.
    #[error("obs has {obs_len} values and act {act_len}; expected n·{obs_dim} and n·{act_dim}")]
    Shape {
        /// Length of the obs slice.
        obs_len: usize,
        /// Length of the act slice.
        act_len: usize,
        /// Observation width.
        obs_dim: usize,
        /// Action width.
        act_dim: usize,
    },
    /// An observation is NaN or infinite (it would poison the normalizer); nothing was added.
    #[error("obs holds the non-finite value {value} at flat index {index}")]
    NonFinite {
        /// Flat index of the first bad value.
        index: usize,
        /// The value.
        value: f32,
    },
    /// A training step needs both expert and agent data.
    #[error("no {0} transitions yet")]
    Empty(&'static str),
    /// A checkpoint file could not be read or written, or is corrupt (another format, an
    /// invalid config, normalizer or rng state, the wrong tensors); the error names the file.
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    /// The transport refused to carry a message (from a [`DiscIo`](crate::DiscIo)).
    #[error("transport: {0}")]
    Transport(#[from] SendError),
}

impl From<candle_core::Error> for DiscError {
    fn from(e: candle_core::Error) -> Self {
        DiscError::Candle(Box::new(e))
    }
}
