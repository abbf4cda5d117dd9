//! The MCAP log format shared by the recorder, the demonstration files and
//! the reading tools (`log info`, `rescore`, `replay`, `export`).
//!
//! - Binary channels: topic = the zenoh key expression the sample came on
//!   (e.g. `trgail/r1/rollout/actor-0`); message encoding `trgail/<protocol
//!   version>` (the project's codec: magic, version, kind, bincode body);
//!   schema named `trgail.<Type>` (e.g. `trgail.RolloutFragment`) with
//!   encoding [`FIELDS_ENCODING`] and a JSON description of the type.
//! - Samples that are not trgail messages (e.g. the learner's JSON metrics)
//!   go to channels with message encoding `json` or `application/octet-stream`.
//! - JSON mirrors of episode summaries and metrics: topic `<key>/json`,
//!   message encoding `json`, schema encoding `jsonschema`.

use trgail_proto::{kind, PROTOCOL_VERSION};

/// Schema encoding of binary trgail channels: the schema data is a JSON field description.
pub const FIELDS_ENCODING: &str = "trgail-fields";

/// Message encoding of binary trgail channels of this build's protocol version.
pub fn message_encoding() -> String {
    format!("trgail/{PROTOCOL_VERSION}")
}

/// The type name a kind tag stands for.
pub fn type_name(k: u8) -> Option<&'static str> {
    Some(match k {
        kind::ROLLOUT_FRAGMENT => "RolloutFragment",
        kind::EPISODE_SUMMARY => "EpisodeSummary",
        kind::POLICY_SNAPSHOT => "PolicySnapshot",
        kind::EXPERT_BATCH => "ExpertBatch",
        kind::DISCRIMINATOR_SNAPSHOT => "DiscriminatorSnapshot",
        _ => return None,
    })
}

/// Schema name of a trgail type.
pub fn schema_name(type_name: &str) -> String {
    format!("trgail.{type_name}")
}
