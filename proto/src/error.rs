//! The crate's error types: one `#[non_exhaustive]` enum per job, all matchable.
//!
//! - [`KeyError`]: a run id or key segment (actor, role, id, header name) is malformed.
//! - [`ValidationError`]: a message is of the wrong shape, holds a non-finite number, or carries
//!   another protocol version.
//! - [`EncodeError`] / [`DecodeError`]: the codec refused to write or read a message.

use thiserror::Error;

/// A run id or key-expression segment is malformed.
///
/// Segments must be 1 to [`MAX_SEGMENT_LEN`](crate::MAX_SEGMENT_LEN) characters out of
/// `[A-Za-z0-9_.-]`, so they never contain a key-expression operator (`/`, `*`, `$`, `?`, `#`).
/// `what` names the segment: `"run"`, `"actor"`, `"role"`, `"id"`, `"sender"`.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum KeyError {
    /// The segment is the empty string.
    #[error("{what} must not be empty")]
    Empty {
        /// Which segment.
        what: &'static str,
    },
    /// The segment is longer than allowed.
    #[error("{what} is {len} bytes long, at most {max} allowed")]
    TooLong {
        /// Which segment.
        what: &'static str,
        /// Its length in bytes.
        len: usize,
        /// The maximum length in bytes.
        max: usize,
    },
    /// The segment holds a character outside `[A-Za-z0-9_.-]`.
    #[error("{what} holds {ch:?} at byte {index}; only [A-Za-z0-9_.-] is allowed")]
    InvalidChar {
        /// Which segment.
        what: &'static str,
        /// The offending character.
        ch: char,
        /// Its byte offset in the segment.
        index: usize,
    },
}

