//! Evaluating a policy snapshot: K episodes, fixed seeds, mean action by default.

use serde::Serialize;
use std::sync::Arc;
use trgail_actor::eval::{run_episodes, SnapshotPolicy};
use trgail_actor::TaskModel;
use trgail_nets::InferencePolicy;
use trgail_proto::PolicySnapshot;

/// Scores of an evaluation.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct EvalResult {
    /// Episodes run.
    pub episodes: usize,
    /// Mean episode score (steps with the task achieved, 0..100).
    pub mean_score: f64,
    /// Standard deviation of the episode scores.
    pub std_score: f64,
    /// Share of episodes with score > 0.
    pub success_rate: f64,
    /// Mean dense return.
    pub mean_return: f64,
    /// Every episode's score, in order.
    pub scores: Vec<u32>,
}

/// How to evaluate a policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EvalPlan {
    /// Episodes to run.
    pub episodes: usize,
    /// Seed of the resets (and of the action noise when `stochastic`).
    pub seed: u64,
    /// Sample actions instead of taking the mean.
    pub stochastic: bool,
    /// Environments side by side.
    pub envs: usize,
    /// Threads stepping them.
    pub threads: usize,
}

impl EvalPlan {
    /// `episodes` deterministic episodes from `seed`, 10 environments on 2 threads.
    pub fn deterministic(episodes: usize, seed: u64) -> EvalPlan {
        EvalPlan { episodes, seed, stochastic: false, envs: 10, threads: 2 }
    }
}

/// Runs `plan.episodes` episodes of `snap` on `tm`.
pub fn evaluate(tm: &Arc<TaskModel>, snap: &PolicySnapshot, plan: EvalPlan) -> anyhow::Result<EvalResult> {
    let policy = InferencePolicy::from_snapshot(snap)?;
    let mut policy = SnapshotPolicy::new(policy, !plan.stochastic, plan.seed);
    let eps = run_episodes(tm.clone(), &mut policy, plan.episodes, plan.envs, plan.threads, plan.seed)?;
    let n = eps.len().max(1) as f64;
    let scores: Vec<u32> = eps.iter().map(|e| e.score).collect();
    let mean = scores.iter().map(|&s| s as f64).sum::<f64>() / n;
    let var = scores.iter().map(|&s| (s as f64 - mean).powi(2)).sum::<f64>() / n;
    Ok(EvalResult {
        episodes: eps.len(),
        mean_score: mean,
        std_score: var.sqrt(),
        success_rate: scores.iter().filter(|&&s| s > 0).count() as f64 / n,
        mean_return: eps.iter().map(|e| e.ret).sum::<f64>() / n,
        scores,
    })
}
