//! [`LogWriter`]: files raw zenoh samples into an MCAP log following
//! [`crate::logfmt`]: one channel per key expression, created on its first
//! sample; trgail messages on `trgail/<version>` channels with a
//! `trgail.<Type>` schema; JSON payloads on `json` channels; anything else
//! as `application/octet-stream`. Episode summaries also get a JSON mirror
//! on `<key>/json` (schema encoding `jsonschema`, message encoding `json`).

use anyhow::Context;
use mcap::records::MessageHeader;
use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;
use trgail_proto::{decode, kind, kind_name, peek_kind, EpisodeSummary};

use crate::logfmt::{episode_json, json_schema_for, schema_name, FIELDS_ENCODING};

/// Message encoding of channels whose payloads are neither trgail nor JSON.
pub const OCTET_STREAM: &str = "application/octet-stream";
/// Schema encoding of JSON channels.
pub const JSONSCHEMA: &str = "jsonschema";
/// Message encoding of JSON channels.
pub const JSON: &str = "json";

/// The field description stored in the schema of a trgail binary channel.
pub fn fields_description(type_name: &str, version: u16) -> String {
    let fields = match type_name {
        "RolloutFragment" => serde_json::json!({
            "header": "Header", "policy_version": "u64", "n_envs": "u32", "steps": "u32",
            "obs_dim": "u32", "act_dim": "u32", "obs": "[steps, n_envs, obs_dim] f32",
            "action": "[steps, n_envs, act_dim] f32", "logp": "[steps, n_envs] f32",
            "task_reward": "[steps, n_envs] f32", "dense_reward": "[steps, n_envs] f32",
            "terminated": "[steps, n_envs] bool", "truncated": "[steps, n_envs] bool",
            "final_obs_index": "[n_final] u32", "final_obs": "[n_final, obs_dim] f32",
            "next_obs": "[n_envs, obs_dim] f32",
        }),
        "EpisodeSummary" => serde_json::json!({
            "header": "Header", "policy_version": "u64", "env": "u32", "score": "u32",
            "ret": "f32", "task_return": "f32", "length": "u32", "success": "bool",
        }),
        "PolicySnapshot" => serde_json::json!({
            "header": "Header", "version": "u64",
            "spec": "NetSpec { obs_dim: u32, act_dim: u32, hidden: [u32], ... }",
            "weights": "bytes (safetensors)", "obs_norm": "ObsNormState { mean, var, count, clip }",
            "env_steps": "u64",
        }),
        "ExpertBatch" => serde_json::json!({
            "header": "Header", "task": "str", "obs_dim": "u32", "act_dim": "u32", "steps": "u32",
            "obs": "[steps, obs_dim] f32", "action": "[steps, act_dim] f32",
            "task_reward": "[steps] f32", "dense_reward": "[steps] f32",
            "episode_starts": "[episodes] u32", "episode_scores": "[episodes] u32", "expert_score": "f32",
        }),
        "DiscriminatorSnapshot" => serde_json::json!({
            "header": "Header", "version": "u64", "obs_dim": "u32", "act_dim": "u32",
            "hidden": "[layers] u32", "weights": "bytes (safetensors: disc.l{i}.weight, ..., disc.logit.bias)",
            "obs_norm": "ObsNormState { mean, var, count, clip }",
            "act_low": "[act_dim] f32", "act_high": "[act_dim] f32",
        }),
        _ => serde_json::json!({}),
    };
    serde_json::json!({
        "type": type_name,
        "protocol_version": version,
        "codec": "b\"TRGL\" | u16 LE protocol version | u8 kind | bincode 2 (standard config) body",
        "header": "Header { protocol: u16, run: str, sender: str, seq: u64, time_ns: u64 }",
        "fields": fields,
    })
    .to_string()
}

/// Counters of a [`LogWriter`].
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct WriterStats {
    /// Samples written (not counting JSON mirrors).
    pub messages: u64,
    /// JSON mirror messages written.
    pub mirrors: u64,
    /// Payload bytes written (samples and mirrors, uncompressed).
    pub bytes: u64,
    /// Channels created.
    pub channels: u64,
    /// Chunk flushes.
    pub flushes: u64,
}

/// What a key's channel carries.
#[derive(Clone, Copy)]
struct ChannelInfo {
    id: u16,
    episode: bool,
}

/// An MCAP log being written.
pub struct LogWriter {
    w: mcap::Writer<BufWriter<File>>,
    channels: HashMap<String, ChannelInfo>,
    mirrors: HashMap<String, u16>,
    seq: u32,
    stats: WriterStats,
}

