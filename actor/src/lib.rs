//! trgail actor: the simulation side of the system.
//!
//! Data flow: [`mujoco`] wraps Debian's libmujoco 2.2.2 (a C shim, see its
//! docs) into an immutable [`mujoco::Model`] and per-environment
//! [`mujoco::Data`]. [`tasks`] binds a model to Pusher, Striker or Thrower by
//! element names (observation, rewards, reset). [`ArmEnv`] runs one seeded
//! episode loop; [`VecEnv`] steps a batch of them across threads, auto-resetting
//! at episode end and keeping the final observation for bootstrapping.
//! [`RolloutWorker`] (`worker.rs`) is the actor loop: latest policy snapshot in, rollout
//! fragments and episode summaries out, through transport-agnostic traits, acting with
//! [`ActionNoise`] (white or correlated in time). [`eval`] runs
//! whole episodes of a batch policy (scripted, or a loaded snapshot) for evaluation.

mod env;
mod error;
mod mailbox;
pub mod mujoco;
mod noise;
pub mod eval;
pub mod tasks;
mod vec_env;
pub mod worker;

pub use env::{ArmEnv, Positions, StepOutcome};
pub use error::EnvError;
pub use noise::ActionNoise;
pub use tasks::{Task, TaskModel, ACT_DIM, EPISODE_STEPS, FRAME_SKIP, OBS_DIM};
pub use vec_env::{env_seed, EpisodeEnd, VecEnv, VecStep};
pub use worker::{Credits, PolicySource, RolloutSink, RolloutWorker, WorkerConfig, WorkerError, WorkerStats};
