//! [`LogReader`]: reads an MCAP log message by message, tolerating a
//! truncated tail (a recorder killed mid-chunk): every complete chunk before
//! the damage is returned and the file is reported `truncated`.

use anyhow::{bail, Context};
use std::path::{Path, PathBuf};

/// One message of a log, borrowed from the reader.
#[derive(Debug, Clone, Copy)]
pub struct LogMessage<'a> {
    /// The channel's topic (the zenoh key expression).
    pub topic: &'a str,
    /// The channel's schema name (`trgail.RolloutFragment`, `json`, ...; empty without schema).
    pub schema: &'a str,
    /// The schema's encoding (`trgail-fields`, `jsonschema`, ...; empty without schema).
    pub schema_encoding: &'a str,
    /// The channel's message encoding (`trgail/1`, `json`, `application/octet-stream`).
    pub encoding: &'a str,
    /// Receive time, ns since the UNIX epoch.
    pub log_time: u64,
    /// The message bytes.
    pub data: &'a [u8],
}

/// How a scan ended.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ScanEnd {
    /// Messages delivered.
    pub messages: u64,
    /// The file has no valid end (no footer / end magic, or damaged records at the end).
    pub truncated: bool,
    /// The error that ended reading early, if any.
    pub error: Option<String>,
}

/// An MCAP log file, read into memory.
pub struct LogReader {
    path: PathBuf,
    bytes: Vec<u8>,
}

impl LogReader {
    /// Reads `path`; fails with a one-line error when it is missing or not MCAP.
    pub fn open(path: &Path) -> anyhow::Result<LogReader> {
        let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
        LogReader::from_bytes(path, bytes)
    }

    /// A log already in memory (e.g. embedded in the binary); `path` names it in messages.
    pub fn from_bytes(path: &Path, bytes: Vec<u8>) -> anyhow::Result<LogReader> {
        if bytes.len() < mcap::MAGIC.len() || bytes[..mcap::MAGIC.len()] != mcap::MAGIC[..] {
            bail!("{} is not an MCAP file", path.display());
        }
        Ok(LogReader {
            path: path.to_path_buf(),
            bytes,
        })
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Size of the file in bytes.
    pub fn len(&self) -> usize {
        self.bytes.len()
    }

    /// Whether the file is empty (never: it starts with the magic).
    pub fn is_empty(&self) -> bool {
        self.bytes.is_empty()
    }

    /// Whether the file ends properly (footer and end magic).
    pub fn complete(&self) -> bool {
        self.bytes.len() >= 2 * mcap::MAGIC.len() + 8
            && self.bytes.ends_with(mcap::MAGIC)
            && mcap::read::footer(&self.bytes).is_ok()
    }

    /// Calls `f` for every readable message, in file order, and says how reading ended.
    pub fn scan(&self, mut f: impl FnMut(LogMessage<'_>)) -> ScanEnd {
        let mut end = ScanEnd {
            truncated: !self.complete(),
            ..ScanEnd::default()
        };
        let stream = match mcap::MessageStream::new_with_options(&self.bytes, mcap::read::Options::IgnoreEndMagic.into()) {
            Ok(s) => s,
            Err(e) => {
                end.error = Some(e.to_string());
                end.truncated = true;
                return end;
            }
        };
        for msg in stream {
            match msg {
                Ok(m) => {
                    let (schema, schema_encoding) = m
                        .channel
                        .schema
                        .as_ref()
                        .map(|s| (s.name.as_str(), s.encoding.as_str()))
                        .unwrap_or(("", ""));
                    f(LogMessage {
                        topic: &m.channel.topic,
                        schema,
                        schema_encoding,
                        encoding: &m.channel.message_encoding,
                        log_time: m.log_time,
                        data: &m.data,
                    });
                    end.messages += 1;
                }
                Err(e) => {
                    end.error = Some(e.to_string());
                    end.truncated = true;
                    break;
                }
            }
        }
        end
    }

    /// Every readable message as owned values, and how reading ended.
    pub fn read_all(&self) -> (Vec<OwnedLogMessage>, ScanEnd) {
        let mut out = Vec::new();
        let end = self.scan(|m| out.push(OwnedLogMessage::from(m)));
        (out, end)
    }
}

/// An owned [`LogMessage`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OwnedLogMessage {
    /// Topic.
    pub topic: String,
    /// Schema name.
    pub schema: String,
    /// Schema encoding.
    pub schema_encoding: String,
    /// Message encoding.
    pub encoding: String,
    /// Receive time, ns.
    pub log_time: u64,
    /// Bytes.
    pub data: Vec<u8>,
}

impl From<LogMessage<'_>> for OwnedLogMessage {
    fn from(m: LogMessage<'_>) -> Self {
        OwnedLogMessage {
            topic: m.topic.to_string(),
            schema: m.schema.to_string(),
            schema_encoding: m.schema_encoding.to_string(),
            encoding: m.encoding.to_string(),
            log_time: m.log_time,
            data: m.data.to_vec(),
        }
    }
}
