//! The [`Message`] trait every wire type implements, the registry of kind tags, and
//! [`AnyMessage`] for consumers that take whatever arrives (recorder, replay).

use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::episode::EpisodeSummary;
use crate::disc_snapshot::DiscriminatorSnapshot;
use crate::expert::ExpertBatch;
use crate::error::ValidationError;
use crate::fragment::RolloutFragment;
use crate::header::Header;
use crate::snapshot::PolicySnapshot;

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

    /// Every kind of this build, in tag order.
    pub const ALL: [u8; 5] = [
        ROLLOUT_FRAGMENT,
        EPISODE_SUMMARY,
        POLICY_SNAPSHOT,
        EXPERT_BATCH,
        DISCRIMINATOR_SNAPSHOT,
    ];

    /// The [`Message::NAME`](crate::Message::NAME) of the type tagged `k`, `None` for a tag
    /// this build does not know.
    pub fn name(k: u8) -> Option<&'static str> {
        use crate::Message;
        Some(match k {
            ROLLOUT_FRAGMENT => crate::RolloutFragment::NAME,
            EPISODE_SUMMARY => crate::EpisodeSummary::NAME,
            POLICY_SNAPSHOT => crate::PolicySnapshot::NAME,
            EXPERT_BATCH => crate::ExpertBatch::NAME,
            DISCRIMINATOR_SNAPSHOT => crate::DiscriminatorSnapshot::NAME,
            _ => return None,
        })
    }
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

/// Any message of this protocol version, as [`decode_any`](crate::decode_any) returns it.
// The bulk of every variant is on the heap; the inline size (a few hundred bytes of `Vec`
// headers) is moved about once per message, so boxing would buy nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum AnyMessage {
    /// Kind [`kind::ROLLOUT_FRAGMENT`].
    RolloutFragment(RolloutFragment),
    /// Kind [`kind::EPISODE_SUMMARY`].
    EpisodeSummary(EpisodeSummary),
    /// Kind [`kind::POLICY_SNAPSHOT`].
    PolicySnapshot(PolicySnapshot),
    /// Kind [`kind::EXPERT_BATCH`].
    ExpertBatch(ExpertBatch),
    /// Kind [`kind::DISCRIMINATOR_SNAPSHOT`].
    DiscriminatorSnapshot(DiscriminatorSnapshot),
}

impl AnyMessage {
    /// The kind tag of the message held.
    pub fn kind(&self) -> u8 {
        match self {
            Self::RolloutFragment(_) => RolloutFragment::KIND,
            Self::EpisodeSummary(_) => EpisodeSummary::KIND,
            Self::PolicySnapshot(_) => PolicySnapshot::KIND,
            Self::ExpertBatch(_) => ExpertBatch::KIND,
            Self::DiscriminatorSnapshot(_) => DiscriminatorSnapshot::KIND,
        }
    }

    /// The type name of the message held.
    pub fn name(&self) -> &'static str {
        kind::name(self.kind()).unwrap_or("?")
    }

    /// The header of the message held.
    pub fn header(&self) -> &Header {
        match self {
            Self::RolloutFragment(m) => m.header(),
            Self::EpisodeSummary(m) => m.header(),
            Self::PolicySnapshot(m) => m.header(),
            Self::ExpertBatch(m) => m.header(),
            Self::DiscriminatorSnapshot(m) => m.header(),
        }
    }
}

impl From<RolloutFragment> for AnyMessage {
    fn from(m: RolloutFragment) -> Self {
        Self::RolloutFragment(m)
    }
}

impl From<EpisodeSummary> for AnyMessage {
    fn from(m: EpisodeSummary) -> Self {
        Self::EpisodeSummary(m)
    }
}

impl From<PolicySnapshot> for AnyMessage {
    fn from(m: PolicySnapshot) -> Self {
        Self::PolicySnapshot(m)
    }
}

impl From<ExpertBatch> for AnyMessage {
    fn from(m: ExpertBatch) -> Self {
        Self::ExpertBatch(m)
    }
}

impl From<DiscriminatorSnapshot> for AnyMessage {
    fn from(m: DiscriminatorSnapshot) -> Self {
        Self::DiscriminatorSnapshot(m)
    }
}
