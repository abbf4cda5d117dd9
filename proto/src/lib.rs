//! Wire protocol of trgail: the message types every role exchanges, the key expressions they
//! travel on, and the versioned codec that turns one into bytes and back.
//!
//! This crate knows nothing of zenoh sessions, MuJoCo or PPO: it is plain data, so every role
//! (and the recorder and replay tools) reads and writes the same bytes the same way.
//!
//! # Data flow
//!
//! ```text
//! actor ──RolloutFragment──► trgail/<run>/rollout/<actor>  ──► learner, discriminator
//! actor ──EpisodeSummary───► trgail/<run>/episodes/<actor> ──► learner (logs), recorder
//! learner ─PolicySnapshot──► trgail/<run>/policy            ──► actors (InferencePolicy)
//! ```
//!
//! A sender builds a message with a [`Header`] (`Header::new(run, sender, seq)`), encodes it
//! with [`encode`], which validates it first, and publishes the bytes on a key from [`Keys`].
//! A receiver calls [`decode`] (or [`decode_any`]), which checks the prefix (magic, protocol
//! version, kind), reads the body under a size limit and validates the result, so a consumer
//! only ever sees well-shaped, finite data of this protocol version. Routers and recorders can
//! classify bytes without decoding them with [`peek_kind`].
//!
//! ```
//! use trgail_proto::{decode, encode, EpisodeSummary, Header, Keys};
//!
//! let keys = Keys::new("pusher-01").unwrap();
//! let summary = EpisodeSummary {
//!     header: Header::new(keys.run(), "actor-0", 0),
//!     policy_version: 4,
//!     env: 2,
//!     score: 37,
//!     ret: -12.5,
//!     task_return: 37.0,
//!     length: 100,
//!     success: true,
//! };
//! let bytes = encode(&summary).unwrap();
//! assert_eq!(decode::<EpisodeSummary>(&bytes).unwrap(), summary);
//! assert_eq!(keys.episodes("actor-0").unwrap(), "trgail/pusher-01/episodes/actor-0");
//! ```
//!
//! # Failure
//!
//! Nothing here panics on any input. Bad input is a typed, matchable error: [`KeyError`],
//! [`ValidationError`], [`EncodeError`], [`DecodeError`], and [`nets::NetError`] for weights.
//!
//! # Networks
//!
//! [`nets`] holds the candle definitions (policy, value, normalizer, the actors' fast
//! [`nets::InferencePolicy`]) that a [`PolicySnapshot`]'s plain bytes load into.
//!
//! # Features
//!
//! `testing`: random constructors (`Header::random`, `FragmentDims::random`,
//! `RolloutFragment::random`, `EpisodeSummary::random`, `PolicySnapshot::random`,
//! `nets::random_policy_weights`) for tests in other crates.

mod codec;
mod disc_metrics;
mod disc_snapshot;
mod episode;
mod expert;
mod error;
mod fragment;
mod header;
mod keys;
mod message;
pub mod nets;
#[cfg(any(test, feature = "testing"))]
mod random;
mod snapshot;
mod validate;

pub use codec::{decode, decode_any, encode, peek_kind, MAGIC, MAX_BODY_BYTES, PREFIX_LEN};
pub use episode::EpisodeSummary;
pub use error::{DecodeError, EncodeError, KeyError, ValidationError};
pub use fragment::{
    FragmentDims, RolloutFragment, MAX_ACT_DIM, MAX_N_ENVS, MAX_OBS_DIM, MAX_STEPS, MAX_TRANSITIONS,
};
pub use header::{now_ns, Header, PROTOCOL_VERSION};
pub use keys::{validate_segment, Keys, MAX_SEGMENT_LEN, ROOT};
pub use message::{kind, AnyMessage, Message};
pub use snapshot::PolicySnapshot;
pub use expert::ExpertBatch;
pub use disc_snapshot::DiscriminatorSnapshot;
pub use disc_metrics::{DiscMetrics, DISC_METRICS_ROLE};
pub use validate::check_finite;
