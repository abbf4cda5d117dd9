//! [`AnyMessage`]: any message of this protocol version, for consumers that take whatever
//! arrives (recorder, replay, `log info`), and [`kind_name`]: the type a kind tag names.

use crate::disc_snapshot::DiscriminatorSnapshot;
use crate::episode::EpisodeSummary;
use crate::expert::ExpertBatch;
use crate::fragment::RolloutFragment;
use crate::header::Header;
use crate::message::{kind, Message};
use crate::snapshot::PolicySnapshot;

/// Every kind of this build, in tag order.
pub const ALL_KINDS: [u8; 5] = [
    kind::ROLLOUT_FRAGMENT,
    kind::EPISODE_SUMMARY,
    kind::POLICY_SNAPSHOT,
    kind::EXPERT_BATCH,
    kind::DISCRIMINATOR_SNAPSHOT,
];

/// The [`Message::NAME`] of the type tagged `k`, `None` for a tag this build does not know.
pub fn kind_name(k: u8) -> Option<&'static str> {
    Some(match k {
        kind::ROLLOUT_FRAGMENT => RolloutFragment::NAME,
        kind::EPISODE_SUMMARY => EpisodeSummary::NAME,
        kind::POLICY_SNAPSHOT => PolicySnapshot::NAME,
        kind::EXPERT_BATCH => ExpertBatch::NAME,
        kind::DISCRIMINATOR_SNAPSHOT => DiscriminatorSnapshot::NAME,
        _ => return None,
    })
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
        kind_name(self.kind()).unwrap_or("?")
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
