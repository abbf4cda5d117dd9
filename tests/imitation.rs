//! End to end: the learner, the discriminator and the expert stream exchange snapshots and
//! batches over real zenoh sessions on loopback; a late-joining discriminator still gets all
//! the expert data; the embedded `train` runs every algorithm; bad demonstration files are
//! refused with clear errors.

mod common;

use common::{context, embedded, placement, small_config, temp_dir, trgail};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;
use trgail::config::Algo;
use trgail::run::spawn;
use trgail::transport::{free_port, ZenohArgs};

/// A small TRGAIL config on the task reward.
fn trgail_config(steps: u64, trajectories: usize) -> trgail::config::TrainConfig {
    trgail::config::TrainConfig {
        algo: Algo::Trgail,
        reward: trgail_learner::RewardKind::Task,
        trajectories,
        ..small_config(steps)
    }
}

/// Column `name` of a metrics.csv, one string per row.
fn column(csv: &str, name: &str) -> Vec<String> {
    let mut lines = csv.lines();
    let col = lines.next().unwrap().split(',').position(|h| h == name).unwrap_or_else(|| panic!("no column {name}"));
    lines.map(|l| l.split(',').nth(col).unwrap_or_default().to_string()).collect()
}

#[test]
fn learner_discriminator_and_expert_stream_exchange_over_zenoh_with_a_late_discriminator() {
    let dir = temp_dir("imitation-roles");
    let port = free_port().unwrap();
    let run = "imitation";
    let cfg = trgail_config(4096, 3);
    let stop = Arc::new(AtomicBool::new(false));
    let ctx = context(&cfg, &dir);
    let peer = || ZenohArgs::loopback(run, None, Some(port));
    let learner = ctx.learner(&ZenohArgs::loopback(run, Some(port), None), None, false).unwrap();
    let learner = spawn("learner", learner, Arc::new(AtomicBool::new(false))).unwrap();
    // The expert stream publishes its three trajectories before any discriminator exists.
    let expert = ctx.expert_stream(&peer()).unwrap();
    assert_eq!(expert.trajectories(), 3);
    let expert = spawn("expert", expert, stop.clone()).unwrap();
    std::thread::sleep(Duration::from_millis(800));
    // The late joiner.
    let disc = spawn("disc", ctx.discriminator(&peer(), None).unwrap(), stop.clone()).unwrap();
    let actor = spawn("actor-0", ctx.actor(&peer(), placement("actor-0", 3)).unwrap(), stop.clone()).unwrap();
    let summary = learner.join().unwrap();
    stop.store(true, Ordering::Relaxed);
    actor.join().unwrap();
    expert.join().unwrap();
    let disc = disc.join().unwrap();
    eprintln!("learner {summary}\ndiscriminator {disc}");
    // All three trajectories (100 steps each) reached the late joiner, once each.
    assert_eq!(disc["expert_rows"].as_u64(), Some(300), "{disc}");
    assert!(disc["train_steps"].as_u64().unwrap() > 0, "{disc}");
    assert!(summary["env_steps"].as_u64().unwrap() >= 4096, "{summary}");
    // Every update used a discriminator snapshot and logged both reward parts.
    let csv = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    let versions = column(&csv, "disc_version");
    assert!(!versions.is_empty() && versions.iter().all(|v| v.parse::<u64>().is_ok()), "{csv}");
    let il: Vec<f64> = column(&csv, "r_il").iter().map(|v| v.parse().unwrap()).collect();
    assert!(il.iter().all(|&v| v < 0.0), "log D of agent data is negative: {il:?}");
    // The discriminator's own view is in every row once it has reported: accuracies and mean
    // D within [0, 1], its learning rate the configured one, and ψ's clip share a fraction.
    let number = |name: &str| -> Vec<f64> { column(&csv, name).iter().map(|v| v.parse().unwrap()).collect() };
    for name in ["d_acc_agent", "d_acc_expert", "d_agent", "d_expert", "psi_clip_frac"] {
        let values = number(name);
        assert!(values.iter().all(|v| (0.0..=1.0).contains(v)), "{name}: {values:?}\n{csv}");
    }
    assert!(number("d_loss").iter().all(|v| v.is_finite() && *v > 0.0), "{csv}");
    assert!(number("d_lr").iter().all(|&v| (v - cfg.disc.lr).abs() < 1e-9), "{csv}");
    let svg = std::fs::read_to_string(dir.join("curve.svg")).unwrap();
    assert!(svg.contains("discriminator: mean D"), "curve.svg has no D panel");
    // The discriminator checkpointed.
    assert!(dir.join("disc").join("latest").is_dir());
}

#[test]
fn embedded_train_runs_every_algorithm() {
    for algo in Algo::ALL {
        let dir = temp_dir(&format!("algo-{}", algo.name().replace('+', "-")));
        let mut cfg = trgail_config(2048, 2);
        cfg.algo = algo;
        cfg.bc.steps = 100;
        cfg.record = false;
        let s = embedded(&cfg, &dir, None)
            .unwrap_or_else(|e| panic!("{algo}: {e:#}"));
        assert_eq!(s["algo"], algo.name(), "{s}");
        assert!(s["final_eval"]["mean_score"].is_number(), "{algo}: {s}");
        assert_eq!(s.get("discriminator").is_some(), algo.uses_discriminator(), "{algo}: {s}");
        let csv = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
        if algo == Algo::Bc {
            // BC only: the actors evaluate each round's policy; the learner never runs PPO.
            assert!(column(&csv, "policy_loss").iter().all(|v| v == "NaN"), "{csv}");
            assert!(column(&csv, "bc_nll").iter().all(|v| v.parse::<f64>().is_ok_and(f64::is_finite)), "{csv}");
        }
        assert!(dir.join("curve.svg").is_file());
    }
}

