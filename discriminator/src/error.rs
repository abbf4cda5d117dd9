//! [`DiscError`]: why a discriminator call failed.

use thiserror::Error;

/// A discriminator call was refused or a tensor op failed.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum DiscError {
    /// A candle tensor op failed.
    #[error("tensor op failed: {0}")]
    Candle(#[from] candle_core::Error),
    /// Initialisation or weight handling in proto's `nets` failed.
    #[error(transparent)]
    Net(#[from] trgail_proto::nets::NetError),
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
    /// A training step needs both expert and agent data.
    #[error("no {0} transitions yet")]
    Empty(&'static str),
}
