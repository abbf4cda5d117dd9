//! Checkpoints: everything a [`Discriminator`] needs to continue training exactly where it
//! stopped, except its data, in one directory.
//!
//! ```text
//! <dir>/disc.safetensors       the network (disc.l0.weight, …, disc.logit.bias)
//! <dir>/optimizer.safetensors  Adam moments m.<var>, v.<var> of every variable above
//! <dir>/meta.json              format tag, config, version, Adam step count,
//!                              observation-normalizer state, batch-sampler rng position
//! ```
//!
//! Not saved: the expert set and the agent replay. The expert stream re-sends the
//! demonstrations to a restarted discriminator; the agent replay starts empty and refills from
//! the actors' fragments. The restored normalizer already holds the obs of all data seen
//! before, so re-sent demonstrations belong in [`Discriminator::add_expert_without_norm`]
//! (the service does this on a resumed discriminator).
//!
//! The batch sampler's rng is saved exactly (seed, stream, word position), not re-seeded, so
//! a restored discriminator given the same data draws the same batches and takes the same
//! steps, bit for bit. The normalizer's f64 state is written by serde_json as shortest
//! round-trip decimals and read back with its `float_roundtrip` parser, so it is exact too.
//!
//! Each file is written to `<name>.tmp` and renamed into place, `meta.json` last, so a crash
//! mid-save never leaves a torn file (though it may pair new weights with the previous
//! `meta.json`).

use std::path::Path;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use trgail_nets::checkpoint::{
    create_dir, read_meta, read_tensors, read_vars, write_json, write_tensors, write_vars,
};
use trgail_nets::{disc_tensors, CheckpointError, ObsNormalizer};
use trgail_proto::ObsNormState;

use crate::error::DiscError;
use crate::config::DiscConfig;
use crate::trainer::Discriminator;

/// Format tag of `meta.json`; a checkpoint of another format is refused.
/// Format 2 nests the hyper-parameters under `config.settings` (a `DiscSettings`).
pub const CHECKPOINT_FORMAT: &str = "trgail-discriminator-checkpoint/3";
/// The network's file in a checkpoint directory.
pub const CHECKPOINT_WEIGHTS: &str = "disc.safetensors";
/// The optimizer's file.
pub const CHECKPOINT_OPTIMIZER: &str = trgail_nets::checkpoint::OPTIMIZER_FILE;
/// The metadata file.
pub const CHECKPOINT_META: &str = trgail_nets::checkpoint::META_FILE;

/// The contents of `meta.json`.
#[derive(Debug, Serialize, Deserialize)]
struct Meta {
    format: String,
    config: DiscConfig,
    version: u64,
    adam_step: u64,
    obs_norm: ObsNormState,
    rng: RngState,
}

/// A `ChaCha8Rng`'s exact position.
#[derive(Debug, Serialize, Deserialize)]
struct RngState {
    seed: [u8; 32],
    stream: u64,
    /// The word position, a u128, as a decimal string.
    word_pos: String,
}

impl From<&ChaCha8Rng> for RngState {
    fn from(rng: &ChaCha8Rng) -> Self {
        Self {
            seed: rng.get_seed(),
            stream: rng.get_stream(),
            word_pos: rng.get_word_pos().to_string(),
        }
    }
}

impl RngState {
    /// The rng at this position, or why the position does not parse.
    fn restore(&self) -> Result<ChaCha8Rng, String> {
        let pos: u128 = self
            .word_pos
            .parse()
            .map_err(|e| format!("rng word_pos {:?}: {e}", self.word_pos))?;
        let mut rng = ChaCha8Rng::from_seed(self.seed);
        rng.set_stream(self.stream);
        rng.set_word_pos(pos);
        Ok(rng)
    }
}

impl Discriminator {
    /// Writes a checkpoint into `dir` (created if missing; an older checkpoint there is
    /// replaced). Expert and agent data are not saved (see the module docs).
    pub fn save_checkpoint(&self, dir: &Path) -> Result<(), DiscError> {
        create_dir(dir)?;
        write_vars(&dir.join(CHECKPOINT_WEIGHTS), &self.varmap)?;
        write_tensors(&dir.join(CHECKPOINT_OPTIMIZER), &self.adam.moments()?)?;
        let meta = Meta {
            format: CHECKPOINT_FORMAT.to_string(),
            config: self.config().clone(),
            version: self.version,
            adam_step: self.adam.step_count(),
            obs_norm: self.obs_norm.state().clone(),
            rng: (&self.rng).into(),
        };
        Ok(write_json(&dir.join(CHECKPOINT_META), &meta)?)
    }

    /// Restores a discriminator from a checkpoint directory: config, weights, Adam moments and
    /// step count, normalizer, version and the batch sampler's rng position. Its expert set
    /// and agent replay start empty. A missing, corrupt or inconsistent file is an error naming
    /// the file.
    pub fn load_checkpoint(dir: &Path) -> Result<Discriminator, DiscError> {
        let meta_path = dir.join(CHECKPOINT_META);
        let meta: Meta = read_meta(&meta_path, &CHECKPOINT_FORMAT)?;
        let corrupt = CheckpointError::corrupt(&meta_path);
        let mut d = Discriminator::new(meta.config).map_err(|e| corrupt(e.to_string()))?;

        let in_dim = d.net().in_dim();
        let expected = disc_tensors(in_dim, &d.config().settings.hidden);
        read_vars(&mut d.varmap, &dir.join(CHECKPOINT_WEIGHTS), &expected)?;
        let moments = read_tensors(&dir.join(CHECKPOINT_OPTIMIZER), &d.adam.moment_names())?;
        // Also re-reads the variables just restored.
        d.adam.restore(&moments, meta.adam_step)?;

        d.obs_norm = ObsNormalizer::from_state(meta.obs_norm, d.net().obs_dim() as u32)
            .map_err(|e| corrupt(format!("observation normalizer: {e}")))?;
        d.rng = meta.rng.restore().map_err(&corrupt)?;
        d.version = meta.version;
        Ok(d)
    }
}
