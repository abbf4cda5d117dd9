//! Recording a run to MCAP and reading it back.
//!
//! - [`writer::LogWriter`] files raw samples into an MCAP log ([`crate::logfmt`]).
//! - [`reader::LogReader`] reads one back, tolerating a truncated tail.
//! - The recorder role ([`crate::run::recorder`]) subscribes to everything under the run's
//!   key prefix and writes every sample through a [`LogWriter`].
//! - [`info`] summarizes a log (`trgail log info`).

pub mod topics;
pub mod npz;
pub mod reader;
pub mod writer;

pub use reader::{LogMessage, LogReader, OwnedLogMessage, ScanEnd};
pub use writer::{LogWriter, WriterStats};

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use trgail_proto::{decode_any, kind_name, peek_kind, AnyMessage};

/// Per-channel counts of a log.
#[derive(Debug, Clone, Default)]
pub struct ChannelInfo {
    /// Schema name.
    pub schema: String,
    /// Message encoding.
    pub encoding: String,
    /// Messages.
    pub count: u64,
    /// Messages that failed to decode.
    pub errors: u64,
    /// Whether the channel's type is unknown to this build (skipped).
    pub unknown: bool,
}

/// The summary `trgail log info` prints.
#[derive(Debug, Clone, Default)]
pub struct LogInfo {
    /// By topic.
    pub channels: BTreeMap<String, ChannelInfo>,
    /// Messages read.
    pub messages: u64,
    /// First and last log time (ns).
    pub start_ns: Option<u64>,
    /// Last log time.
    pub end_ns: Option<u64>,
    /// Protocol versions of the trgail messages.
    pub protocol_versions: BTreeSet<u16>,
    /// Policy versions: snapshots' `version` and fragments' `policy_version`.
    pub policy_versions: BTreeSet<u64>,
    /// Discriminator versions of the discriminator snapshots.
    pub disc_versions: BTreeSet<u64>,
    /// The run the log recorded (its `trgail.run` metadata), if it says.
    pub run: Option<crate::logfmt::RunMetadata>,
    /// Messages that failed to decode.
    pub errors: u64,
    /// One line per problem (capped).
    pub warnings: Vec<String>,
    /// The file has no proper end.
    pub truncated: bool,
    /// Why reading stopped early.
    pub read_error: Option<String>,
    /// File size.
    pub bytes: u64,
}

const MAX_WARNINGS: usize = 20;

impl LogInfo {
    fn warn(&mut self, w: String) {
        if self.warnings.len() < MAX_WARNINGS {
            self.warnings.push(w);
        }
    }

    /// As JSON.
    pub fn to_json(&self) -> serde_json::Value {
        let channels: Vec<_> = self
            .channels
            .iter()
            .map(|(t, c)| {
                serde_json::json!({
                    "topic": t, "schema": c.schema, "encoding": c.encoding, "count": c.count,
                    "errors": c.errors, "unknown": c.unknown,
                })
            })
            .collect();
        let span = match (self.start_ns, self.end_ns) {
            (Some(a), Some(b)) => serde_json::json!((b - a) as f64 / 1e9),
            _ => serde_json::Value::Null,
        };
        serde_json::json!({
            "channels": channels,
            "messages": self.messages,
            "start_ns": self.start_ns,
            "end_ns": self.end_ns,
            "span_s": span,
            "protocol_versions": self.protocol_versions,
            "policy_versions": self.policy_versions,
            "disc_versions": self.disc_versions,
            "run": self.run.as_ref().map(|r| serde_json::json!({
                "task": r.task, "algo": r.algo, "model": r.model, "model_sha256": r.model_sha256,
            })),
            "errors": self.errors,
            "warnings": self.warnings,
            "truncated": self.truncated,
            "read_error": self.read_error,
            "bytes": self.bytes,
        })
    }
}

/// Reads the log at `path` and summarizes it: every trgail message is
/// checked (decoded where it carries a policy version); unknown channel
/// types are skipped with a warning; a corrupt message is counted as an
/// error and reading goes on.
pub fn info(path: &Path) -> anyhow::Result<LogInfo> {
    let reader = LogReader::open(path)?;
    let mut li = LogInfo {
        bytes: reader.len(),
        ..LogInfo::default()
    };
    if let Some(m) = reader.metadata(crate::logfmt::RUN_METADATA)? {
        match crate::logfmt::RunMetadata::from_map(&m) {
            Ok(r) => li.run = Some(r),
            Err(e) => li.warn(format!("{e:#}")),
        }
    }
    let mut warned_unknown = BTreeSet::new();
    let end = reader.scan(|m| {
        li.messages += 1;
        li.start_ns = Some(li.start_ns.map_or(m.log_time, |s| s.min(m.log_time)));
        li.end_ns = Some(li.end_ns.map_or(m.log_time, |s| s.max(m.log_time)));
        let problem = check_message(&m, &mut li);
        let ch = li.channels.entry(m.topic.to_string()).or_insert_with(|| ChannelInfo {
            schema: m.schema.to_string(),
            encoding: m.encoding.to_string(),
            ..ChannelInfo::default()
        });
        ch.count += 1;
        match problem {
            Check::Ok => {}
            Check::Unknown => {
                ch.unknown = true;
                if warned_unknown.insert(m.topic.to_string()) {
                    li.warn(format!(
                        "skipping channel {}: unknown type (schema {:?}, encoding {:?})",
                        m.topic, m.schema, m.encoding
                    ));
                }
            }
            Check::Error(e) => {
                ch.errors += 1;
                li.errors += 1;
                li.warn(format!("bad message on {} at {}: {e}", m.topic, m.log_time));
            }
        }
    });
    li.truncated = end.truncated;
    li.read_error = end.error;
    Ok(li)
}

enum Check {
    Ok,
    Unknown,
    Error(String),
}

fn check_message(m: &LogMessage<'_>, li: &mut LogInfo) -> Check {
    if let Some(v) = m.encoding.strip_prefix("trgail/") {
        let Ok(channel_version) = v.parse::<u16>() else {
            return Check::Unknown;
        };
        let (version, k) = match peek_kind(m.data) {
            Ok(p) => p,
            Err(e) => return Check::Error(e.to_string()),
        };
        if version != channel_version {
            return Check::Error(format!("protocol version {version} on a trgail/{channel_version} channel"));
        }
        li.protocol_versions.insert(version);
        if kind_name(k).is_none() {
            return Check::Unknown;
        }
        match decode_any(m.data) {
            Ok(AnyMessage::PolicySnapshot(s)) => {
                li.policy_versions.insert(s.version);
            }
            Ok(AnyMessage::RolloutFragment(f)) => {
                li.policy_versions.insert(f.policy_version);
            }
            Ok(AnyMessage::DiscriminatorSnapshot(d)) => {
                li.disc_versions.insert(d.version);
            }
            Ok(_) => {}
            Err(e) => return Check::Error(e.to_string()),
        }
        Check::Ok
    } else if m.encoding == writer::JSON {
        match crate::logfmt::check_json(m.schema, m.data) {
            Ok(()) => Check::Ok,
            Err(e) => Check::Error(e),
        }
    } else {
        Check::Unknown
    }
}
