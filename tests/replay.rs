//! Every run is recorded and can be re-scored and replayed: a real short
//! training run writes D/log.mcap; `log info` lists its channels; `rescore`
//! evaluates its snapshots; `replay` puts its fragments back on zenoh.

mod common;

use common::trgail;

use std::time::Duration;
use trgail::transport::{free_port, Bus, Incoming, ZenohArgs};
use trgail_proto::RolloutFragment;

#[test]
fn record_info_rescore_and_replay_a_real_run() {
    let dir = common::temp_dir("replay");
    let mut cfg = common::small_config(2048);
    cfg.record = true;
    let summary = common::embedded(&cfg, &dir, None).unwrap();
    let log = dir.join("log.mcap");
    assert!(summary["log"]["messages"].as_u64().unwrap() > 0, "{summary}");

    // log info: the run's channels, complete, with every policy version.
    let info = trgail::record::info(&log).unwrap().to_json();
    assert_eq!(info["truncated"], false, "{info}");
    let channels = info["channels"].as_array().unwrap();
    let count = |suffix: &str| -> u64 {
        channels
            .iter()
            .filter(|c| c["topic"].as_str().unwrap().ends_with(suffix))
            .map(|c| c["count"].as_u64().unwrap())
            .sum()
    };
    let (fragments, snapshots) = (count("/rollout/actor-0"), count("/policy"));
    // The 8 fragments the learner used, plus at most the one the actor made from the last version.
    assert!((8..=9).contains(&fragments), "{info}");
    assert_eq!(snapshots, 9, "versions 0..=8: {info}");

    // rescore: every other snapshot (and the last), 2 episodes each.
    let out = trgail(&["rescore", log.to_str().unwrap(), "--episodes", "2", "--every", "2", "--json", "--plot", dir.join("r.svg").to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let rows: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let versions: Vec<u64> = rows.as_array().unwrap().iter().map(|r| r["policy_version"].as_u64().unwrap()).collect();
    assert_eq!(versions, vec![0, 2, 4, 6, 8]);
    for r in rows.as_array().unwrap() {
        assert!(r["env_steps"].is_u64() && r["mean_score"].is_number(), "{r}");
    }
    assert!(dir.join("r.svg").exists());

    // replay: the fragments, as fast as possible, under another run id.
    let port = free_port().unwrap();
    let listener = Bus::open(&ZenohArgs::loopback("replayed", Some(port), None), "listener").unwrap();
    let (_sub, rx) = listener.subscribe::<RolloutFragment>(&listener.keys().rollout_all()).unwrap();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let out = trgail(&[
        "replay", log.to_str().unwrap(), "--speed", "0", "--connect", &endpoint, "--as-run", "replayed",
        "--topics", "trgail/*/rollout/**",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let mut got = 0;
    while got < fragments {
        match rx.recv_timeout(Duration::from_secs(10)) {
            Ok(Incoming::Message(f)) => {
                assert_eq!(f.transitions(), 4 * 64);
                got += 1;
            }
            Ok(Incoming::Rejected { key, error }) => panic!("{key}: {error}"),
            Err(e) => panic!("only {got} of {fragments} replayed fragments arrived: {e}"),
        }
    }
    // A run whose learner is alive is not replayed onto unless --force says so.
    let _learner = listener.alive_token("learner").unwrap();
    let replay_onto_live = |extra: &[&str]| {
        let mut args = vec!["replay", log.to_str().unwrap(), "--speed", "0", "--connect", &endpoint, "--as-run", "replayed"];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--topics", "trgail/*/rollout/**"]);
        trgail(&args)
    };
    let out = replay_onto_live(&[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("live learner") && err.contains("--force"), "{err}");
    let out = replay_onto_live(&["--force"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));

    // Bad input: a missing log and a glob that matches nothing.
    let out = trgail(&["rescore", "/no/such/log.mcap", "--task", "pusher"]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).starts_with("error:"));
    let out = trgail(&["replay", log.to_str().unwrap(), "--topics", "nothing/**"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("matches"), "{}", String::from_utf8_lossy(&out.stderr));
}

/// A TRGAIL run's log: `log info` knows every channel (no warning), the metrics channels carry
/// real JSON Schemas, the log says what run it recorded, and `rescore` works on the log
/// copied alone (no config.toml beside it).
#[test]
fn a_trgail_log_is_fully_understood_and_rescored_alone() {
    let dir = common::temp_dir("trgail-log");
    let mut cfg = common::small_config(2048);
    cfg.algo = trgail::config::Algo::Trgail;
    cfg.reward = trgail_learner::RewardKind::Task;
    cfg.record = true;
    let summary = common::embedded(&cfg, &dir, None).unwrap();
    assert!(summary["discriminator"]["publishes"].as_u64().unwrap() > 0, "{summary}");
    let log = dir.join("log.mcap");

    let out = trgail(&["log", "info", "--json", log.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(!stderr.contains("warning"), "log info warned: {stderr}");
    let info: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(info["warnings"].as_array().unwrap().len(), 0, "{info}");
    assert_eq!(info["errors"], 0, "{info}");
    let schema_of = |suffix: &str| -> String {
        let c = info["channels"].as_array().unwrap().iter().find(|c| c["topic"].as_str().unwrap().ends_with(suffix));
        c.unwrap_or_else(|| panic!("no channel {suffix}: {info}"))["schema"].as_str().unwrap().to_string()
    };
    assert_eq!(schema_of("/disc"), "trgail.DiscriminatorSnapshot");
    assert_eq!(schema_of("/expert"), "trgail.ExpertBatch");
    // Every demonstration batch once, though it was published before the recorder's link to
    // the expert stream was up (the recorder fetches it from the stream's queryable).
    let experts = info["channels"].as_array().unwrap().iter().find(|c| c["topic"].as_str().unwrap().ends_with("/expert")).unwrap();
    assert_eq!(experts["count"].as_u64(), Some(cfg.trajectories as u64), "{info}");
    assert_eq!(schema_of("/metrics/discriminator"), "trgail.DiscMetrics");
    assert_eq!(schema_of("/metrics/learner"), "trgail.UpdateReport");
    assert!(!info["disc_versions"].as_array().unwrap().is_empty(), "{info}");
    assert_eq!(info["run"]["task"], "pusher", "{info}");
    assert_eq!(info["run"]["algo"], "trgail", "{info}");
    assert_eq!(info["run"]["model_sha256"].as_str().unwrap().len(), 64, "{info}");

    // Foxglove reads a channel's JSON Schema from the file: the discriminator's names its fields.
    let reader = std::fs::read(&log).unwrap();
    let summary_section = mcap::Summary::read(&reader).unwrap().unwrap();
    let disc_metrics = summary_section.schemas.values().find(|s| s.name == "trgail.DiscMetrics").unwrap();
    let schema: serde_json::Value = serde_json::from_slice(&disc_metrics.data).unwrap();
    assert_eq!(disc_metrics.encoding, "jsonschema");
    assert_eq!(schema["properties"]["d_agent"]["type"], serde_json::json!(["number", "null"]), "{schema}");

    // The log alone, in a directory without config.toml.
    let alone = common::temp_dir("trgail-log-alone").join("copied.mcap");
    std::fs::copy(&log, &alone).unwrap();
    let out = trgail(&["rescore", alone.to_str().unwrap(), "--episodes", "2", "--every", "1000", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let rows: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(rows.as_array().unwrap().len(), 2, "the first and the last snapshot: {rows}");
    // Another model than the one recorded is refused, with the way out.
    let other = alone.with_file_name("other.xml");
    std::fs::write(&other, trgail_actor::Task::Striker.embedded_xml()).unwrap();
    let out = trgail(&["rescore", alone.to_str().unwrap(), "--model", other.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("SHA-256") && err.contains("--model"), "{err}");
}
