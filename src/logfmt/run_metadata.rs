//! [`RunMetadata`]: the `trgail.run` metadata record of a log.

use trgail_proto::PROTOCOL_VERSION;

/// Name of the MCAP metadata record that describes the run a log recorded.
pub const RUN_METADATA: &str = "trgail.run";

/// What a log says about its run (the [`RUN_METADATA`] record), so a log copied alone can
/// still be re-scored: the task, the model's SHA-256, the algorithm and the whole run config.
#[derive(Debug, Clone, PartialEq)]
pub struct RunMetadata {
    /// Task name.
    pub task: String,
    /// Algorithm name.
    pub algo: String,
    /// The MJCF file the run loaded, or `None` for the embedded model.
    pub model: Option<String>,
    /// SHA-256 (hex) of the model's MJCF text.
    pub model_sha256: String,
    /// The run config as TOML.
    pub config: String,
}

impl RunMetadata {
    /// The metadata of a run of `cfg` (reads the model file, if any, to hash it).
    pub fn of(cfg: &crate::config::TrainConfig) -> anyhow::Result<RunMetadata> {
        let task: trgail_actor::Task = cfg.task.parse()?;
        Ok(RunMetadata {
            task: cfg.task.clone(),
            algo: cfg.algo.name().to_string(),
            model: cfg.model.as_ref().map(|p| p.display().to_string()),
            model_sha256: model_sha256(task, cfg.model.as_deref())?,
            config: cfg.to_toml()?,
        })
    }

    /// The record's key-value pairs.
    pub fn to_map(&self) -> std::collections::BTreeMap<String, String> {
        let mut m = std::collections::BTreeMap::from([
            ("task".to_string(), self.task.clone()),
            ("algo".to_string(), self.algo.clone()),
            ("model_sha256".to_string(), self.model_sha256.clone()),
            ("config".to_string(), self.config.clone()),
            ("protocol_version".to_string(), PROTOCOL_VERSION.to_string()),
            ("trgail_version".to_string(), env!("CARGO_PKG_VERSION").to_string()),
        ]);
        if let Some(model) = &self.model {
            m.insert("model".to_string(), model.clone());
        }
        m
    }

    /// Reads a record's pairs back; a missing key is an error naming it.
    pub fn from_map(m: &std::collections::BTreeMap<String, String>) -> anyhow::Result<RunMetadata> {
        let get = |k: &str| {
            m.get(k).cloned().ok_or_else(|| anyhow::anyhow!("the {RUN_METADATA} metadata has no {k:?}"))
        };
        Ok(RunMetadata {
            task: get("task")?,
            algo: get("algo")?,
            model: m.get("model").cloned(),
            model_sha256: get("model_sha256")?,
            config: get("config")?,
        })
    }

    /// The run config, parsed (unknown keys are errors, as in a config file).
    pub fn train_config(&self) -> anyhow::Result<crate::config::TrainConfig> {
        toml::from_str(&self.config).map_err(|e| anyhow::anyhow!("the log's run config: {}", e.message().trim()))
    }
}

/// SHA-256 (hex) of the MJCF text of `task`'s model: the file `model`, or the embedded one.
pub fn model_sha256(task: trgail_actor::Task, model: Option<&std::path::Path>) -> anyhow::Result<String> {
    use sha2::Digest;
    let bytes = match model {
        Some(p) => std::fs::read(p).map_err(|e| anyhow::anyhow!("cannot read the model {}: {e}", p.display()))?,
        None => task.embedded_xml().as_bytes().to_vec(),
    };
    Ok(sha2::Sha256::digest(&bytes).iter().map(|b| format!("{b:02x}")).collect())
}