#[test]
fn bad_demonstrations_are_refused_with_clear_errors() {
    let dir = temp_dir("bad-demos");
    let pusher = concat!(env!("CARGO_MANIFEST_DIR"), "/data/demos/pusher.mcap");
    let cases: [(&[&str], &str); 3] = [
        (&["expert-stream", "--task", "striker", "--demos", pusher, "--seconds", "1"], "holds pusher demonstrations"),
        (&["expert-stream", "--task", "pusher", "--trajectories", "16", "--seconds", "1"], "16 were asked for"),
        (&["expert-stream", "--demos", "/no/such/demos.mcap", "--seconds", "1"], "/no/such/demos.mcap"),
    ];
    for (args, want) in cases {
        let out = trgail(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} succeeded");
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    // Not an MCAP file.
    let junk = dir.join("junk.mcap");
    std::fs::write(&junk, b"not mcap at all").unwrap();
    let out = trgail(&["train", "--demos", junk.to_str().unwrap(), "--steps", "512", "--no-progress", "--no-record"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("not an MCAP file"), "{err}");
    // A demonstrations file written by another protocol version.
    let demo = trgail::demos::load(None, trgail::demos::DemoSet::Mean, trgail_actor::Task::Pusher, 1).unwrap().remove(0);
    let mut bytes = trgail_proto::encode(&demo).unwrap();
    bytes[4..6].copy_from_slice(&(trgail_proto::PROTOCOL_VERSION + 1).to_le_bytes());
    let future = dir.join("future.mcap");
    let mut w = trgail::record::LogWriter::create(&future).unwrap();
    w.write_sample("trgail/demos/expert", &bytes, 1).unwrap();
    w.finish().unwrap();
    let out = trgail(&["expert-stream", "--demos", future.to_str().unwrap(), "--seconds", "1"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("version"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

/// `demo_starts = 1`: every actor episode of a recorded Thrower GAIL run starts with its goal
/// where one of the demonstrations had it (the goal box stays put unless the ball knocks it).
#[test]
fn demo_starts_put_the_actors_goals_where_the_demonstrations_had_them() {
    use trgail::record::LogReader;
    use trgail_proto::{decode, RolloutFragment};
    let dir = temp_dir("demo-starts");
    let mut cfg = trgail_config(4096, 2);
    cfg.task = "thrower".into();
    cfg.algo = Algo::Gail;
    cfg.demo_starts = 1.0;
    cfg.record = true;
    cfg.eval_episodes = 2;
    let ctx = trgail::run::RunContext::new(cfg.clone(), &dir, trgail::run::Timeouts::embedded()).unwrap();
    let goals: Vec<[f32; 2]> = ctx.demos().unwrap().iter().map(|d| [d.obs[20], d.obs[21]]).collect();
    assert_eq!(goals.len(), 2);
    let pool = ctx.start_pool().unwrap().expect("a start pool");
    assert_eq!(pool.draws().len(), 2);
    embedded(&cfg, &dir, None).unwrap();
    let (msgs, _) = LogReader::open(&dir.join("log.mcap")).unwrap().read_all();
    let (mut rows, mut at_demo_goal) = (0usize, 0usize);
    for m in msgs.iter().filter(|m| m.topic.contains("/rollout/")) {
        let f: RolloutFragment = decode(&m.data).unwrap();
        for o in f.obs.chunks_exact(23) {
            rows += 1;
            at_demo_goal += goals.iter().any(|g| (g[0] - o[20]).abs() < 1e-4 && (g[1] - o[21]).abs() < 1e-4) as usize;
        }
    }
    assert!(rows >= 4096, "{rows} rows");
    assert!(at_demo_goal as f64 >= 0.9 * rows as f64, "{at_demo_goal} of {rows} rows have a demonstration's goal");
}

/// `disc.inputs = "obs"`: a recorded GAIL run's discriminator snapshots read the observation
/// alone (a first layer 23 wide), the learner scores with them (D's mean on its batches is in
/// metrics.csv) and the snapshots still carry the task's action width and range.
#[test]
fn a_discriminator_of_the_observation_alone_runs_end_to_end() {
    use trgail::record::LogReader;
    use trgail_nets::DiscScorer;
    use trgail_proto::{decode, DiscriminatorSnapshot};
    let dir = temp_dir("disc-obs-only");
    let mut cfg = trgail_config(8192, 2);
    cfg.algo = Algo::Gail;
    cfg.disc.inputs = trgail_discriminator::DiscInputs::Obs;
    cfg.record = true;
    cfg.eval_episodes = 2;
    embedded(&cfg, &dir, None).unwrap();
    let (msgs, _) = LogReader::open(&dir.join("log.mcap")).unwrap().read_all();
    let snaps: Vec<DiscriminatorSnapshot> =
        msgs.iter().filter(|m| m.topic.ends_with("/disc")).map(|m| decode(&m.data).unwrap()).collect();
    assert!(!snaps.is_empty(), "no discriminator snapshot recorded");
    for snap in &snaps {
        assert_eq!((snap.obs_dim, snap.act_dim), (23, 7));
        assert!(!DiscScorer::from_snapshot(snap).unwrap().uses_action());
    }
    let csv = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    let d: Vec<f64> = column(&csv, "d_mean").iter().filter_map(|v| v.parse().ok()).filter(|v: &f64| v.is_finite()).collect();
    assert!(!d.is_empty() && d.iter().all(|v| (0.0..=1.0).contains(v)), "d_mean {d:?}");
}
