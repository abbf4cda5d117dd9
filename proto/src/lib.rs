//! Wire protocol of trgail: the message types every role exchanges, the key expressions they
//! travel on, and the versioned codec that turns one into bytes and back.
//!
//! This crate knows nothing of zenoh sessions, MuJoCo or PPO: it is plain data, so every role
//! (and the recorder and replay tools) reads and writes the same bytes the same way.
//!
//! # Data flow
//!
//! ```text
//! actor ─────────RolloutFragment───────► trgail/<run>/rollout/<actor>   ──► learner, discriminator
//! actor ─────────EpisodeSummary────────► trgail/<run>/episodes/<actor>  ──► learner (metrics)
//! learner ───────PolicySnapshot────────► trgail/<run>/policy            ──► actors
//! expert stream ─ExpertBatch───────────► trgail/<run>/expert            ──► discriminator
//! discriminator ─DiscriminatorSnapshot─► trgail/<run>/disc              ──► learner (log D)
//! discriminator ─DiscMetrics (JSON)────► trgail/<run>/metrics/discriminator ──► learner (metrics.csv)
//! learner ───────update report (JSON)──► trgail/<run>/metrics/learner   ──► dashboards
//! every role ────liveliness token──────► trgail/<run>/alive/<role>/<id>
//! ```
//!
//! The recorder subscribes to `trgail/<run>/**` and writes every one of these to MCAP. The five
//! binary messages implement [`Message`] (kind tags in [`kind`]); the metrics are JSON.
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
//! [`ValidationError`], [`EncodeError`], [`DecodeError`].
//!
//! # Plain data, no networks
//!
//! The messages carry a network's architecture ([`NetSpec`], whose
//! [`NetSpec::policy_tensors`] is the weights' schema) and an observation normalizer's state
//! ([`ObsNormState`]) as plain serde data; the weights themselves are opaque safetensors bytes.
//! The `trgail-nets` crate loads them into networks. This crate has no candle, no zenoh and
//! no file I/O.
//!
//! # Features
//!
//! `testing`: random constructors (`Header::random`, `FragmentDims::random`,
//! `RolloutFragment::random`, `EpisodeSummary::random`, `PolicySnapshot::random`, ...) for
//! tests in other crates. Random snapshots hold opaque weight bytes; `trgail-nets` makes
//! loadable ones.

mod any;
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
mod obs_norm;
#[cfg(any(test, feature = "testing"))]
mod random;
mod reject_log;
mod snapshot;
mod spec;
mod validate;

pub use codec::{decode, decode_any, encode, peek_kind, MAGIC, MAX_BODY_BYTES, PREFIX_LEN};
pub use episode::EpisodeSummary;
pub use error::{DecodeError, EncodeError, KeyError, SendError, ValidationError};
pub use fragment::{
    FragmentDims, RolloutFragment, MAX_ACT_DIM, MAX_N_ENVS, MAX_OBS_DIM, MAX_STEPS, MAX_TRANSITIONS,
};
pub use header::{now_ns, Header, PROTOCOL_VERSION};
pub use keys::{validate_segment, Keys, MAX_SEGMENT_LEN, ROOT};
pub use any::{kind_name, AnyMessage, ALL_KINDS};
pub use message::{kind, Message};
pub use snapshot::PolicySnapshot;
pub use expert::ExpertBatch;
pub use disc_snapshot::DiscriminatorSnapshot;
pub use disc_metrics::{DiscMetrics, DISC_METRICS_ROLE};
pub use obs_norm::{ObsNormState, INITIAL_COUNT};
pub use spec::{
    mlp_dims, mlp_tensors, Activation, NetSpec, MAX_HIDDEN_LAYERS, MAX_HIDDEN_WIDTH, POLICY_PREFIX,
    VALUE_PREFIX,
};
pub use validate::check_finite;
pub use reject_log::{RejectLog, MAX_SOURCES_COUNTED, MAX_SOURCES_LOGGED, OTHER as OTHER_SOURCES, SUMMARY_PERIOD};
