//! The roles over real zenoh sessions on loopback: two processes exchanging
//! snapshots and fragments, a late-joining actor, `--resume`, and bad
//! fragments rejected and counted while training goes on.

mod common;

use common::{context, embedded, placement, small_config, temp_dir, wait_for};
use std::process::{Command, Stdio};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Duration;
use trgail::run::spawn;
use trgail::transport::{actor_links, free_port, Bus, LearnerLink, ZenohArgs};
use trgail_actor::PolicySource;
use trgail_learner::{LearnerIo, Ppo, PpoConfig};
use trgail_proto::NetSpec;
use trgail_proto::{Header, RolloutFragment, MAGIC, PROTOCOL_VERSION};

fn read_json(p: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))).unwrap()
}

#[test]
fn learner_and_actor_processes_train_over_zenoh() {
    let dir = temp_dir("two-proc");
    let port = free_port().unwrap().to_string();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let bin = env!("CARGO_BIN_EXE_trgail");
    let mut learner = Command::new(bin)
        .args(["learner", "--listen", &endpoint, "--run", "twoproc", "--task", "pusher", "--algo", "ppo", "--steps", "3072"])
        .args(["--steps-per-update", "512", "--eval-episodes", "3", "--max-policy-lag", "1", "--idle-timeout", "30"])
        .arg("--run-dir")
        .arg(&dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let actor = Command::new(bin)
        .args(["actor", "--connect", &endpoint, "--run", "twoproc", "--task", "pusher", "--id", "a1"])
        .args(["--envs", "4", "--fragment-steps", "32", "--learner-timeout", "2"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let out = wait_for(Duration::from_secs(120), "the learner to finish", || learner.try_wait().unwrap());
    let aout = actor.wait_with_output().unwrap();
    let lerr = {
        use std::io::Read;
        let mut s = String::new();
        learner.stderr.take().unwrap().read_to_string(&mut s).unwrap();
        s
    };
    assert!(out.success(), "learner failed: {lerr}");
    assert!(aout.status.success(), "actor failed: {}", String::from_utf8_lossy(&aout.stderr));
    let s = read_json(&dir.join("summary.json"));
    assert!(s["env_steps"].as_u64().unwrap() >= 3072, "{s}");
    // One update per 512 samples: every update published a snapshot the actor used.
    assert!(s["version"].as_u64().unwrap() >= 6, "{s}");
    assert!(s["final_score"].is_number() && s["best_score"].is_number());
    // The learner saw the actor's liveliness token.
    assert_eq!(s["actors_seen"], serde_json::json!(["a1"]), "{s}");
    let stats: serde_json::Value = serde_json::from_slice(&aout.stdout).unwrap();
    assert!(stats["fragments"].as_u64().unwrap() >= 24, "{stats}");
    assert_eq!(stats["bad_snapshots"], 0);
    for f in ["config.toml", "metrics.csv", "curve.svg", "checkpoints/final.safetensors", "checkpoints/latest/meta.json"] {
        assert!(dir.join(f).exists(), "missing {f}");
    }
}

#[test]
fn late_joining_actor_gets_the_current_policy_at_once() {
    let port = free_port().unwrap();
    let learner_bus = Arc::new(Bus::open(&ZenohArgs::loopback("late", Some(port), None), "learner").unwrap());
    let mut link = LearnerLink::new(learner_bus.clone(), Box::new(|_, _| {})).unwrap();
    let ppo = Ppo::new(PpoConfig::default(), NetSpec { obs_dim: 23, act_dim: 7, ..NetSpec::default() }).unwrap();
    for v in [3, 7] {
        let mut snap = ppo.snapshot(learner_bus.header()).unwrap();
        snap.version = v;
        link.publish_snapshot(snap).unwrap();
    }
    // The actor joins after both snapshots were published: it must not wait for the next one.
    let actor_bus = Arc::new(Bus::open(&ZenohArgs::loopback("late", None, Some(port)), "actor-late").unwrap());
    let (mut inbox, _outbox) = actor_links(actor_bus).unwrap();
    let snap = wait_for(Duration::from_secs(10), "the current snapshot", || inbox.poll());
    assert_eq!(snap.version, 7);
}

#[test]
fn resume_continues_version_numbers() {
    let dir = temp_dir("resume");
    let first = embedded(&small_config(1024), &dir.join("a"), None).unwrap();
    let v1 = first["version"].as_u64().unwrap();
    assert_eq!(v1, 4, "1024 steps / 256 per update: {first}");
    let ckpt = dir.join("a/checkpoints/latest");
    let second = embedded(&small_config(2048), &dir.join("b"), Some(&ckpt)).unwrap();
    assert_eq!(second["version"].as_u64().unwrap(), 8, "{second}");
    assert_eq!(second["env_steps"].as_u64().unwrap(), 2048);
    // The resumed run's first update is version v1 + 1.
    let csv = std::fs::read_to_string(dir.join("b/metrics.csv")).unwrap();
    let first_row = csv.lines().nth(1).unwrap();
    assert!(first_row.starts_with(&format!("{},", v1 + 1)), "{first_row}");
}

/// A fragment's bytes built by hand, bypassing `encode`'s validation.
fn forged(frag: &RolloutFragment, version: u16) -> Vec<u8> {
    let mut bytes = MAGIC.to_vec();
    bytes.extend_from_slice(&version.to_le_bytes());
    bytes.push(trgail_proto::kind::ROLLOUT_FRAGMENT);
    bytes.extend(bincode::serde::encode_to_vec(frag, bincode::config::standard()).unwrap());
    bytes
}

#[test]
fn bad_fragments_are_rejected_and_counted_while_training_goes_on() {
    let dir = temp_dir("bad");
    let port = free_port().unwrap();
    let run = "badfrags";
    let mut cfg = small_config(1536);
    cfg.max_policy_lag = 1;
    let ctx = context(&cfg, &dir);
    let role = ctx.learner(&ZenohArgs::loopback(run, Some(port), None), None, false).unwrap();
    let learner = spawn("learner", role, Arc::new(AtomicBool::new(false))).unwrap();
    // A misbehaving sender: garbage, another protocol version, wrong shapes, NaN, wrong dims.
    let evil = Bus::open(&ZenohArgs::loopback(run, None, Some(port)), "evil").unwrap();
    let key = evil.keys().rollout("evil").unwrap();
    let mut rng = rand::rng();
    let dims = trgail_proto::FragmentDims { n_envs: 2, steps: 4, obs_dim: 23, act_dim: 7 };
    let good = RolloutFragment::random(&mut rng, dims);
    let mut wrong_shape = good.clone();
    wrong_shape.obs.pop();
    let mut nan = good.clone();
    nan.logp[3] = f32::NAN;
    let mut wrong_dims = RolloutFragment::random(&mut rng, trgail_proto::FragmentDims { obs_dim: 5, ..dims });
    wrong_dims.header = Header::new(run, "evil", 9);
    // Give the route time to exist (the learner subscribes before its first snapshot).
    std::thread::sleep(Duration::from_millis(500));
    let bad = [
        b"definitely not a fragment".to_vec(),
        forged(&good, PROTOCOL_VERSION + 1),
        forged(&wrong_shape, PROTOCOL_VERSION),
        forged(&nan, PROTOCOL_VERSION),
        trgail_proto::encode(&wrong_dims).unwrap(),
    ];
    for b in &bad {
        evil.put_raw(&key, b.clone()).unwrap();
    }
    // A good actor trains alongside.
    let actor_stop = Arc::new(AtomicBool::new(false));
    let actor = ctx.actor(&ZenohArgs::loopback(run, None, Some(port)), placement("good", 1)).unwrap();
    let actor = spawn("good", actor, actor_stop.clone()).unwrap();
    let summary = learner.join().unwrap();
    actor_stop.store(true, std::sync::atomic::Ordering::Relaxed);
    actor.join().unwrap();
    let rejected = &summary["rejected"];
    let total: u64 = rejected.as_object().unwrap().values().map(|v| v.as_u64().unwrap()).sum();
    assert_eq!(total, bad.len() as u64, "{summary}");
    assert!(summary["version"].as_u64().unwrap() >= 5, "training went on: {summary}");
    assert!(summary["env_steps"].as_u64().unwrap() >= 1536);
}
