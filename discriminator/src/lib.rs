//! The GAIL discriminator of trgail: `D(s, a) = σ(f(norm(s), scale(a)))`, trained to tell expert
//! transitions (label 1) from recent agent transitions (label 0).
//!
//! # Data flow
//!
//! ```text
//! ExpertBatch ──(task, dims, dedup)──► add_expert ─┐  (obs also merged into the normalizer)
//! RolloutFragment ──(dims)──► add_agent ───────────┤  (its logp: the agent's σ, for expert_noise)
//!        └─ episodes that achieved the task ─► add_success ─┤  (success_share of the expert half,
//!                                                  │   × goal coverage with success_cells)
//!                                                  ▼
//!        train_step: balanced batch ─► BCE (− entropy bonus + grad penalty) ─► Adam (clip)
//!                                                  ▼
//!        snapshot ─► DiscriminatorSnapshot ─► learner: DiscScorer::from_snapshot ─► logits
//!        save_checkpoint / load_checkpoint ─► <dir>/{disc,optimizer}.safetensors, meta.json
//! ```
//!
//! - [`DiscriminatorNet`]: the MLP (tanh hidden layers, one logit), under `vb.pp("disc")`;
//!   the observation columns of `ignore_obs` enter it as 0, on first-layer weights held at 0;
//!   its tensor schema is nets' [`disc_tensors`](trgail_nets::disc_tensors).
//! - [`Discriminator`]: net + observation normalizer + Adam (nets'
//!   [`Adam`](trgail_nets::Adam): host-side moments, global gradient-norm clipping) +
//!   expert set + agent ring buffer; [`Discriminator::train_step`] does one balanced BCE step
//!   and returns [`Metrics`]; [`Discriminator::snapshot`] gives the wire message.
//! - Checkpoints ([`Discriminator::save_checkpoint`], [`Discriminator::load_checkpoint`]):
//!   weights, Adam state, normalizer, version, config and the exact batch-sampler rng
//!   position, so training resumes bit for bit given the same data. The data itself is not
//!   saved: the expert stream re-sends the demonstrations and the agent replay restarts empty.
//! - [`DiscService`]: the transport-agnostic loop ([`DiscIo`]) that feeds fragments and expert
//!   batches in, trains on a schedule, publishes snapshots and reports
//!   [`DiscMetrics`](trgail_proto::DiscMetrics).
//! - [`DiscSettings`]: every hyper-parameter and the training schedule (a run config's
//!   `[disc]`), inside [`DiscConfig`] with the task's dimensions and the seed.
//!   [`DiscError`]: every failure (never a panic).
//!
//! The crate knows nothing about PPO: the learner scores transitions with nets'
//! [`DiscScorer`](trgail_nets::DiscScorer) (the same function as
//! [`Discriminator::logits`], in plain Rust) and turns logits into the imitation reward
//! (`log D = −softplus(−logit)`) itself.

mod agent_noise;
mod buffer;
mod checkpoint;
mod config;
mod coverage;
mod error;
mod host_step;
mod net;
mod service;
mod settings;
mod successes;
mod trainer;

pub use agent_noise::{AgentNoise, NOISE_WINDOW_ROWS};
pub use buffer::Transitions;
pub use checkpoint::{
    CHECKPOINT_FORMAT, CHECKPOINT_META, CHECKPOINT_OPTIMIZER, CHECKPOINT_WEIGHTS,
};
pub use coverage::{GoalCoverage, MAX_GOAL_CELLS};
pub use error::DiscError;
pub use net::DiscriminatorNet;
pub use service::{
    DiscIncoming, DiscIo, DiscService, DiscServiceConfig, DiscSummary, LrSchedule, RunPace,
    MAX_BACKLOG_FRAGMENTS,
};
pub use settings::{DiscInputs, DiscSettings};
pub use successes::{SuccessEpisode, SuccessEpisodes, MAX_EPISODE_ROWS, MAX_OPEN_ROWS};
pub use config::DiscConfig;
pub use trainer::{Discriminator, Metrics, DISC_ADAM_EPS};
