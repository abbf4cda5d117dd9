//! The [`Message`] trait every wire type implements and the registry of kind tags. What a
//! tag names (and [`AnyMessage`](crate::AnyMessage), for consumers that take whatever
//! arrives) is in `any.rs`, so the types depend on this module and not the other way round.

use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::error::ValidationError;
use crate::header::Header;

/// Kind tags, one per message type, written in the codec prefix. Never reuse a retired tag.
pub mod kind {
    /// [`RolloutFragment`](crate::RolloutFragment).
    pub const ROLLOUT_FRAGMENT: u8 = 1;
    /// [`EpisodeSummary`](crate::EpisodeSummary).
    pub const EPISODE_SUMMARY: u8 = 2;
    /// [`PolicySnapshot`](crate::PolicySnapshot).
    pub const POLICY_SNAPSHOT: u8 = 3;
    /// [`ExpertBatch`](crate::ExpertBatch).
    pub const EXPERT_BATCH: u8 = 4;
    /// [`DiscriminatorSnapshot`](crate::DiscriminatorSnapshot).
    pub const DISCRIMINATOR_SNAPSHOT: u8 = 5;
}

/// A message that travels on the wire: a serde type with a kind tag and a validity check.
///
/// [`encode`](crate::encode) and [`decode`](crate::decode) both call [`Message::validate`], so
/// an invalid message is never sent and never handed to a consumer.
pub trait Message: Serialize + DeserializeOwned {
    /// Tag written in the codec prefix; unique per type (see [`kind`]).
    const KIND: u8;
    /// Human-readable type name for errors and logs.
    const NAME: &'static str;

    /// The message's header.
    fn header(&self) -> &Header;

    /// Checks the header, every array length against the dimensions, every float for
    /// finiteness, and the type's own invariants.
    fn validate(&self) -> Result<(), ValidationError>;

    /// A guess at the encoded body size in bytes, used to reserve the output buffer.
    fn size_hint(&self) -> usize {
        0
    }
}

