//! The fuzz targets' committed inputs, replayed through the same entry points
//! (`trgail::fuzz`) without libFuzzer: every file under `fuzz/corpus/<target>/` and
//! `fuzz/regressions/<target>/` (inputs that once crashed) must run without a panic. The
//! fuzzing itself (`cargo fuzz run <target>`) runs outside CI; see fuzz/README.md.

use std::path::{Path, PathBuf};
use std::time::Instant;

fn inputs(dir: &Path) -> Vec<PathBuf> {
    let Ok(rd) = std::fs::read_dir(dir) else { return Vec::new() };
    let mut v: Vec<PathBuf> = rd.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.is_file()).collect();
    v.sort();
    v
}

#[test]
fn every_corpus_and_regression_input_runs_without_a_panic() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz");
    for (name, target) in trgail::fuzz::TARGETS {
        let t = Instant::now();
        let corpus = inputs(&root.join("corpus").join(name));
        let regressions = inputs(&root.join("regressions").join(name));
        assert!(!corpus.is_empty(), "no corpus committed for fuzz target {name}");
        for input in corpus.iter().chain(&regressions) {
            let data = std::fs::read(input).unwrap();
            let outcome = std::panic::catch_unwind(|| target(&data));
            assert!(outcome.is_ok(), "fuzz target {name} panicked on {}", input.display());
        }
        eprintln!("{name}: {} corpus + {} regression inputs in {:.1} s", corpus.len(), regressions.len(), t.elapsed().as_secs_f64());
    }
}

/// Writes the seed inputs of every corpus from the shipped files (run once, by hand:
/// `cargo test --release --test fuzz_corpora -- --ignored`); libFuzzer grows the corpora from
/// there and the grown corpora are committed.
#[test]
#[ignore]
fn write_seed_corpora() {
    use trgail_proto::{encode, EpisodeSummary, FragmentDims, Header, RolloutFragment};
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let corpus = repo.join("fuzz/corpus");
    let put = |target: &str, name: &str, bytes: &[u8]| {
        let dir = corpus.join(target);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join(format!("seed-{name}")), bytes).unwrap();
    };
    let policy = repo.join("data/experts/pusher.safetensors");
    put("policy_file", "pusher", &std::fs::read(&policy).unwrap());
    let (snap, _) = trgail::policy_file::load(&policy, Header::new("seed", "learner", 1)).unwrap();
    put("wire", "policy", &encode(&snap).unwrap());
    let demos = repo.join("data/demos/pusher.mcap");
    put("mcap_log", "pusher-demos", &std::fs::read(&demos).unwrap());
    let batches = trgail::demos::read(&demos).unwrap();
    put("wire", "expert", &encode(&batches[0]).unwrap());
    let mut rng = rand::rng();
    let dims = FragmentDims { n_envs: 2, steps: 3, obs_dim: 23, act_dim: 7 };
    put("wire", "fragment", &encode(&RolloutFragment::random(&mut rng, dims)).unwrap());
    let episode = EpisodeSummary {
        header: Header::new("seed", "actor-0", 3),
        policy_version: 2,
        env: 1,
        score: 40,
        ret: 12.5,
        task_return: 40.0,
        length: 100,
        success: true,
    };
    put("wire", "episode", &encode(&episode).unwrap());
    put("run_config", "compose", &std::fs::read(repo.join("deploy/compose.toml")).unwrap());
    put("run_config", "default", trgail::config::TrainConfig::default().to_toml().unwrap().as_bytes());
}
