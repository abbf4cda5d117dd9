//! The trgail learner: PPO on rollout fragments, policy snapshots, checkpoints.
//!
//! # Data flow
//!
//! ```text
//! RolloutFragment × k ─┐   (obs, unclipped action, behaviour logp, rewards, done flags,
//! composed rewards × k ┘    final observations; from actors, at most max_policy_lag old)
//!        │
//!        ▼  Ppo::update
//!  ObsNormalizer.update(obs) ─► RewardScaler.scale (per sender stream)
//!        ─► V(s), V(s') with the value net ─► gae() per fragment ─► one flat batch
//!        ─► epochs × minibatches: ppo_loss() ─► backward ─► Adam (global-norm clip)
//!        ▼
//!  Ppo::snapshot ─► PolicySnapshot { version, spec, weights, obs_norm } ─► actors
//!  Ppo::save_checkpoint / load_checkpoint ─► <dir>/{policy,value,optimizer}.safetensors, meta.json
//! ```
//!
//! The math is in small pure modules with hand-computed tests: [`gae()`], [`ppo_loss`],
//! [`RewardScaler`], [`Adam`]; the networks and the observation normalizer are shared with the
//! actors through [`trgail_nets`]. [`LearnerService`] is the loop around [`Ppo`]: it
//! takes fragments from a [`LearnerIo`], enforces the policy lag, updates and publishes.
//!
//! Threads: candle's CPU ops use a rayon pool, and for these small MLPs one thread is faster:
//! a default update of 16,384 samples measured ~45–50k samples/s with `RAYON_NUM_THREADS=1`
//! against ~25k with 2 (2-core machine; `examples/bench_update.rs`).

mod batch;
mod bc;
mod checkpoint;
mod config;
mod error;
mod gae;
mod loss;
mod ppo;
mod reward;
mod reward_composer;
mod reward_scale;
mod service;

pub use batch::{explained_variance, minibatch_ranges};
pub use bc::{Bc, BcConfig, BcMetrics};
pub use checkpoint::{CHECKPOINT_FORMAT, META_FILE, OPTIMIZER_FILE, POLICY_FILE, VALUE_FILE};
pub use config::PpoConfig;
pub use error::LearnerError;
pub use gae::{gae, Advantages, Block};
pub use reward_composer::{
    RewardComposer, RewardConfig, RewardSettings, RewardStats, SUCCESS_WINDOW,
};
pub use loss::{normalize_advantages, ppo_loss, LossCoefs, LossInputs, LossParts};
pub use ppo::{Ppo, UpdateMetrics};
pub use reward::{compose, softplus, IlSchedule, Psi, RewardKind, RewardParts};
pub use reward_scale::RewardScaler;
pub use service::{
    BcPlan, Incoming, LagStats, LearnerIo, LearnerService, ServiceConfig, ServiceSummary,
    UpdateReport,
};
