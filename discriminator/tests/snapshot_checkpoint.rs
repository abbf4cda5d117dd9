//! The discriminator's snapshot scores like the discriminator itself (through nets'
//! `DiscScorer` and through the wire codec), and a checkpoint resumes training bit for bit.

use std::path::PathBuf;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use trgail_discriminator::{
    DiscConfig, DiscError, DiscInputs, DiscSettings, Discriminator, CHECKPOINT_META, CHECKPOINT_OPTIMIZER, CHECKPOINT_WEIGHTS,
};
use trgail_nets::{CheckpointError, DiscScorer, NetError};
use trgail_proto::{decode, encode, DiscriminatorSnapshot, Header};

const OBS: usize = 23;
const ACT: usize = 7;

/// `n` rows of obs ~ U(−3 + j/4, 3 + j/4) (an offset per dimension, so the normalizer matters)
/// and actions ~ U(−1.5, 1.5) (some beyond the ±1 clip), with the given action shift.
fn rows(rng: &mut ChaCha8Rng, n: usize, shift: f32) -> (Vec<f32>, Vec<f32>) {
    let obs = (0..n * OBS)
        .map(|k| (k % OBS) as f32 / 4.0 + rng.random_range(-3.0..3.0))
        .collect();
    let act = (0..n * ACT)
        .map(|_| shift + rng.random_range(-1.5..1.5))
        .collect();
    (obs, act)
}

fn config() -> DiscConfig {
    DiscConfig {
        seed: 11,
        settings: DiscSettings {
            lr: 1e-3,
            batch: 64,
            grad_penalty: 0.1,
            entropy_bonus: 1e-3,
            agent_replay: 300,
            ..DiscSettings::default()
        },
        ..DiscConfig::default()
    }
}

/// [`config`] with its settings changed by `f`.
fn with(f: impl FnOnce(&mut DiscSettings)) -> DiscConfig {
    let mut c = config();
    f(&mut c.settings);
    c
}

/// A discriminator after `steps` training steps on fixed data, and that data.
struct Trained {
    disc: Discriminator,
    expert: (Vec<f32>, Vec<f32>),
    agent: (Vec<f32>, Vec<f32>),
}

