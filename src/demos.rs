//! Demonstration files: MCAP files of `ExpertBatch` messages, one message
//! per trajectory, on the channel `trgail/<run>/expert`.
//!
//! Each channel's message encoding is `trgail/<protocol version>` (the
//! project's codec: magic, version, kind, bincode body); its schema is named
//! `trgail.ExpertBatch` with encoding `trgail-fields` and a JSON description
//! of the fields, so a reader knows the type and version without this code.

use anyhow::{bail, Context};
use mcap::records::MessageHeader;
use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::Path;
use trgail_proto::{decode, encode, ExpertBatch, Message, PROTOCOL_VERSION};

use crate::logfmt::{message_encoding, schema_name, FIELDS_ENCODING};

/// The field description stored in the schema record.
fn schema_json() -> String {
    serde_json::json!({
        "type": ExpertBatch::NAME,
        "protocol_version": PROTOCOL_VERSION,
        "codec": "b\"TRGL\" | u16 LE protocol version | u8 kind | bincode 2 (standard config) body",
        "fields": {
            "header": "Header { protocol: u16, run: str, sender: str, seq: u64, time_ns: u64 }",
            "task": "str", "obs_dim": "u32", "act_dim": "u32", "steps": "u32",
            "obs": "[steps, obs_dim] f32", "action": "[steps, act_dim] f32 (policy output, unclipped)",
            "task_reward": "[steps] f32", "dense_reward": "[steps] f32",
            "episode_starts": "[episodes] u32", "episode_scores": "[episodes] u32", "expert_score": "f32",
        }
    })
    .to_string()
}

/// Writes `batches` to `path` (chunked, zstd).
pub fn write(path: &Path, run: &str, batches: &[ExpertBatch]) -> anyhow::Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("create {}", dir.display()))?;
    }
    let file = std::fs::File::create(path).with_context(|| format!("create {}", path.display()))?;
    let mut w = mcap::Writer::new(BufWriter::new(file))?;
    let schema = w.add_schema(&schema_name(ExpertBatch::NAME), FIELDS_ENCODING, schema_json().as_bytes())?;
    let topic = trgail_proto::Keys::new(run)?.expert();
    let channel = w.add_channel(schema, &topic, &message_encoding(), &BTreeMap::new())?;
    for (i, b) in batches.iter().enumerate() {
        let data = encode(b)?;
        let t = b.header.time_ns;
        w.write_to_known_channel(
            &MessageHeader {
                channel_id: channel,
                sequence: i as u32,
                log_time: t,
                publish_time: t,
            },
            &data,
        )?;
    }
    w.finish()?;
    Ok(())
}

/// Reads every `ExpertBatch` of a demonstrations file, in order. Refuses
/// files of another protocol version or without expert messages.
pub fn read(path: &Path) -> anyhow::Result<Vec<ExpertBatch>> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read demonstrations {}", path.display()))?;
    let mut out = Vec::new();
    let stream = mcap::MessageStream::new(&bytes).with_context(|| format!("{} is not an MCAP file", path.display()))?;
    for msg in stream {
        let msg = msg.with_context(|| format!("corrupt MCAP file {}", path.display()))?;
        let schema = msg.channel.schema.as_ref().map(|s| s.name.as_str()).unwrap_or("");
        if schema != schema_name(ExpertBatch::NAME) {
            continue;
        }
        if msg.channel.message_encoding != message_encoding() {
            bail!(
                "{}: demonstrations in encoding {:?}, this build reads {:?}",
                path.display(),
                msg.channel.message_encoding,
                message_encoding()
            );
        }
        out.push(decode::<ExpertBatch>(&msg.data).with_context(|| format!("bad demonstration in {}", path.display()))?);
    }
    if out.is_empty() {
        bail!("{} holds no expert demonstrations", path.display());
    }
    Ok(out)
}
