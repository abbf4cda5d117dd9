//! The shipped experts and demonstrations: `trgail eval` scores an expert,
//! `trgail expert record` writes demos that read back, and bad policy or
//! demo files give clear errors.

mod common;

use common::trgail;

use std::path::Path;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn shipped_pusher_expert_scores_and_its_demos_read_back() {
    let expert = root().join("data/experts/pusher.safetensors");
    let out = trgail(&["eval", "--policy", expert.to_str().unwrap(), "--task", "pusher", "--episodes", "20", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for k in ["mean_score", "std_score", "success_rate", "mean_return"] {
        assert!(v[k].is_number(), "{k} missing: {v}");
    }
    assert!(v["mean_score"].as_f64().unwrap() >= 65.0, "{v}");
    let demos = trgail::demos::read(&root().join("data/demos/pusher.mcap")).unwrap();
    assert_eq!(demos.len(), 15);
    for d in &demos {
        assert_eq!((d.task.as_str(), d.steps, d.obs_dim, d.act_dim), ("pusher", 100, 23, 7));
        assert_eq!(d.episode_scores[0] as f32, d.task_reward.iter().sum::<f32>());
        assert!(d.expert_score >= 65.0);
    }
}

/// `trgail expert record --policy data/experts/<expert>.safetensors --task T --episodes K
/// [flags] --out OUT`.
fn record(expert: &str, task: &str, episodes: &str, flags: &[&str], out: &Path) -> std::process::Output {
    let policy = root().join(format!("data/experts/{expert}.safetensors"));
    let mut args = vec!["expert", "record", "--policy", policy.to_str().unwrap(), "--task", task, "--episodes", episodes];
    args.extend_from_slice(flags);
    args.extend(["--out", out.to_str().unwrap()]);
    trgail(&args)
}

#[test]
fn expert_record_writes_readable_demos() {
    let dir = common::temp_dir("record");
    let out_path = dir.join("d.mcap");
    let out = record("pusher", "pusher", "3", &[], &out_path);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let demos = trgail::demos::read(&out_path).unwrap();
    assert_eq!(demos.len(), 3);
    // Deterministic: recording again with the same seed gives the same trajectories.
    let again = dir.join("e.mcap");
    record("pusher", "pusher", "3", &[], &again);
    let b = trgail::demos::read(&again).unwrap();
    for (x, y) in demos.iter().zip(&b) {
        assert_eq!((&x.obs, &x.action), (&y.obs, &y.action));
    }
}

#[test]
fn successes_only_discards_failed_episodes() {
    // The Striker expert's sampled actions miss some strikes (2 of the shipped 15 score 0);
    // with --successes-only every kept episode achieved the task, and the misses are counted.
    let dir = common::temp_dir("successes");
    let out_path = dir.join("s.mcap");
    let out = record("striker", "striker", "12", &["--stochastic", "--successes-only"], &out_path);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let demos = trgail::demos::read(&out_path).unwrap();
    assert_eq!(demos.len(), 12);
    assert!(demos.iter().all(|d| d.episode_scores[0] > 0), "{v}");
    assert!(v["discarded"].as_u64().is_some(), "{v}");
    // An expert that never achieves the task: a clear error after 20 × --episodes draws.
    let zero = record("striker", "thrower", "1", &["--successes-only"], &dir.join("z.mcap"));
    let err = String::from_utf8_lossy(&zero.stderr);
    assert!(!zero.status.success() && err.contains("--successes-only: 0 of 20"), "{err}");
}

#[test]
fn std_scale_quiets_the_sampled_actions() {
    // Same seed: every episode's first observation and the expert's noise draw are the same,
    // so at step 0 a scaled sample sits at `mean + F · (sample − mean)`.
    let dir = common::temp_dir("stdscale");
    let first_actions = |flags: &[&str], name: &str| {
        let path = dir.join(name);
        let out = record("thrower", "thrower", "2", flags, &path);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let demos = trgail::demos::read(&path).unwrap();
        demos.iter().map(|d| (d.obs[..23].to_vec(), d.action[..7].to_vec())).collect::<Vec<_>>()
    };
    let mean = first_actions(&[], "mean.mcap");
    let full = first_actions(&["--stochastic"], "full.mcap");
    let quiet = first_actions(&["--stochastic", "--std-scale", "0.25"], "quiet.mcap");
    for ((m, f), q) in mean.iter().zip(&full).zip(&quiet) {
        assert_eq!((&m.0, &f.0), (&q.0, &q.0), "same first observation");
        for j in 0..7 {
            let want = m.1[j] + 0.25 * (f.1[j] - m.1[j]);
            assert!((q.1[j] - want).abs() < 1e-5, "joint {j}: {} against {want}", q.1[j]);
        }
        assert_ne!(f.1, m.1, "--stochastic samples");
    }
    for (flags, needle) in [
        (&["--stochastic", "--std-scale", "0"][..], "std scale 0"),
        (&["--std-scale", "0.5"][..], "--stochastic"),
    ] {
        let out = record("thrower", "thrower", "1", flags, &dir.join("bad.mcap"));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains(needle) && !err.contains("panicked"), "{err}");
    }
}

#[test]
fn bad_policy_and_demo_files_give_clear_errors() {
    let dir = common::temp_dir("badfiles");
    let junk = dir.join("junk.safetensors");
    std::fs::write(&junk, b"not safetensors").unwrap();
    for (path, needle) in [(junk.to_str().unwrap(), "junk.safetensors"), ("/no/such/policy.safetensors", "/no/such/policy.safetensors")] {
        let out = trgail(&["eval", "--policy", path, "--task", "pusher", "--episodes", "1"]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.starts_with("error:") && err.contains(needle), "{err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    assert!(trgail::demos::read(&junk).is_err());
    let empty = dir.join("empty.mcap");
    trgail::demos::write(&empty, "x", &[]).unwrap();
    let e = trgail::demos::read(&empty).unwrap_err().to_string();
    assert!(e.contains("no expert demonstrations"), "{e}");
}
