//! The trgail learner: PPO on rollout fragments with the composed TRGAIL reward, behaviour
//! cloning, policy snapshots, checkpoints.
//!
//! # Data flow
//!
//! ```text
//! RolloutFragment × k (from actors, at most max_policy_lag old) ──┐
//! DiscriminatorSnapshot (latest, from the discriminator) ─────────┤
//!        ▼  RewardComposer::rewards (reward_composer.rs)
//!  r = w_task·r_task + w_il(t)·clip(ψ(logit D(s, a)))   (ψ, schedules: reward.rs)
//!        ▼  Ppo::update (ppo.rs)
//!  ObsNormalizer.update(obs) ─► RewardScaler.scale (per sender stream)
//!        ─► V(s), V(s') with the value net ─► gae() per fragment ─► one flat batch
//!        ─► epochs × minibatches: forward ─► ppo_loss_direct() ─► backward ─► Adam (global-norm clip)
//!        ▼
//!  Ppo::snapshot ─► PolicySnapshot { version, spec, weights, obs_norm } ─► actors
//!  Ppo::save_checkpoint / load_checkpoint ─► <dir>/{policy,value,optimizer}.safetensors, meta.json
//!
//! Demonstrations (bc, bc+ppo) ─► Bc::train (bc.rs): maximum likelihood into the same policy
//! ```
//!
//! - The math is in small pure modules with hand-computed tests: [`gae()`], [`ppo_loss`],
//!   [`RewardScaler`], [`compose`] and [`Psi`]; the networks, the observation normalizer and
//!   Adam are shared with the actors and the discriminator through [`trgail_nets`].
//! - [`RewardComposer`]: the batch's rewards from the latest discriminator snapshot
//!   ([`RewardConfig`], built from the run config's [`RewardSettings`] and the algorithm's
//!   weights), both parts' statistics and the task success rate of the adaptive schedule.
//! - [`Bc`]: behaviour cloning of demonstrations into a [`Ppo`]'s policy ([`BcConfig`]).
//! - [`LearnerService`] is the loop around [`Ppo`]: it takes fragments from a
//!   [`LearnerIo`], enforces the policy lag, waits for the first discriminator snapshot,
//!   runs the BC rounds ([`BcPlan`]), updates, publishes and reports ([`UpdateReport`]).
//! - Settings: [`PpoConfig`] (`[ppo]`), [`BcConfig`] (`[bc]`), [`RewardSettings`]
//!   (`[imitation]`), each a serde struct with its defaults in one `Default`.
//! - [`LearnerError`]: every failure, matchable; nothing here panics on input.
//!
//! Threads: candle's CPU ops use a rayon pool, and for these small MLPs one thread is faster:
//! a default update of 16,384 samples measured ~45–50k samples/s with `RAYON_NUM_THREADS=1`
//! against ~25k with 2 (2-core machine; `examples/bench_update.rs`).

mod batch;
mod bc;
mod checkpoint;
mod clock;
mod config;
mod error;
mod gae;
mod host_nets;
mod loss;
mod ppo;
mod reward;
mod reward_composer;
mod reward_scale;
mod service;

pub use batch::{explained_variance, minibatch_ranges};
pub use bc::{Bc, BcConfig, BcMetrics};
pub use clock::{process_cpu_s, thread_cpu_s};
pub use checkpoint::{CHECKPOINT_FORMAT, META_FILE, OPTIMIZER_FILE, POLICY_FILE, VALUE_FILE};
pub use config::PpoConfig;
pub use error::LearnerError;
pub use gae::{gae, Advantages, Block};
pub use reward_composer::{
    RewardComposer, RewardConfig, RewardSettings, RewardStats, SUCCESS_WINDOW,
};
pub use loss::{normalize_advantages, ppo_loss, ppo_loss_direct, LossCoefs, LossGrads, LossInputs, LossParts, LossSlices};
pub use host_nets::{HostNets, Targets};
pub use ppo::{Ppo, UpdateMetrics, UpdateTimes};
pub use reward::{compose, softplus, IlSchedule, Psi, RewardKind, RewardParts};
pub use reward_scale::RewardScaler;
pub use service::{
    BcPlan, Incoming, LagStats, LearnerIo, LearnerProfile, LearnerService, ServiceConfig, ServiceSummary,
    UpdateReport,
};
