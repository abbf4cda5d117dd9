//! Policy files: a policy snapshot on disk, as one safetensors file.
//!
//! The tensors are the policy network's weights exactly as a
//! `PolicySnapshot` carries them; the safetensors metadata holds the rest
//! (`trgail.format` = `policy/1`, `trgail.spec`, `trgail.obs_norm`,
//! `trgail.version`, `trgail.env_steps`, and free-form extras such as
//! `trgail.task` and `trgail.eval`). Experts ship in this format
//! (`data/experts/<task>.safetensors`), and every run writes
//! `checkpoints/final.safetensors` and `checkpoints/best.safetensors`.

use anyhow::{bail, Context};
use safetensors::SafeTensors;
use std::collections::{BTreeMap, HashMap};
use std::path::Path;
use trgail_proto::{Header, PolicySnapshot};

/// Format tag written in every policy file.
pub const FORMAT: &str = "policy/1";

/// Writes `snap` (plus `extra` metadata, keys without the `trgail.` prefix) to `path`.
pub fn save(snap: &PolicySnapshot, path: &Path, extra: &BTreeMap<String, String>) -> anyhow::Result<()> {
    let tensors = SafeTensors::deserialize(&snap.weights).context("snapshot weights are not safetensors")?;
    let mut meta = HashMap::new();
    meta.insert("trgail.format".to_string(), FORMAT.to_string());
    meta.insert("trgail.spec".to_string(), serde_json::to_string(&snap.spec)?);
    meta.insert("trgail.obs_norm".to_string(), serde_json::to_string(&snap.obs_norm)?);
    meta.insert("trgail.version".to_string(), snap.version.to_string());
    meta.insert("trgail.env_steps".to_string(), snap.env_steps.to_string());
    for (k, v) in extra {
        meta.insert(format!("trgail.{k}"), v.clone());
    }
    let bytes = safetensors::serialize(tensors.tensors(), Some(meta)).context("serialize policy file")?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("create {}", dir.display()))?;
    }
    let tmp = path.with_extension("safetensors.tmp");
    std::fs::write(&tmp, bytes).with_context(|| format!("write {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("write {}", path.display()))
}

/// Reads a policy file; returns the snapshot and the extra metadata (prefix stripped).
pub fn load(path: &Path, header: Header) -> anyhow::Result<(PolicySnapshot, BTreeMap<String, String>)> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read policy file {}", path.display()))?;
    from_bytes(bytes, path, header)
}

/// Parses the bytes of a policy file (`path` names it in errors), as [`load`] does.
pub fn from_bytes(bytes: Vec<u8>, path: &Path, header: Header) -> anyhow::Result<(PolicySnapshot, BTreeMap<String, String>)> {
    let (_, meta) = SafeTensors::read_metadata(&bytes)
        .map_err(|e| anyhow::anyhow!("{} is not a safetensors file: {e}", path.display()))?;
    let meta: BTreeMap<String, String> = meta.metadata().clone().unwrap_or_default().into_iter().collect();
    let get = |k: &str| {
        meta.get(&format!("trgail.{k}"))
            .with_context(|| format!("{} is not a trgail policy file (no trgail.{k} metadata)", path.display()))
    };
    if get("format")? != FORMAT {
        bail!("{}: unsupported policy file format {:?} (expected {FORMAT})", path.display(), get("format")?);
    }
    let snap = PolicySnapshot {
        header,
        version: get("version")?.parse().context("trgail.version")?,
        spec: serde_json::from_str(get("spec")?).context("trgail.spec")?,
        weights: bytes,
        obs_norm: serde_json::from_str(get("obs_norm")?).context("trgail.obs_norm")?,
        env_steps: get("env_steps")?.parse().context("trgail.env_steps")?,
    };
    let extra = meta
        .iter()
        .filter_map(|(k, v)| k.strip_prefix("trgail.").map(|k| (k.to_string(), v.clone())))
        .filter(|(k, _)| !matches!(k.as_str(), "format" | "spec" | "obs_norm" | "version" | "env_steps"))
        .collect();
    Ok((snap, extra))
}
