//! Helpers shared by the end-to-end tests.
#![allow(dead_code)]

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
