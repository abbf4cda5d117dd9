//! [`NetError`]: why weights did not load or a network call failed.

use thiserror::Error;

use trgail_proto::ValidationError;

/// Weights or a network call were refused. Never a panic: a snapshot with missing, extra or
/// misshapen tensors, or of another architecture, gives one of these.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum NetError {
    /// The [`NetSpec`](trgail_proto::NetSpec) is out of bounds.
    #[error("invalid network spec: {0}")]
    Spec(#[source] ValidationError),
    /// The observation-normalizer state does not fit the spec or is invalid.
    #[error("invalid observation normalizer: {0}")]
    ObsNorm(#[source] ValidationError),
    /// The weights are not a readable safetensors buffer.
    #[error("weights are not a valid safetensors buffer: {0}")]
    Safetensors(#[source] safetensors::SafeTensorError),
    /// A tensor the spec calls for is not in the weights.
    #[error("tensor {name} is missing from the weights")]
    MissingTensor {
        /// Its name, e.g. `policy.l0.weight`.
        name: String,
    },
    /// The weights hold a tensor the spec does not call for.
    #[error("tensor {name} is not part of the network the spec describes")]
    UnexpectedTensor {
        /// Its name.
        name: String,
    },
    /// A tensor's shape differs from the spec's.
    #[error("tensor {name} has shape {got:?}, the spec calls for {expected:?}")]
    Shape {
        /// Its name.
        name: String,
        /// Its shape in the weights.
        got: Vec<usize>,
        /// The shape the spec calls for.
        expected: Vec<usize>,
    },
    /// A tensor is not f32.
    #[error("tensor {name} has dtype {got}, expected F32")]
    DType {
        /// Its name.
        name: String,
        /// Its dtype as safetensors spells it.
        got: String,
    },
    /// A weight is NaN or infinite.
    #[error("tensor {name} holds the non-finite value {value} at flat index {index}")]
    NonFinite {
        /// The tensor's name.
        name: String,
        /// Flat index of the first bad value.
        index: usize,
        /// The value.
        value: f32,
    },
    /// A buffer passed to a network call has the wrong length.
    #[error("{what} has {got} elements, expected {expected}")]
    Length {
        /// Which argument.
        what: &'static str,
        /// Its length.
        got: usize,
        /// The length the call needs.
        expected: usize,
    },
    /// The global gradient norm of an optimizer step is NaN or infinite; the step was
    /// refused before any variable or moment changed.
    #[error("gradient norm is not finite ({norm})")]
    NonFiniteGradNorm {
        /// The norm.
        norm: f64,
    },
    /// A policy's action noise was to be scaled by a factor that is not finite and positive.
    #[error("std scale {factor} is not a finite number above 0")]
    StdScale {
        /// The factor given.
        factor: f32,
    },
    /// A discriminator snapshot failed validation (dimensions, normalizer, action range).
    #[error("invalid discriminator snapshot: {0}")]
    DiscSnapshot(#[source] ValidationError),
    /// candle failed; `context` says doing what.
    #[error("{context}: {source}")]
    Candle {
        /// What was being done.
        context: &'static str,
        /// The candle error (boxed: it is large, and errors travel by value).
        #[source]
        source: Box<candle_core::Error>,
    },
}

impl NetError {
    /// A closure wrapping a candle error with `context`, for `map_err`.
    pub fn candle(context: &'static str) -> impl FnOnce(candle_core::Error) -> Self {
        move |source| Self::Candle { context, source: Box::new(source) }
    }
}
