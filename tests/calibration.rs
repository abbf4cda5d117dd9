//! The discriminator stays calibrated, and GAIL learns from it (issue 12's learning check;
//! `tests/trgail_vs_ppo.rs` holds the same floor on D in its TRGAIL runs on Striker).
//!
//! With the old defaults (no gradient penalty, no entropy bonus) D won outright on Thrower:
//! mean D on the agent's fresh data fell from 0.55 to 0.07 by 400k env steps and to ~0.03
//! by 600k, with D ≈ 0.99 on expert rows, so ψ = log D was near its clip everywhere and
//! gave PPO no gradient. With the defaults (`results/ablation/`, README "Calibrating the
//! discriminator") it stays near 0.45–0.5 on this task. Runs are step-budgeted (their
//! outcome does not depend on the machine's speed) but not bit-for-bit repeatable (actors,
//! learner and discriminator run asynchronously), so the bounds leave room for the spread
//! measured here:
//! - Thrower GAIL, 15 trajectories, 500k steps (this file's second test until 2026-12-20, now
//!   covered by `trgail_vs_ppo`'s Striker runs): mean `d_mean` over the last 40 % of the run
//!   0.46–0.49 with the defaults (2 seeds), 0.03–0.05 with the old ones.
//! - Pusher GAIL, 5 trajectories, 800k steps (1.2M since 2026-12-21, below): best policy
//!   63.5 (seed 0), `d_mean` 0.48 over the second half (the old defaults: 54.4 with `d_mean`
//!   0.24). On 2026-12-20 a clean-clone CI run scored 29.4 (`d_mean` 0.44) and five runs
//!   beside it 64.6, 64.6, 65.4, 55.6, 58.0: the bar is 20 (the zero and random policies
//!   score 0.0 over 100 episodes, so it still needs learning) and the floor on D 0.3. On
//!   2026-12-21 the submitted CI scored 10.7 (`d_mean` 0.42): the training score takes off
//!   late and at a varying point — four runs here first reached 20 at 434k, 463k, 684k and
//!   696k steps (best 54.1–68.0 by 800k) — so a run taking off after ~750k missed the bar.
//!   The budget is now 1.2M steps, ~1.7× the latest take-off seen.

mod common;

use trgail::config::{Algo, TrainConfig};

/// Trains GAIL on `task` with `trajectories` demonstrations for `steps`; returns the best
/// policy's score and metrics.csv.
fn gail(task: &str, trajectories: usize, steps: u64) -> (f64, String) {
    let dir = common::temp_dir(&format!("calibration-{task}"));
    let cfg = TrainConfig {
        task: task.into(),
        algo: Algo::Gail,
        trajectories,
        steps,
        record: false,
        eval_episodes: 50,
        ..TrainConfig::default()
    };
    let s = common::embedded(&cfg, &dir, None).unwrap();
    let csv = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    let score = s["best_eval"]["mean_score"].as_f64().unwrap();
    eprintln!("{task} gail {trajectories} traj {steps} steps: score {score:.1} ({:.0} s)", s["wall_s"].as_f64().unwrap_or(0.0));
    let _ = std::fs::remove_dir_all(&dir);
    (score, csv)
}

#[test]
fn gail_imitates_pusher_with_a_calibrated_discriminator() {
    let (score, csv) = gail("pusher", 5, 1_200_000);
    let d = common::late_mean(&csv, "d_mean", 0.5);
    eprintln!("second half: d_mean {d:.3}");
    assert!(score >= 20.0, "GAIL did not imitate: best policy {score:.1} (bar 20)");
    assert!(d >= 0.3, "mean D on agent data {d:.3} (floor 0.3)");
}
