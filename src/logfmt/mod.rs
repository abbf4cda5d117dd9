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
//! - JSON mirrors of episode summaries: topic `<key>/json`, message encoding `json`, schema
//!   encoding `jsonschema`.
//! - JSON channels carry a real JSON Schema ([`json`]): the learner's update reports
//!   (`trgail.UpdateReport`), the discriminator's metrics (`trgail.DiscMetrics`), the episode
//!   mirrors (`trgail.EpisodeSummary.json`), so Foxglove lists the fields to plot.
//! - A metadata record `trgail.run` ([`RunMetadata`]): task, algorithm, the model's SHA-256
//!   and the run config, so a log copied alone can be re-scored.

pub mod json;
mod run_metadata;

pub use json::{check_json, episode_json, json_schema_for};
pub use run_metadata::{model_sha256, RunMetadata, RUN_METADATA};

use trgail_proto::PROTOCOL_VERSION;

/// Schema encoding of binary trgail channels: the schema data is a JSON field description.
pub const FIELDS_ENCODING: &str = "trgail-fields";

/// Message encoding of binary trgail channels of this build's protocol version.
pub fn message_encoding() -> String {
    format!("trgail/{PROTOCOL_VERSION}")
}

/// Schema name of a trgail type.
pub fn schema_name(type_name: &str) -> String {
    format!("trgail.{type_name}")
}

