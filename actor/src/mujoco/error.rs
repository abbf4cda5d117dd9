//! The error type of the MuJoCo wrapper.

use std::path::PathBuf;

/// An error raised by MuJoCo or by the wrapper around it.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MjError {
    /// The model file could not be read or compiled; `message` is MuJoCo's own text.
    #[error("cannot load MuJoCo model {source_name}: {message}")]
    Load {
        /// The file path, or the name of an embedded model.
        source_name: String,
        /// MuJoCo's message (XML parse or compile error).
        message: String,
    },
    /// The model file does not exist or cannot be opened.
    #[error("cannot read MuJoCo model file {path}: {reason}")]
    Io {
        /// The path that was asked for.
        path: PathBuf,
        /// Why it could not be read.
        reason: String,
    },
    /// MuJoCo called `mju_error` during a simulation call.
    #[error("MuJoCo error during {call}: {message}")]
    Runtime {
        /// The wrapper call that failed (e.g. `mj_step`).
        call: &'static str,
        /// MuJoCo's message.
        message: String,
    },
    /// A string argument contained an interior NUL byte.
    #[error("invalid name {0:?}: contains a NUL byte")]
    Nul(String),
}
