//! Checkpoints restore everything: a resumed learner's next update is bit-identical to the
//! uninterrupted one's. Missing or corrupt files, and bad update input, are typed errors.

mod common;

use std::path::PathBuf;

use common::{collect, Envs};
use trgail_learner::{LearnerError, Ppo, PpoConfig, UpdateMetrics};
use trgail_nets::CheckpointError;
use trgail_proto::Header;

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("trgail-learner-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn learner() -> Ppo {
    let cfg = PpoConfig {
        num_minibatches: 4,
        update_epochs: 2,
        ..PpoConfig::default()
    };
    Ppo::new(cfg.clone(), cfg.net_spec(2, 2)).unwrap()
}

/// Equal but for the timings.
fn same(a: &UpdateMetrics, b: &UpdateMetrics) -> bool {
    let untimed = |m: &UpdateMetrics| UpdateMetrics { update_seconds: 0.0, update_cpu_seconds: 0.0, times: Default::default(), cpu_times: Default::default(), ..m.clone() };
    untimed(a) == untimed(b)
}

#[test]
fn resume_continues_bit_for_bit() {
    let dir = temp_dir("resume");
    let mut actors = [Envs::new("actor-0", 1), Envs::new("actor-1", 2)];
    let mut a = learner();
    for _ in 0..2 {
        let (f, r) = collect(&a, &mut actors);
        a.add_env_steps(1000);
        a.update(&f, &r, 0.1).unwrap();
    }
    a.save_checkpoint(&dir, serde_json::json!({"note": "hello"}))
        .unwrap();
    for file in [
        "policy.safetensors",
        "value.safetensors",
        "optimizer.safetensors",
        "meta.json",
    ] {
        assert!(dir.join(file).is_file(), "{file}");
    }
    let (mut b, extra) = Ppo::load_checkpoint(&dir).unwrap();
    assert_eq!(extra["note"], "hello");
    assert_eq!((b.version(), b.env_steps()), (2, 2000));
    assert_eq!(b.config(), a.config());
    assert_eq!(b.obs_normalizer(), a.obs_normalizer());
    assert_eq!(b.reward_scaler(), a.reward_scaler());
    let h = Header::new("r", "learner", 0);
    assert_eq!(
        a.snapshot(h.clone()).unwrap(),
        b.snapshot(h.clone()).unwrap()
    );

    // The same next batch through both: identical metrics and weights (optimizer moments,
    // step count, normalizer, scaler streams and the shuffle stream all carried over).
    let (f, r) = collect(&a, &mut actors);
    let ma = a.update(&f, &r, 0.5).unwrap();
    let mb = b.update(&f, &r, 0.5).unwrap();
    assert!(same(&ma, &mb), "{ma:?}\n{mb:?}");
    assert_eq!(a.snapshot(h.clone()).unwrap(), b.snapshot(h).unwrap());
    assert_eq!(b.version(), 3);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn missing_and_corrupt_files_are_named() {
    let dir = temp_dir("corrupt");
    let a = learner();
    a.save_checkpoint(&dir, serde_json::Value::Null).unwrap();
    Ppo::load_checkpoint(&dir).unwrap();

    let opt = dir.join("optimizer.safetensors");
    let bytes = std::fs::read(&opt).unwrap();
    std::fs::write(&opt, &bytes[..bytes.len() / 2]).unwrap();
    match Ppo::load_checkpoint(&dir) {
        Err(LearnerError::Checkpoint(CheckpointError::Weights { path, .. })) => assert_eq!(path, opt),
        other => panic!("{other:?}"),
    }
    std::fs::write(&opt, &bytes).unwrap();

    // Weights of another architecture under the right name.
    let other = Ppo::new(
        PpoConfig {
            hidden: vec![8],
            ..PpoConfig::default()
        },
        trgail_proto::NetSpec {
            hidden: vec![8],
            ..trgail_proto::NetSpec::new(2, 2)
        },
    )
    .unwrap();
    let other_dir = temp_dir("other");
    other
        .save_checkpoint(&other_dir, serde_json::Value::Null)
        .unwrap();
    let value = dir.join("value.safetensors");
    let good_value = std::fs::read(&value).unwrap();
    std::fs::copy(other_dir.join("value.safetensors"), &value).unwrap();
    let err = Ppo::load_checkpoint(&dir).unwrap_err();
    assert!(
        matches!(&err, LearnerError::Checkpoint(CheckpointError::Weights { path, .. }) if *path == value),
        "{err:?}"
    );
    assert!(err.to_string().contains("value.safetensors"), "{err}");
    std::fs::write(&value, good_value).unwrap();

    std::fs::remove_file(dir.join("policy.safetensors")).unwrap();
    let err = Ppo::load_checkpoint(&dir).unwrap_err();
    assert!(
        matches!(&err, LearnerError::Checkpoint(CheckpointError::Io { path, .. }) if path.ends_with("policy.safetensors")),
        "{err:?}"
    );

    let meta = dir.join("meta.json");
    std::fs::write(&meta, b"{ not json").unwrap();
    assert!(
        matches!(Ppo::load_checkpoint(&dir), Err(LearnerError::Checkpoint(CheckpointError::Json { path, .. })) if path == meta)
    );
    assert!(matches!(
        Ppo::load_checkpoint(&temp_dir("nothing")),
        Err(LearnerError::Checkpoint(CheckpointError::Io { .. }))
    ));
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&other_dir);
}

#[test]
fn bad_update_input_is_refused_and_changes_nothing() {
    let mut actors = [Envs::new("actor-0", 3)];
    let mut p = learner();
    let h = Header::new("r", "learner", 0);
    let before = p.snapshot(h.clone()).unwrap();
    let (f, mut r) = collect(&p, &mut actors);

    r[1].pop();
    assert!(matches!(
        p.update(&f, &r, 0.0),
        Err(LearnerError::Fragment { index: 1, .. })
    ));
    r[1].push(f32::NAN);
    assert!(matches!(
        p.update(&f, &r, 0.0),
        Err(LearnerError::Fragment { index: 1, .. })
    ));
    assert!(matches!(
        p.update(&f, &r[..1], 0.0),
        Err(LearnerError::Length { .. })
    ));
    let mut wrong = f.clone();
    wrong[0].obs_dim = 3;
    let (_, r) = collect(&p, &mut actors);
    assert!(matches!(
        p.update(&wrong, &r, 0.0),
        Err(LearnerError::InvalidFragment { index: 0, .. })
    ));
    assert_eq!(p.snapshot(h).unwrap(), before);
    assert_eq!(p.version(), 0);
    // An empty update is fine and counts as a version.
    let m = p.update(&[], &[], 0.0).unwrap();
    assert_eq!(m.samples, 0);
}

#[test]
fn the_learner_and_its_errors_cross_threads() {
    fn send_sync<T: Send + Sync + 'static>() {}
    fn send<T: Send + 'static>() {}
    send_sync::<LearnerError>();
    send::<Ppo>();
}
