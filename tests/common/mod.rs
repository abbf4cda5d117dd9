//! Helpers shared by the end-to-end tests.
#![allow(dead_code)]

pub mod procs;

use std::path::PathBuf;
use std::process::{Command, Output};
use std::time::{Duration, Instant};

/// Runs the `trgail` binary with `args` (no backtraces) and returns its output.
pub fn trgail(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_trgail"))
        .args(args)
        .env_remove("RUST_BACKTRACE")
        .output()
        .expect("run trgail")
}

/// A fresh temporary directory for one test.
pub fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("trgail-e2e-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Polls `f` until it returns Some, or panics after `timeout`.
pub fn wait_for<T>(timeout: Duration, what: &str, mut f: impl FnMut() -> Option<T>) -> T {
    let start = Instant::now();
    loop {
        if let Some(v) = f() {
            return v;
        }
        assert!(start.elapsed() < timeout, "timed out after {timeout:?} waiting for {what}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// A small, fast training config (Pusher, PPO on the dense reward).
pub fn small_config(steps: u64) -> trgail::config::TrainConfig {
    trgail::config::TrainConfig {
        algo: trgail::config::Algo::Ppo,
        reward: trgail_learner::RewardKind::Dense,
        steps,
        actors: 1,
        envs_per_actor: 4,
        fragment_steps: 64,
        checkpoint_every: 2,
        eval_episodes: 2,
        max_policy_lag: 0,
        ..Default::default()
    }
}

/// The context of an in-process test run of `cfg` in `dir`: roles give up after 30 s without
/// input, and never on the learner (the test stops them).
pub fn context(cfg: &trgail::config::TrainConfig, dir: &std::path::Path) -> trgail::run::RunContext {
    let timeouts = trgail::run::Timeouts { idle: Duration::from_secs(30), learner: None };
    trgail::run::RunContext::new(cfg.clone(), dir, timeouts).expect("a valid test config")
}

/// The whole embedded training of `cfg` in `dir` (as `trgail train`), resumed from `resume`.
pub fn embedded(
    cfg: &trgail::config::TrainConfig,
    dir: &std::path::Path,
    resume: Option<&std::path::Path>,
) -> anyhow::Result<serde_json::Value> {
    let ctx = trgail::run::RunContext::new(cfg.clone(), dir, trgail::run::Timeouts::embedded())?;
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    trgail::run::embedded::train_embedded(&ctx, resume, false, stop)
}

/// A test actor: id `id`, seeded as the run's `index`-th actor, no backpressure.
pub fn placement(id: &str, index: usize) -> trgail::run::actor::ActorPlacement {
    trgail::run::actor::ActorPlacement { id: id.into(), index, backpressure: None, max_fragments: None }
}

/// Mean of metrics.csv text `csv`'s column `name` over the rows at or after `from` (0..1) of the run.
pub fn late_mean(csv: &str, name: &str, from: f64) -> f64 {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap_or_else(|| panic!("no column {n}"));
    let (steps, value) = (col("env_steps"), col(name));
    let rows: Vec<(f64, f64)> = lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[steps].parse().unwrap(), f[value].parse().unwrap_or(f64::NAN))
        })
        .collect();
    let end = rows.last().map_or(0.0, |r| r.0);
    let late: Vec<f64> = rows.iter().filter(|r| r.0 >= from * end && r.1.is_finite()).map(|r| r.1).collect();
    assert!(!late.is_empty(), "no {name} values in the last {:.0} % of the run", 100.0 * (1.0 - from));
    late.iter().sum::<f64>() / late.len() as f64
}
