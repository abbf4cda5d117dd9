//! The error type of the actor crate.

use crate::mujoco::MjError;

/// Errors from building or stepping environments.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EnvError {
    /// MuJoCo failed to load or step a model.
    #[error(transparent)]
    MuJoCo(#[from] MjError),
    /// The task name is not one of the known tasks.
    #[error("unknown task {0:?}: expected one of pusher, striker, thrower")]
    UnknownTask(String),
    /// The model lacks a body/joint/geom/actuator that the task needs by name.
    #[error("model {model} lacks the {kind} {name:?} that the {task} task needs")]
    MissingName {
        /// Model source (path or embedded name).
        model: String,
        /// The task being bound.
        task: &'static str,
        /// body, joint, geom or actuator.
        kind: &'static str,
        /// The missing name.
        name: String,
    },
    /// A named element exists but has the wrong kind or shape for the task.
    #[error("model {model} is not usable as a {task} model: {reason}")]
    BadModel {
        /// Model source.
        model: String,
        /// The task being bound.
        task: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// An action batch had the wrong length or non-finite values.
    #[error("invalid action: {0}")]
    BadAction(String),
    /// A configuration value was out of range (env count, thread count, ...).
    #[error("invalid environment configuration: {0}")]
    BadConfig(String),
    /// A policy failed to produce actions.
    #[error("policy failed: {0}")]
    Policy(String),
    /// A worker thread of a vectorized environment stopped unexpectedly.
    #[error("environment worker thread {0} stopped unexpectedly")]
    WorkerLost(usize),
}
