//! The entry points of the fuzz targets in `fuzz/` (`cargo fuzz run <target>`), shared with
//! `tests/fuzz_corpora.rs`, which replays every committed corpus input through them. Each
//! takes arbitrary bytes and must return (an error is fine) without panicking, hanging or
//! allocating beyond what the input can justify.

use crate::config::TrainConfig;
use crate::record::LogReader;
use rand::SeedableRng;
use std::path::Path;
use trgail_nets::{DiscScorer, InferencePolicy};
use trgail_proto::{
    decode, decode_any, AnyMessage, DiscriminatorSnapshot, EpisodeSummary, ExpertBatch, Header, PolicySnapshot,
    RolloutFragment,
};

/// A fuzz target's entry point: arbitrary bytes in, nothing out, no panic.
pub type Target = fn(&[u8]);

/// The fuzz targets, by name (the files under `fuzz/fuzz_targets/` and `fuzz/corpus/`).
pub const TARGETS: [(&str, Target); 4] =
    [("wire", wire), ("mcap_log", mcap_log), ("run_config", run_config), ("policy_file", policy_file)];

/// Every wire decoder on `data`; a decoded snapshot is also loaded as a network and run, as an
/// actor or the learner would.
pub fn wire(data: &[u8]) {
    if let Ok(m) = decode_any(data) {
        use_message(&m);
    }
    let _ = decode::<RolloutFragment>(data);
    let _ = decode::<EpisodeSummary>(data);
    let _ = decode::<PolicySnapshot>(data);
    let _ = decode::<ExpertBatch>(data);
    let _ = decode::<DiscriminatorSnapshot>(data);
}

/// What a consumer does with a decoded message that could still fail: load its networks.
fn use_message(m: &AnyMessage) {
    match m {
        AnyMessage::PolicySnapshot(s) => run_policy(s),
        AnyMessage::DiscriminatorSnapshot(s) => {
            let _ = DiscScorer::from_snapshot(s);
        }
        _ => {}
    }
}

/// Loads a policy snapshot and acts once on a zero observation.
fn run_policy(s: &PolicySnapshot) {
    let Ok(p) = InferencePolicy::from_snapshot(s) else { return };
    let (od, ad) = (s.spec.obs_dim as usize, s.spec.act_dim as usize);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let (mut actions, mut logp) = (vec![0.0; ad], vec![0.0; 1]);
    let _ = p.act(&vec![0.0; od], true, &mut rng, &mut actions, &mut logp);
}

/// The MCAP reader on `data` as a log file: every message scanned and decoded, the run
/// metadata read.
pub fn mcap_log(data: &[u8]) {
    let Ok(reader) = LogReader::from_bytes(Path::new("fuzz.mcap"), data.to_vec()) else { return };
    let _ = reader.metadata(crate::logfmt::RUN_METADATA);
    reader.scan(|m| {
        if let Ok(msg) = decode_any(m.data) {
            use_message(&msg);
        }
    });
}

/// The run-config parser and its validation on `data` as TOML, alone and layered on the
/// task defaults of its task and algorithm (how a run loads it).
pub fn run_config(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(cfg) = TrainConfig::from_toml(text, "fuzz.toml") {
        let _ = cfg.validate();
    }
    if let Ok(cfg) = TrainConfig::layered_toml(text, "fuzz.toml", None, None, None) {
        let _ = cfg.validate();
    }
}

/// The policy-file loader (safetensors + trgail metadata) on `data`, then the policy run.
pub fn policy_file(data: &[u8]) {
    let header = Header::new("fuzz", "fuzz", 0);
    if let Ok((snap, _)) = crate::policy_file::from_bytes(data.to_vec(), Path::new("fuzz.safetensors"), header) {
        run_policy(&snap);
    }
}
