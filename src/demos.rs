//! Demonstration files: MCAP files of `ExpertBatch` messages, one message
//! per trajectory, on the channel `trgail/<run>/expert`, written and read
//! with the same log writer and reader as a recorded run (see
//! [`crate::logfmt`] for the channel conventions).

use crate::logfmt::{message_encoding, schema_name};
use crate::record::{LogReader, LogWriter};
use anyhow::{bail, Context};
use std::path::Path;
use trgail_proto::{decode, encode, ExpertBatch, Message};

/// Writes `batches` to `path` (chunked, zstd).
pub fn write(path: &Path, run: &str, batches: &[ExpertBatch]) -> anyhow::Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("create {}", dir.display()))?;
    }
    let topic = trgail_proto::Keys::new(run)?.expert();
    let mut w = LogWriter::create(path)?;
    for b in batches {
        w.write_sample(&topic, &encode(b)?, b.header.time_ns)?;
    }
    w.finish()?;
    Ok(())
}

/// Reads every `ExpertBatch` of a demonstrations file, in order. Refuses
/// damaged files, files of another protocol version, and files without
/// expert messages.
pub fn read(path: &Path) -> anyhow::Result<Vec<ExpertBatch>> {
    let reader = LogReader::open(path).with_context(|| format!("cannot read demonstrations {}", path.display()))?;
    let (mut out, mut failure) = (Vec::new(), None);
    let end = reader.scan(|m| {
        if failure.is_some() || m.schema != schema_name(ExpertBatch::NAME) {
            return;
        }
        if m.encoding != message_encoding() {
            failure = Some(format!(
                "demonstrations in encoding {:?}, this build reads {:?}",
                m.encoding,
                message_encoding()
            ));
            return;
        }
        match decode::<ExpertBatch>(m.data) {
            Ok(b) => out.push(b),
            Err(e) => failure = Some(format!("bad demonstration: {e}")),
        }
    });
    if let Some(f) = failure {
        bail!("{}: {f}", path.display());
    }
    if let Some(e) = end.error {
        bail!("corrupt MCAP file {}: {e}", path.display());
    }
    if out.is_empty() {
        bail!("{} holds no expert demonstrations", path.display());
    }
    Ok(out)
}