/// A message failed [`Message::validate`](crate::Message::validate).
///
/// `field` names the struct field as spelled in Rust (`"obs"`, `"final_obs_index"`, ...).
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ValidationError {
    /// The header carries another protocol version.
    #[error("protocol version {got}, expected {expected}")]
    Protocol {
        /// The header's version.
        got: u16,
        /// [`PROTOCOL_VERSION`](crate::PROTOCOL_VERSION).
        expected: u16,
    },
    /// The header's run id or sender is not a valid key segment.
    #[error("invalid header: {0}")]
    Name(#[source] KeyError),
    /// A dimension is zero or beyond its bound.
    #[error("{field} = {value} is outside {min}..={max}")]
    Dim {
        /// The dimension's field.
        field: &'static str,
        /// Its value.
        value: u32,
        /// The smallest value allowed.
        min: u32,
        /// The largest value allowed.
        max: u32,
    },
    /// `steps * n_envs` exceeds [`MAX_TRANSITIONS`](crate::MAX_TRANSITIONS).
    #[error("{steps} steps x {n_envs} envs = {transitions} transitions, at most {max} allowed")]
    TooManyTransitions {
        /// `steps` of the fragment.
        steps: u32,
        /// `n_envs` of the fragment.
        n_envs: u32,
        /// Their product.
        transitions: u64,
        /// The bound.
        max: u64,
    },
    /// An array's length does not match the dimensions.
    #[error("{field} has {got} elements, expected {expected}")]
    Length {
        /// The array's field.
        field: &'static str,
        /// Its length.
        got: u64,
        /// The length the dimensions call for.
        expected: u64,
    },
    /// A float is NaN or infinite.
    #[error("{field}[{index}] = {value} is not finite")]
    NonFinite {
        /// The array's (or scalar's) field.
        field: &'static str,
        /// Flat index into the array (0 for a scalar).
        index: usize,
        /// The offending value.
        value: f32,
    },
    /// A number is outside its allowed range (a negative variance, a zero count, ...).
    #[error("{field}[{index}] = {value} is not {expected}")]
    Range {
        /// The field.
        field: &'static str,
        /// Flat index into the array (0 for a scalar).
        index: usize,
        /// The offending value.
        value: f64,
        /// What was expected, e.g. `">= 0"`.
        expected: &'static str,
    },
    /// A field that must hold data is empty.
    #[error("{field} is empty")]
    Empty {
        /// The field.
        field: &'static str,
    },
    /// `final_obs_index` is not strictly increasing.
    #[error("final_obs_index[{position}] = {index} does not exceed the previous entry {previous}")]
    FinalObsIndexOrder {
        /// Position in `final_obs_index`.
        position: usize,
        /// The entry.
        index: u32,
        /// The entry before it.
        previous: u32,
    },
    /// A `final_obs_index` entry is not a step of the fragment.
    #[error("final_obs_index[{position}] = {index} is not below {transitions} transitions")]
    FinalObsIndexRange {
        /// Position in `final_obs_index`.
        position: usize,
        /// The entry.
        index: u32,
        /// `steps * n_envs`.
        transitions: u64,
    },
    /// A `final_obs_index` entry names a step that neither terminated nor truncated.
    #[error("final_obs_index[{position}] = {index} names a step that did not end an episode")]
    FinalObsIndexNotDone {
        /// Position in `final_obs_index`.
        position: usize,
        /// The entry.
        index: u32,
    },
    /// A step that ended an episode has no entry in `final_obs_index`.
    #[error("step {index} ended an episode but has no final observation")]
    FinalObsMissing {
        /// Flat index `t * n_envs + e` of the step.
        index: u64,
    },
    /// An episode's score exceeds its length.
    #[error("score {score} exceeds episode length {length}")]
    Score {
        /// Steps with the task achieved.
        score: u32,
        /// Episode length in steps.
        length: u32,
    },
    /// `success` disagrees with `score > 0`.
    #[error("success = {success} but score = {score}")]
    Success {
        /// The flag as sent.
        success: bool,
        /// The score as sent.
        score: u32,
    },
}

/// [`encode`](crate::encode) refused to write a message.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum EncodeError {
    /// The message failed validation; nothing invalid is ever sent.
    #[error("refusing to encode an invalid {message}: {source}")]
    Invalid {
        /// [`Message::NAME`](crate::Message::NAME) of the type.
        message: &'static str,
        /// What was wrong.
        #[source]
        source: ValidationError,
    },
    /// The encoded body exceeds [`MAX_BODY_BYTES`](crate::MAX_BODY_BYTES), so no peer would
    /// accept it.
    #[error("encoded body is {len} bytes, at most {max} allowed")]
    TooLarge {
        /// Body length in bytes.
        len: usize,
        /// The bound.
        max: usize,
    },
    /// bincode failed to serialize the body.
    #[error("bincode: {0}")]
    Bincode(#[from] bincode::error::EncodeError),
}

/// [`decode`](crate::decode) or [`peek_kind`](crate::peek_kind) refused a byte buffer.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum DecodeError {
    /// The buffer is shorter than the fixed prefix.
    #[error("buffer of {len} bytes is shorter than the {needed}-byte prefix")]
    Truncated {
        /// Buffer length.
        len: usize,
        /// [`PREFIX_LEN`](crate::PREFIX_LEN).
        needed: usize,
    },
    /// The buffer does not start with [`MAGIC`](crate::MAGIC).
    #[error("bad magic {got:?}, expected b\"TRGL\"")]
    Magic {
        /// The first four bytes.
        got: [u8; 4],
    },
    /// The prefix carries another protocol version.
    #[error("protocol version {got}, expected {expected}")]
    Version {
        /// Version in the prefix.
        got: u16,
        /// [`PROTOCOL_VERSION`](crate::PROTOCOL_VERSION).
        expected: u16,
    },
    /// The prefix carries another message kind than the one asked for.
    #[error("message kind {got}, expected {expected}")]
    Kind {
        /// Kind in the prefix.
        got: u8,
        /// [`Message::KIND`](crate::Message::KIND) of the requested type.
        expected: u8,
    },
    /// The prefix carries a kind this build does not know (from [`decode_any`](crate::decode_any)).
    #[error("unknown message kind {got}")]
    UnknownKind {
        /// Kind in the prefix.
        got: u8,
    },
    /// The body exceeds [`MAX_BODY_BYTES`](crate::MAX_BODY_BYTES).
    #[error("body is {len} bytes, at most {max} allowed")]
    TooLarge {
        /// Body length in bytes.
        len: usize,
        /// The bound.
        max: usize,
    },
    /// bincode could not read the body (truncated, malformed, or over the size limit).
    #[error("bincode: {0}")]
    Bincode(#[from] bincode::error::DecodeError),
    /// The body decoded but bytes were left after it.
    #[error("{count} trailing bytes after the message body")]
    TrailingBytes {
        /// How many bytes were left.
        count: usize,
    },
    /// The body decoded but the message failed validation.
    #[error("invalid {message}: {source}")]
    Invalid {
        /// [`Message::NAME`](crate::Message::NAME) of the type.
        message: &'static str,
        /// What was wrong.
        #[source]
        source: ValidationError,
    },
}

/// A message could not be sent: encoding refused it, or the transport did. The seams every
/// role publishes through (`RolloutSink`, `LearnerIo`, `DiscIo`) return it.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum SendError {
    /// Encoding refused the message (invalid, or too large).
    #[error(transparent)]
    Encode(#[from] EncodeError),
    /// The transport refused to carry it.
    #[error("cannot publish {message} on {key}: {reason}")]
    Transport {
        /// [`Message::NAME`](crate::Message::NAME) of the type.
        message: &'static str,
        /// The key it was published on.
        key: String,
        /// The transport's error.
        reason: String,
    },
}