impl LogWriter {
    /// Creates `path` (and its directory): chunked, zstd.
    pub fn create(path: &Path) -> anyhow::Result<LogWriter> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).with_context(|| format!("create {}", dir.display()))?;
        }
        let file = File::create(path).with_context(|| format!("create {}", path.display()))?;
        let opts = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .profile("trgail")
            .compression_level(1)
            .chunk_size(Some(4 << 20));
        let w = opts.create(BufWriter::with_capacity(1 << 20, file)).context("start the MCAP file")?;
        Ok(LogWriter {
            w,
            channels: HashMap::new(),
            mirrors: HashMap::new(),
            seq: 0,
            stats: WriterStats::default(),
        })
    }

    /// Writes the run's [`RunMetadata`](crate::logfmt::RunMetadata) record (task, model
    /// hash, algorithm, config), so the log can be re-scored alone.
    pub fn write_run_metadata(&mut self, cfg: &crate::config::TrainConfig) -> anyhow::Result<()> {
        let meta = crate::logfmt::RunMetadata::of(cfg)?;
        self.w
            .write_metadata(&mcap::records::Metadata {
                name: crate::logfmt::RUN_METADATA.to_string(),
                metadata: meta.to_map(),
            })
            .context("write the run metadata")?;
        Ok(())
    }

    /// Counters so far.
    pub fn stats(&self) -> &WriterStats {
        &self.stats
    }

    fn channel_for(&mut self, key: &str, data: &[u8]) -> anyhow::Result<ChannelInfo> {
        if let Some(c) = self.channels.get(key) {
            return Ok(*c);
        }
        let mut episode = false;
        let id = match peek_kind(data).ok().and_then(|(v, k)| kind_name(k).map(|t| (v, k, t))) {
            Some((version, k, t)) => {
                episode = k == kind::EPISODE_SUMMARY;
                let schema = self.w.add_schema(&schema_name(t), FIELDS_ENCODING, fields_description(t, version).as_bytes())?;
                self.w.add_channel(schema, key, &format!("trgail/{version}"), &BTreeMap::new())?
            }
            None if serde_json::from_slice::<serde_json::Value>(data).is_ok() => {
                let schema = match json_schema_for(key) {
                    Some((name, schema)) => self.w.add_schema(name, JSONSCHEMA, schema.to_string().as_bytes())?,
                    None => self.w.add_schema("json", JSONSCHEMA, br#"{"type":"object"}"#)?,
                };
                self.w.add_channel(schema, key, JSON, &BTreeMap::new())?
            }
            None => self.w.add_channel(0, key, OCTET_STREAM, &BTreeMap::new())?,
        };
        self.stats.channels += 1;
        let info = ChannelInfo { id, episode };
        self.channels.insert(key.to_string(), info);
        Ok(info)
    }

    fn put(&mut self, channel_id: u16, log_time: u64, publish_time: u64, data: &[u8]) -> anyhow::Result<()> {
        self.w.write_to_known_channel(
            &MessageHeader {
                channel_id,
                sequence: self.seq,
                log_time,
                publish_time,
            },
            data,
        )?;
        self.seq = self.seq.wrapping_add(1);
        self.stats.bytes += data.len() as u64;
        Ok(())
    }

    /// Writes one sample received on `key` at `log_time` (ns since the UNIX epoch).
    pub fn write_sample(&mut self, key: &str, data: &[u8], log_time: u64) -> anyhow::Result<()> {
        let ch = self.channel_for(key, data)?;
        self.put(ch.id, log_time, log_time, data)?;
        self.stats.messages += 1;
        if ch.episode {
            if let Ok(s) = decode::<EpisodeSummary>(data) {
                let mirror = match self.mirrors.get(key) {
                    Some(&id) => id,
                    None => {
                        let topic = format!("{key}/json");
                        let (name, schema) = json_schema_for(&topic).ok_or_else(|| anyhow::anyhow!("no schema for {topic}"))?;
                        let schema = self.w.add_schema(name, JSONSCHEMA, schema.to_string().as_bytes())?;
                        let id = self.w.add_channel(schema, &topic, JSON, &BTreeMap::new())?;
                        self.mirrors.insert(key.to_string(), id);
                        self.stats.channels += 1;
                        id
                    }
                };
                let json = episode_json(&s).to_string();
                self.put(mirror, log_time, s.header.time_ns, json.as_bytes())?;
                self.stats.mirrors += 1;
            }
        }
        Ok(())
    }

    /// Closes the open chunk and flushes it to the file: after a crash,
    /// everything written before the last flush is readable.
    pub fn flush(&mut self) -> anyhow::Result<()> {
        self.w.flush().context("flush the MCAP file")?;
        self.stats.flushes += 1;
        Ok(())
    }

    /// Writes the summary section and footer, and closes the file.
    pub fn finish(mut self) -> anyhow::Result<WriterStats> {
        self.w.finish().context("finish the MCAP file")?;
        let stats = self.stats.clone();
        let mut inner = self.w.into_inner();
        std::io::Write::flush(&mut inner).context("flush the MCAP file")?;
        Ok(stats)
    }
}
