//! End-to-end test of `trgail experiment paper`: a tiny real grid (real MuJoCo, real
//! zenoh sessions) with per-task budgets, its table and JSON, resuming from the finished
//! cells, and refusing to overwrite cells made with another budget.

mod common;

use common::{small_config, temp_dir, trgail};
use serde_json::Value;

#[test]
fn experiment_paper_runs_per_task_budgets_resumes_and_refuses_stale_cells() {
    let dir = temp_dir("experiment");
    let config = dir.join("small.toml");
    std::fs::write(&config, toml::to_string(&small_config(1024)).unwrap()).unwrap();
    let out = dir.join("grid");
    let (config, out_s) = (config.to_str().unwrap(), out.to_str().unwrap());
    let grid = |steps: &str| {
        trgail(&[
            "experiment", "paper", "--config", config, "--tasks", "pusher,striker", "--trajectories", "1",
            "--algos", "ppo,bc", "--seeds", "1", "--steps", steps, "--eval-episodes", "2", "--out", out_s,
        ])
    };

    let first = grid("1024,striker=512");
    let err = String::from_utf8_lossy(&first.stderr);
    assert!(first.status.success(), "{err}");
    let cells: Vec<Value> = serde_json::from_slice(&std::fs::read(out.join("paper-table.json")).unwrap()).unwrap();
    assert_eq!(cells.len(), 4, "{cells:?}");
    for c in &cells {
        let want = if c["task"] == "striker" { 512 } else { 1024 };
        assert_eq!(c["config"]["steps"], want, "{c}");
        assert!(c["env_steps"].as_u64().unwrap() >= want, "{c}");
        let score = c["score"].as_f64().unwrap();
        assert!((0.0..=100.0).contains(&score), "{c}");
        for k in ["algo", "trajectories", "seed", "wall_s"] {
            assert!(!c[k].is_null(), "{k}: {c}");
        }
    }
    let md = std::fs::read_to_string(out.join("paper-table.md")).unwrap();
    assert!(md.contains("Budget per task (env steps per run): pusher 1024, striker 512 · seeds 0"), "{md}");
    assert!(md.contains("## Striker\n\nBudget 512 env steps per run."), "{md}");
    assert!(!md.contains("Note:"), "{md}");

    // The same command again trains nothing: every cell is cached.
    let again = grid("1024,striker=512");
    let err = String::from_utf8_lossy(&again.stderr);
    assert!(again.status.success(), "{err}");
    assert_eq!(err.matches("cached (score").count(), 4, "{err}");

    // Another budget for striker would overwrite its finished runs: refused before training.
    let stale = grid("1024");
    let err = String::from_utf8_lossy(&stale.stderr);
    assert!(!stale.status.success(), "{err}");
    let first_line = err.lines().next().unwrap_or("");
    assert!(first_line.starts_with("error:") && first_line.contains("other settings"), "{err}");
    assert!(err.contains("striker") && err.contains("steps"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
