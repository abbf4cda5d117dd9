//! Process wiring of the training roles. [`RunContext`] is the one place every role is built
//! from (run config, task model, run directory, timeouts) plus its zenoh arguments; every
//! role has the same shape: `start` opens its session and declares its subscriptions, then
//! [`Role::run`] works until a stop flag is set (or its own end), and [`spawn`] /
//! [`Running::join`] run it on a thread of its own. `trgail train` is "start all, run, join"
//! ([`embedded`]); the standalone role commands start one role and run it.
//!
//! - [`learner`]: PPO over zenoh and the run's files (config.toml, checkpoints/, metrics.csv,
//!   summary.json, curve.svg), with [`monitor`] (metrics, progress bar) and [`plot`];
//! - [`discriminator`], [`expert_stream`], [`actor`], [`recorder`]: the other roles;
//! - [`evaluate`]: deterministic evaluation of a snapshot; [`select`]: which of the training-best
//!   and final policies a run reports as its best, chosen on episodes of its own; [`cpu`], [`counters`]: the roles' CPU seconds,
//!   instructions, cycles and context switches.

pub mod actor;
mod context;
pub mod counters;
pub mod cpu;
pub mod discriminator;
pub mod embedded;
pub mod evaluate;
pub mod expert_stream;
pub mod learner;
mod metrics_csv;
pub mod monitor;
pub mod plot;
pub mod recorder;
mod role;
pub mod select;
mod start;
mod watch;

pub use context::{RunContext, Timeouts};
pub use role::{join_all, spawn, Role, Running};
pub use watch::{RunEnd, LEARNER_SEEN};

/// Default of `--idle-timeout`: a role with no input for this many seconds stops.
pub const IDLE_TIMEOUT_S: f64 = 120.0;
/// Default of `--learner-timeout`: a role stops once the learner it saw has been gone this
/// many seconds.
pub const LEARNER_TIMEOUT_S: f64 = 10.0;
