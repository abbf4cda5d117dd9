//! RL correctness of the method itself: on the same budget and seeds, TRGAIL (task reward +
//! GAIL's log D, one demonstration trajectory) beats PPO on the task reward alone.
//!
//! Budget: 1M env steps per run, Pusher, seeds 0 and 1, 2 actors × 8 envs (the defaults),
//! 4 runs of ~50 s each on 2 cores. Runs are not bit-for-bit repeatable (actors and learner
//! are asynchronous), so the thresholds leave room: the paper-grid runs of these settings
//! (`results/paper-table.md`) scored TRGAIL 75.7 / 69.5 and PPO 58.7 / 0.0 (seeds 0 / 1), a
//! run of this test TRGAIL 71.0 / 73.7 and PPO 69.5 / 38.2. PPO on the sparse task reward
//! finds the goal in some runs and not in others; TRGAIL did in all six.

mod common;

use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use trgail::commands::train::train_embedded;
use trgail::config::{Algo, TrainConfig};

fn score(algo: Algo, seed: u64) -> f64 {
    let dir = common::temp_dir(&format!("vs-{}-{seed}", algo.name()));
    let cfg = TrainConfig { algo, seed, trajectories: 1, eval_episodes: 20, record: false, ..TrainConfig::default() };
    let s = train_embedded(&cfg, &dir, None, false, Arc::new(AtomicBool::new(false))).unwrap();
    let score = s["best_eval"]["mean_score"].as_f64().unwrap();
    eprintln!("{algo} seed {seed}: {score:.1} ({:.0} s)", s["wall_s"].as_f64().unwrap_or(0.0));
    let _ = std::fs::remove_dir_all(&dir);
    score
}

#[test]
fn trgail_beats_ppo_on_the_task_reward_with_the_same_budget_and_seeds() {
    let seeds = [0, 1];
    let trgail: Vec<f64> = seeds.iter().map(|&s| score(Algo::Trgail, s)).collect();
    let ppo: Vec<f64> = seeds.iter().map(|&s| score(Algo::Ppo, s)).collect();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    eprintln!("trgail {trgail:?} (mean {:.1}), ppo {ppo:?} (mean {:.1})", mean(&trgail), mean(&ppo));
    assert!(mean(&trgail) > mean(&ppo), "TRGAIL {trgail:?} does not beat PPO {ppo:?}");
    assert!(trgail.iter().all(|&s| s >= 50.0), "TRGAIL learned the task in every seed: {trgail:?}");
}
