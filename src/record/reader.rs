//! [`LogReader`]: streams an MCAP log message by message (memory bounded by one chunk, not by
//! the file), tolerating a truncated tail (a recorder killed mid-chunk): every complete chunk
//! before the damage is returned and the file is reported `truncated`. It also finds the
//! file's metadata records (the run's [`RunMetadata`](crate::logfmt::RunMetadata)).

use anyhow::{bail, Context};
use std::collections::BTreeMap;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};
use std::sync::Arc;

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

/// Where the log's bytes come from.
#[derive(Clone)]
enum Source {
    File(PathBuf),
    Bytes(Arc<[u8]>),
}

/// Read buffer of a file source.
const READ_BUFFER: usize = 1 << 20;

/// Longest record the reader accepts. Without a limit, mcap 0.26's sans-io reader overflows
/// (and panics) on the garbage length of a damaged tail; a chunk of the recorder is 4 MiB.
const MAX_RECORD: usize = 1 << 30;

fn reader_options() -> mcap::sans_io::LinearReaderOptions {
    mcap::sans_io::LinearReaderOptions::default().with_skip_end_magic(true).with_record_length_limit(MAX_RECORD)
}

/// An MCAP log; every scan reads it anew from the start.
pub struct LogReader {
    path: PathBuf,
    source: Source,
    len: u64,
}

impl LogReader {
    /// Opens `path`; fails with a one-line error when it is missing or not MCAP.
    pub fn open(path: &Path) -> anyhow::Result<LogReader> {
        let mut f = std::fs::File::open(path).with_context(|| format!("cannot read {}", path.display()))?;
        let len = f.metadata().with_context(|| format!("cannot read {}", path.display()))?.len();
        let mut magic = [0u8; 8];
        let n = read_up_to(&mut f, &mut magic).with_context(|| format!("cannot read {}", path.display()))?;
        if n < mcap::MAGIC.len() || magic[..] != mcap::MAGIC[..] {
            bail!("{} is not an MCAP file", path.display());
        }
        Ok(LogReader { path: path.to_path_buf(), source: Source::File(path.to_path_buf()), len })
    }

    /// A log already in memory (e.g. embedded in the binary); `path` names it in messages.
    pub fn from_bytes(path: &Path, bytes: Vec<u8>) -> anyhow::Result<LogReader> {
        if bytes.len() < mcap::MAGIC.len() || bytes[..mcap::MAGIC.len()] != mcap::MAGIC[..] {
            bail!("{} is not an MCAP file", path.display());
        }
        let len = bytes.len() as u64;
        Ok(LogReader { path: path.to_path_buf(), source: Source::Bytes(bytes.into()), len })
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Size of the file in bytes.
    pub fn len(&self) -> u64 {
        self.len
    }

    /// Whether the file is empty (never: it starts with the magic).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    fn stream(&self) -> std::io::Result<Box<dyn Read + '_>> {
        Ok(match &self.source {
            Source::File(p) => Box::new(BufReader::with_capacity(READ_BUFFER, std::fs::File::open(p)?)),
            Source::Bytes(b) => Box::new(std::io::Cursor::new(&b[..])),
        })
    }

    /// The first 8 and the last 64 bytes: enough for the footer check.
    fn ends(&self) -> std::io::Result<Vec<u8>> {
        let tail = 64.min(self.len.saturating_sub(8));
        match &self.source {
            Source::Bytes(b) => Ok([&b[..8], &b[b.len() - tail as usize..]].concat()),
            Source::File(p) => {
                let mut f = std::fs::File::open(p)?;
                let mut out = vec![0u8; 8 + tail as usize];
                f.read_exact(&mut out[..8])?;
                f.seek(SeekFrom::End(-(tail as i64)))?;
                f.read_exact(&mut out[8..])?;
                Ok(out)
            }
        }
    }

    /// Whether the file ends properly (footer and end magic).
    pub fn complete(&self) -> bool {
        self.len >= 2 * mcap::MAGIC.len() as u64 + 8
            && self.ends().is_ok_and(|b| b.ends_with(mcap::MAGIC) && mcap::read::footer(&b).is_ok())
    }

    /// Calls `f` for every readable message, in file order, and says how reading ended.
    /// Memory: one decompressed chunk and one message at a time.
    pub fn scan(&self, mut f: impl FnMut(LogMessage<'_>)) -> ScanEnd {
        let mut end = ScanEnd { truncated: !self.complete(), ..ScanEnd::default() };
        let source = match self.stream() {
            Ok(s) => s,
            Err(e) => {
                end.error = Some(format!("cannot read {}: {e}", self.path.display()));
                end.truncated = true;
                return end;
            }
        };
        for msg in mcap::io::MessageReader::new_with_options(source, reader_options()) {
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
                    // A file cut mid-record ends with an unexpected EOF: that is the truncation
                    // already reported, not a second problem.
                    if !(end.truncated && matches!(e, mcap::McapError::UnexpectedEof | mcap::McapError::UnexpectedEoc)) {
                        end.error = Some(e.to_string());
                    }
                    end.truncated = true;
                    break;
                }
            }
        }
        end
    }

    /// The key-value pairs of the first metadata record named `name`, if the file has one
    /// (read without decompressing any chunk).
    pub fn metadata(&self, name: &str) -> anyhow::Result<Option<BTreeMap<String, String>>> {
        let mut source = self.stream().with_context(|| format!("cannot read {}", self.path.display()))?;
        let mut reader = mcap::sans_io::LinearReader::new_with_options(reader_options().with_emit_chunks(true));
        while let Some(event) = reader.next_event() {
            match event {
                Ok(mcap::sans_io::LinearReadEvent::ReadRequest(need)) => {
                    let n = source.read(reader.insert(need)).with_context(|| format!("cannot read {}", self.path.display()))?;
                    reader.notify_read(n);
                }
                Ok(mcap::sans_io::LinearReadEvent::Record { opcode, data }) => {
                    if opcode != mcap::records::op::METADATA {
                        continue;
                    }
                    if let Ok(mcap::records::Record::Metadata(m)) = mcap::parse_record(opcode, data) {
                        if m.name == name {
                            return Ok(Some(m.metadata));
                        }
                    }
                }
                // A damaged tail ends the search: what came before was read.
                Err(_) => break,
            }
        }
        Ok(None)
    }
}

/// Reads into `buf` until it is full or the source ends; the bytes read.
fn read_up_to(r: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match r.read(&mut buf[n..])? {
            0 => break,
            k => n += k,
        }
    }
    Ok(n)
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

impl LogReader {
    /// Every readable message as owned values, and how reading ended (for small logs and
    /// tests: this holds the whole log in memory).
    pub fn read_all(&self) -> (Vec<OwnedLogMessage>, ScanEnd) {
        let mut out = Vec::new();
        let end = self.scan(|m| out.push(OwnedLogMessage::from(m)));
        (out, end)
    }
}