fn trained(steps: usize) -> Trained {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let expert = rows(&mut rng, 400, 0.5);
    // More agent rows than the replay keeps, so the ring has wrapped.
    let agent = rows(&mut rng, 500, -0.5);
    let mut disc = Discriminator::new(config()).unwrap();
    disc.add_expert(&expert.0, &expert.1).unwrap();
    disc.add_agent(&agent.0, &agent.1).unwrap();
    for _ in 0..steps {
        disc.train_step().unwrap();
    }
    Trained {
        disc,
        expert,
        agent,
    }
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("trgail-disc-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn the_scorer_matches_the_discriminator_on_random_data() {
    let t = trained(60);
    let snap = t.disc.snapshot(Header::new("run", "disc", 3)).unwrap();
    assert_eq!(snap.version, 60);
    assert_eq!(
        (snap.obs_dim, snap.act_dim, snap.hidden.clone()),
        (23, 7, vec![64, 64])
    );
    // Through the wire and back.
    let snap: DiscriminatorSnapshot = decode(&encode(&snap).unwrap()).unwrap();
    let scorer = DiscScorer::from_snapshot(&snap).unwrap();
    assert_eq!(scorer.version(), 60);

    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (obs, mut act) = rows(&mut rng, 1000, 0.0);
    act[3] = f32::NAN;
    act[10] = f32::INFINITY;
    let started = std::time::Instant::now();
    let want = t.disc.logits(&obs, &act).unwrap();
    let candle_time = started.elapsed();
    let started = std::time::Instant::now();
    let got = scorer.logits(&obs, &act).unwrap();
    eprintln!(
        "1000 rows: candle {candle_time:?}, scorer {:?}",
        started.elapsed()
    );
    assert_eq!(got.len(), 1000);
    let worst = want
        .iter()
        .zip(&got)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    eprintln!("largest difference {worst}");
    assert!(worst < 1e-5, "largest difference {worst}");
    // The network has learned something, so the comparison is not between constants.
    let spread = want.iter().copied().fold(f32::MIN, f32::max)
        - want.iter().copied().fold(f32::MAX, f32::min);
    assert!(spread > 0.1, "logit spread {spread}");

    assert!(matches!(
        scorer.logits(&obs[..OBS + 1], &act[..ACT]),
        Err(NetError::Length { what: "obs", .. })
    ));
    // A snapshot whose hidden widths do not match its weights is refused.
    let mut wrong = snap;
    wrong.hidden = vec![64, 32];
    assert!(DiscScorer::from_snapshot(&wrong).is_err());
}

#[test]
fn a_discriminator_of_the_observation_alone_scores_states_and_survives_a_checkpoint() {
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    // The two sides differ in their observations only (shifted by ±0.75 in every dimension).
    let shifted = |rng: &mut ChaCha8Rng, n: usize, by: f32| {
        let (mut obs, act) = rows(rng, n, 0.0);
        obs.iter_mut().for_each(|o| *o += by);
        (obs, act)
    };
    let (expert, agent) = (shifted(&mut rng, 400, 0.75), shifted(&mut rng, 400, -0.75));
    let mut disc = Discriminator::new(with(|s| s.inputs = DiscInputs::Obs)).unwrap();
    assert_eq!((disc.net().in_dim(), disc.net().act_dim()), (OBS, ACT));
    disc.add_expert(&expert.0, &expert.1).unwrap();
    disc.add_agent(&agent.0, &agent.1).unwrap();
    for _ in 0..80 {
        disc.train_step().unwrap();
    }
    let snap: DiscriminatorSnapshot = decode(&encode(&disc.snapshot(Header::new("run", "disc", 0)).unwrap()).unwrap()).unwrap();
    // The wire message keeps the task's action width and range; the first layer says D reads
    // the observation alone.
    assert_eq!((snap.obs_dim, snap.act_dim, snap.act_low.len()), (23, 7, 7));
    let scorer = DiscScorer::from_snapshot(&snap).unwrap();
    assert!(!scorer.uses_action());
    let (obs, act) = shifted(&mut rng, 300, 0.0);
    let want = disc.logits(&obs, &act).unwrap();
    let got = scorer.logits(&obs, &act).unwrap();
    let worst = want.iter().zip(&got).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
    assert!(worst < 1e-5, "largest difference {worst}");
    // The actions are not read: other actions, the same logits.
    let other: Vec<f32> = act.iter().map(|a| -a * 3.0).collect();
    assert_eq!(disc.logits(&obs, &other).unwrap(), want);
    assert_eq!(scorer.logits(&obs, &other).unwrap(), got);
    // It has learned the states apart: expert-side states score above agent-side ones.
    let mean = |v: Vec<f32>| v.iter().sum::<f32>() / v.len() as f32;
    let (e, a) = (mean(disc.logits(&expert.0, &expert.1).unwrap()), mean(disc.logits(&agent.0, &agent.1).unwrap()));
    assert!(e > a + 1.0, "expert logit {e}, agent logit {a}");

    let dir = temp_dir("obs-only");
    disc.save_checkpoint(&dir).unwrap();
    let back = Discriminator::load_checkpoint(&dir).unwrap();
    assert_eq!(back.config().settings.inputs, DiscInputs::Obs);
    assert_eq!(back.logits(&obs, &act).unwrap(), want);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_checkpoint_resumes_training_bit_for_bit() {
    let mut t = trained(25);
    let dir = temp_dir("resume");
    t.disc.save_checkpoint(&dir).unwrap();
    let mut back = Discriminator::load_checkpoint(&dir).unwrap();
    assert_eq!(back.version(), 25);
    assert_eq!(back.optimizer().step_count(), 25);
    assert_eq!(back.config(), t.disc.config());
    assert_eq!(back.obs_norm(), t.disc.obs_norm());
    // No data comes back.
    assert_eq!((back.expert_len(), back.agent_len()), (0, 0));
    let h = Header::new("run", "disc", 0);
    assert_eq!(
        back.snapshot(h.clone()).unwrap(),
        t.disc.snapshot(h.clone()).unwrap()
    );

    // Refill with the same data (the restored normalizer already holds its obs).
    back.add_expert_without_norm(&t.expert.0, &t.expert.1)
        .unwrap();
    back.add_agent_without_norm(&t.agent.0, &t.agent.1).unwrap();
    assert_eq!(back.obs_norm(), t.disc.obs_norm());
    for _ in 0..5 {
        assert_eq!(back.train_step().unwrap(), t.disc.train_step().unwrap());
    }
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let (obs, act) = rows(&mut rng, 200, 0.0);
    assert_eq!(
        back.logits(&obs, &act).unwrap(),
        t.disc.logits(&obs, &act).unwrap()
    );
    assert_eq!(
        back.snapshot(h.clone()).unwrap(),
        t.disc.snapshot(h).unwrap()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn missing_corrupt_and_mismatched_checkpoints_are_clear_errors() {
    let t = trained(3);
    let dir = temp_dir("corrupt");
    assert!(matches!(
        Discriminator::load_checkpoint(&dir),
        Err(DiscError::Checkpoint(CheckpointError::Io { path, .. })) if path == dir.join(CHECKPOINT_META)
    ));
    t.disc.save_checkpoint(&dir).unwrap();
    let meta_path = dir.join(CHECKPOINT_META);
    let meta = std::fs::read_to_string(&meta_path).unwrap();

    // A torn weights file, then the weights of a differently shaped discriminator.
    let weights = dir.join(CHECKPOINT_WEIGHTS);
    let good_weights = std::fs::read(&weights).unwrap();
    std::fs::write(&weights, &good_weights[..good_weights.len() / 2]).unwrap();
    assert!(matches!(
        Discriminator::load_checkpoint(&dir),
        Err(DiscError::Checkpoint(CheckpointError::Weights { path, source: NetError::Safetensors(_) })) if path == weights
    ));
    let other = Discriminator::new(with(|s| s.hidden = vec![32]))
    .unwrap();
    let other_dir = temp_dir("other");
    other.save_checkpoint(&other_dir).unwrap();
    std::fs::copy(other_dir.join(CHECKPOINT_WEIGHTS), &weights).unwrap();
    assert!(matches!(
        Discriminator::load_checkpoint(&dir),
        Err(DiscError::Checkpoint(CheckpointError::Weights {
            source: NetError::Shape { .. }
                | NetError::MissingTensor { .. }
                | NetError::UnexpectedTensor { .. },
            ..
        }))
    ));
    std::fs::write(&weights, &good_weights).unwrap();

    // The optimizer file of another shape.
    std::fs::copy(
        other_dir.join(CHECKPOINT_OPTIMIZER),
        dir.join(CHECKPOINT_OPTIMIZER),
    )
    .unwrap();
    assert!(matches!(
        Discriminator::load_checkpoint(&dir),
        Err(DiscError::Checkpoint(CheckpointError::Weights { path, .. })) if path == dir.join(CHECKPOINT_OPTIMIZER)
    ));
    std::fs::remove_file(dir.join(CHECKPOINT_OPTIMIZER)).unwrap();
    assert!(matches!(
        Discriminator::load_checkpoint(&dir),
        Err(DiscError::Checkpoint(CheckpointError::Io { .. }))
    ));
    t.disc.save_checkpoint(&dir).unwrap();

    // meta.json: not JSON, another format, an invalid config, a bad rng position.
    std::fs::write(&meta_path, b"{ not json").unwrap();
    assert!(matches!(
        Discriminator::load_checkpoint(&dir),
        Err(DiscError::Checkpoint(CheckpointError::Json { path, .. })) if path == meta_path
    ));
    for (from, to) in [
        (
            "trgail-discriminator-checkpoint/3",
            "trgail-discriminator-checkpoint/2",
        ),
        ("\"batch\": 64", "\"batch\": 1"),
        ("\"word_pos\": \"", "\"word_pos\": \"x"),
    ] {
        assert!(meta.contains(from), "{from} in {meta}");
        std::fs::write(&meta_path, meta.replacen(from, to, 1)).unwrap();
        let err = Discriminator::load_checkpoint(&dir);
        assert!(
            matches!(&err, Err(DiscError::Checkpoint(CheckpointError::Corrupt { path, .. })) if *path == meta_path),
            "{from}: {err:?}",
            err = err.err()
        );
    }
    // The original loads again.
    std::fs::write(&meta_path, meta).unwrap();
    assert_eq!(Discriminator::load_checkpoint(&dir).unwrap().version(), 3);
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&other_dir);
}

#[test]
fn bad_input_is_refused_before_anything_changes() {
    let mut d = Discriminator::new(config()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let (mut obs, act) = rows(&mut rng, 10, 0.0);
    obs[17] = f32::NAN;
    let before = d.obs_norm().clone();
    assert!(matches!(
        d.add_expert(&obs, &act),
        Err(DiscError::NonFinite { index: 17, .. })
    ));
    assert_eq!((d.expert_len(), d.obs_norm()), (0, &before));
    for bad in [
        with(|s| s.max_grad_norm = 0.0),
        with(|s| s.max_grad_norm = f64::NAN),
        with(|s| s.hidden = vec![]),
        with(|s| s.hidden = vec![8; 9]),
        DiscConfig {
            act_high: vec![f32::INFINITY; ACT],
            ..config()
        },
        with(|s| s.lr = f64::INFINITY),
    ] {
        assert!(matches!(Discriminator::new(bad), Err(DiscError::Config(_))));
    }
    assert_eq!(DiscSettings::default().max_grad_norm, 10.0);
}
