//! The GAIL discriminator of trgail: `D(s, a) = σ(f(norm(s), clip(a)))`, trained to tell expert
//! transitions (label 1) from recent agent transitions (label 0).
//!
//! - [`DiscriminatorNet`]: the MLP (tanh hidden layers, one logit), under `vb.pp("disc")`.
//! - [`Discriminator`]: net + observation normalizer + AdamW + expert set + agent ring buffer;
//!   [`Discriminator::train_step`] does one balanced BCE step and returns [`Metrics`].
//! - [`DiscConfig`]: hyper-parameters. [`DiscError`]: every failure (never a panic).
//!
//! The crate knows nothing about PPO: the learner turns [`Discriminator::logits`] into the
//! imitation reward (`log D = −softplus(−logit)`) itself.

mod buffer;
mod error;
mod net;
mod trainer;

pub use buffer::Transitions;
pub use error::DiscError;
pub use net::{DiscriminatorNet, DISC_HEAD, DISC_PREFIX};
pub use trainer::{DiscConfig, Discriminator, Metrics};
