//! The discriminator separates a deterministic expert from uniform-random actions on the same
//! observation distribution, so only the (obs → action) relation tells them apart.
//!
//! Why this cannot pass by chance: a classifier that learned nothing scores 0.5 per class in
//! expectation. The held-out set is `HELD_OUT` = 4000 fresh rows per class, so the standard
//! error of a per-class accuracy is at most √(0.25/4000) ≈ 0.008; the 0.9 threshold is ~50
//! standard errors above chance. Everything (data, init, batches) is seeded, so the result is
//! also reproducible.

use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr_free::gaussian;
use trgail_discriminator::{DiscConfig, DiscInputs, DiscSettings, Discriminator};
use trgail_nets::DiscScorer;
use trgail_proto::Header;

const OBS: usize = 23;
const ACT: usize = 7;
const HELD_OUT: usize = 4000;

mod rand_distr_free {
    use rand::Rng;
    /// A standard normal draw (Box–Muller), so the test needs no rand_distr.
    pub fn gaussian<R: Rng>(rng: &mut R) -> f32 {
        let u1: f32 = rng.random_range(f32::EPSILON..1.0);
        let u2: f32 = rng.random();
        (-2.0 * u1.ln()).sqrt() * (std::f32::consts::TAU * u2).cos()
    }
}

/// Obs ~ N(offset, scale²) per dimension (a fixed Gaussian, not standardised, so the
/// normalizer matters).
fn obs_rows(rng: &mut ChaCha8Rng, n: usize) -> Vec<f32> {
    (0..n * OBS)
        .map(|k| {
            let j = (k % OBS) as f32;
            0.3 * j - 2.0 + (0.5 + 0.1 * j) * gaussian(rng)
        })
        .collect()
}

/// The expert: a = tanh(M · standardised obs), M fixed.
struct Expert {
    m: Vec<f32>,
}

impl Expert {
    fn new() -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let m = (0..ACT * OBS)
            .map(|_| gaussian(&mut rng) * (1.5 / (OBS as f32).sqrt()))
            .collect();
        Self { m }
    }

    fn act(&self, obs: &[f32]) -> Vec<f32> {
        let mut out = Vec::with_capacity(obs.len() / OBS * ACT);
        for o in obs.chunks_exact(OBS) {
            let z: Vec<f32> = o
                .iter()
                .enumerate()
                .map(|(j, &x)| {
                    let j = j as f32;
                    (x - (0.3 * j - 2.0)) / (0.5 + 0.1 * j)
                })
                .collect();
            for i in 0..ACT {
                let s: f32 = (0..OBS).map(|j| self.m[i * OBS + j] * z[j]).sum();
                out.push(s.tanh());
            }
        }
        out
    }
}

/// A discriminator without the regularisers (no gradient penalty, no entropy bonus), batch
/// 256, at learning rate `lr`, with `settings` filling in the rest.
fn unregularised(seed: u64, lr: f64, settings: DiscSettings) -> Discriminator {
    Discriminator::new(DiscConfig {
        seed,
        settings: DiscSettings { lr, batch: 256, grad_penalty: 0.0, entropy_bonus: 0.0, ..settings },
        ..DiscConfig::default()
    })
    .expect("valid config")
}

fn uniform_acts(rng: &mut ChaCha8Rng, n: usize) -> Vec<f32> {
    (0..n * ACT).map(|_| rng.random_range(-1.0..1.0)).collect()
}

#[test]
fn separates_expert_from_random_actions_on_held_out_data() {
    let start = Instant::now();
    let expert = Expert::new();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    // batch 256 and a 100k replay, no regularisers: the settings this test was calibrated
    // with (the default gradient penalty keeps D's logits small, far from this test's > 0.9
    // accuracies; it is meant for the agent-vs-expert game, not a fixed data set).
    let mut d = Discriminator::new(DiscConfig {
        seed: 3,
        settings: DiscSettings {
            lr: 2e-3,
            batch: 256,
            agent_replay: 100_000,
            grad_penalty: 0.0,
            entropy_bonus: 0.0,
            ..DiscSettings::default()
        },
        ..DiscConfig::default()
    })
    .expect("default config is valid");

    let n_train = 20_000;
    let eo = obs_rows(&mut rng, n_train);
    d.add_expert(&eo, &expert.act(&eo)).expect("shapes fit");
    let ao = obs_rows(&mut rng, n_train);
    d.add_agent(&ao, &uniform_acts(&mut rng, n_train))
        .expect("shapes fit");

    let steps = 500;
    let mut last = None;
    for _ in 0..steps {
        last = Some(d.train_step().expect("a step on valid data"));
    }
    assert_eq!(d.version(), steps);
    let train_time = start.elapsed();

    // Fresh, held-out samples.
    let mut held = ChaCha8Rng::seed_from_u64(99);
    let ho = obs_rows(&mut held, HELD_OUT);
    let pe = d.prob(&ho, &expert.act(&ho)).expect("shapes fit");
    let ho2 = obs_rows(&mut held, HELD_OUT);
    let pa = d
        .prob(&ho2, &uniform_acts(&mut held, HELD_OUT))
        .expect("shapes fit");
    let acc_e = pe.iter().filter(|&&p| p > 0.5).count() as f64 / HELD_OUT as f64;
    let acc_a = pa.iter().filter(|&&p| p < 0.5).count() as f64 / HELD_OUT as f64;
    eprintln!(
        "held-out acc expert {acc_e:.4} agent {acc_a:.4}; last batch {last:?}; \
         {steps} steps in {train_time:?}, total {:?}",
        start.elapsed()
    );
    assert!(acc_e > 0.9, "expert accuracy {acc_e}");
    assert!(acc_a > 0.9, "agent accuracy {acc_a}");
}

#[test]
fn options_and_errors() {
    let mut d = Discriminator::new(DiscConfig {
        settings: DiscSettings {
            grad_penalty: 1.0,
            entropy_bonus: 1e-3,
            agent_replay: 10,
            batch: 256,
            ..DiscSettings::default()
        },
        ..DiscConfig::default()
    })
    .expect("valid config");
    assert!(d.train_step().is_err(), "no data yet");
    assert!(d.add_expert(&[0.0; OBS], &[0.0; ACT + 1]).is_err());
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let o = obs_rows(&mut rng, 50);
    d.add_expert(&o, &uniform_acts(&mut rng, 50)).expect("fits");
    d.add_agent(&o, &uniform_acts(&mut rng, 50)).expect("fits");
    assert_eq!(d.agent_len(), 10);
    let m = d.train_step().expect("a step with both regularisers");
    assert!(m.loss.is_finite());
    // Out-of-range actions are clipped: 5.0 and 1.0 give the same logit.
    let l5 = d.logits(&o[..OBS], &[5.0; ACT]).expect("fits");
    let l1 = d.logits(&o[..OBS], &[1.0; ACT]).expect("fits");
    assert_eq!(l5, l1);
    assert!(Discriminator::new(DiscConfig {
        settings: DiscSettings { batch: 0, ..DiscSettings::default() },
        ..DiscConfig::default()
    })
    .is_err());
    let ignoring = |ignore_obs: Vec<usize>, inputs: DiscInputs| {
        Discriminator::new(DiscConfig {
            settings: DiscSettings { ignore_obs, inputs, ..DiscSettings::default() },
            ..DiscConfig::default()
        })
        .err()
        .map(|e| e.to_string())
    };
    assert_eq!(ignoring(vec![20, 21, 22], DiscInputs::Obs), None);
    assert_eq!(ignoring((0..OBS).collect(), DiscInputs::ObsAction), None, "the action is left");
    for (cols, inputs, says) in [
        (vec![20, 23], DiscInputs::ObsAction, "column 23 is not below obs_dim 23"),
        (vec![4, 4], DiscInputs::ObsAction, "column 4 is listed twice"),
        ((0..OBS).collect(), DiscInputs::Obs, "D would read nothing"),
    ] {
        let err = ignoring(cols, inputs).expect("refused");
        assert!(err.contains(says), "{err}");
    }
}

#[test]
fn label_smoothing_keeps_expert_d_below_its_target() {
    // Expert and agent rows that are trivially separable: without smoothing (and without the
    // other regularisers) D on expert rows heads for 1; with one-sided smoothing 0.2 it
    // settles near 0.8.
    let mean_expert_d = |label_smoothing: f64| {
        let mut d = unregularised(4, 3e-3, DiscSettings { label_smoothing, ..DiscSettings::default() });
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let o = obs_rows(&mut rng, 2000);
        d.add_expert(&o, &vec![0.9; 2000 * ACT]).expect("fits");
        d.add_agent(&o, &vec![-0.9; 2000 * ACT]).expect("fits");
        let mut m = None;
        for _ in 0..400 {
            m = Some(d.train_step().expect("a step"));
        }
        m.expect("steps ran").d_expert
    };
    let (plain, smoothed) = (mean_expert_d(0.0), mean_expert_d(0.2));
    eprintln!("mean D on expert rows: {plain:.4} plain, {smoothed:.4} with smoothing 0.2");
    assert!(plain > 0.97, "{plain}");
    assert!((smoothed - 0.8).abs() < 0.05, "{smoothed}");
}

#[test]
fn expert_noise_hides_the_agents_noise_level() {
    // The expert always acts 0.4 on every joint; the agent acts like it on average but
    // samples with σ 0.3, and sends the log-probabilities of its samples. Without `expert_noise`, D tells the noisy agent from the
    // noiseless expert; with `expert_noise` 1 the expert rows get the agent's noise (σ read off
    // the log-probabilities) and D on fresh agent rows stays near chance.
    const SIGMA: f32 = 0.3;
    let expert_act = |n: usize| vec![0.4f32; n * ACT];
    let agent_rows = |rng: &mut ChaCha8Rng, n: usize| {
        let o = obs_rows(rng, n);
        let mut a = expert_act(n);
        let mut logp = vec![0.0f32; n];
        let norm = ACT as f32 * (SIGMA.ln() + 0.5 * std::f32::consts::TAU.ln());
        for (row, lp) in a.chunks_exact_mut(ACT).zip(&mut logp) {
            let mut quad = 0.0;
            for x in row.iter_mut() {
                let z = gaussian(rng);
                *x += SIGMA * z;
                quad += z * z;
            }
            *lp = -0.5 * quad - norm;
        }
        (o, a, logp)
    };
    let mean_agent_d = |expert_noise: f64| {
        let mut d = unregularised(6, 2e-3, DiscSettings { expert_noise, ..DiscSettings::default() });
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let eo = obs_rows(&mut rng, 10_000);
        d.add_expert(&eo, &expert_act(10_000)).expect("fits");
        for _ in 0..10 {
            let (o, a, logp) = agent_rows(&mut rng, 1000);
            d.add_agent(&o, &a).expect("fits");
            d.observe_agent_log_prob(&logp);
        }
        let sigma = d.agent_sigma().expect("log-probabilities seen");
        assert!((sigma / f64::from(SIGMA) - 1.0).abs() < 0.03, "σ estimate {sigma}");
        for _ in 0..2000 {
            d.train_step().expect("a step");
        }
        let (o, a, _) = agent_rows(&mut ChaCha8Rng::seed_from_u64(12), HELD_OUT);
        let p = d.prob(&o, &a).expect("fits");
        p.iter().map(|&x| f64::from(x)).sum::<f64>() / p.len() as f64
    };
    let (plain, matched) = (mean_agent_d(0.0), mean_agent_d(1.0));
    eprintln!("mean D on held-out agent rows: {plain:.3} plain, {matched:.3} with expert_noise 1");
    assert!(plain < 0.2, "{plain}");
    assert!(matched > 0.4, "{matched}");
}

#[test]
fn the_agents_successes_count_as_expert_behaviour() {
    // The demonstrations (1000 rows) act 0.4 on every joint; the agent acts uniformly at
    // random, and a tenth of its rows come from episodes that achieved the task while acting
    // −0.6 (a behaviour the demonstrations never show). Those rows go to the agent replay as
    // every agent row does, and to the success set, where the 1000 of them are half of the
    // pooled expert side (the cap of 0.5). Without `success_share` D scores fresh −0.6 rows as
    // agent behaviour; with it, as expert behaviour (expected D 0.5 / (0.5 + 0.1) ≈ 0.83).
    // With `success_cells` 3 and every success on the same goal (one of the 9 cells of the
    // goal square), the share is a ninth of the cap: expected D 0.056 / (0.056 + 0.1) ≈ 0.36.
    let (own, other) = (|n: usize| vec![-0.6f32; n * ACT], |n: usize| vec![0.4f32; n * ACT]);
    let mean_d_on_successes = |success_share: f64, success_cells: usize| {
        let settings = DiscSettings { success_share, success_cells, ..DiscSettings::default() };
        let mut d = unregularised(8, 2e-3, settings);
        let mut rng = ChaCha8Rng::seed_from_u64(21);
        let eo = obs_rows(&mut rng, 1000);
        d.add_expert(&eo, &other(1000)).expect("fits");
        for _ in 0..10 {
            let o = obs_rows(&mut rng, 900);
            d.add_agent(&o, &uniform_acts(&mut rng, 900)).expect("fits");
            let (mut so, sa) = (obs_rows(&mut rng, 100), own(100));
            // The goal (columns 20 and 21) of the episode's first row, where coverage reads it.
            so[20..22].copy_from_slice(&[1.0, 1.0]);
            d.add_agent(&so, &sa).expect("fits");
            d.add_success(&so, &sa).expect("fits");
        }
        assert_eq!(d.success_len(), 1000);
        for _ in 0..1500 {
            d.train_step().expect("a step");
        }
        let o = obs_rows(&mut ChaCha8Rng::seed_from_u64(22), HELD_OUT);
        let p = d.prob(&o, &own(HELD_OUT)).expect("fits");
        p.iter().map(|&x| f64::from(x)).sum::<f64>() / p.len() as f64
    };
    let (plain, shared) = (mean_d_on_successes(0.0, 0), mean_d_on_successes(0.5, 0));
    let bunched = mean_d_on_successes(0.5, 3);
    eprintln!(
        "mean D on held-out success-like rows: {plain:.3} plain, {shared:.3} with success_share 0.5, \
         {bunched:.3} with that share scaled by one cell of 9"
    );
    assert!(plain < 0.2, "{plain}");
    assert!(shared > 0.6, "{shared}");
    assert!(bunched > plain + 0.1 && bunched < shared - 0.2, "{bunched}");
}

#[test]
fn ignored_columns_are_invisible_to_d() {
    // Expert and agent rows share every distribution but one: observation column 5 is +2 on
    // expert rows and −2 on agent rows (both act uniformly at random). D separates them by that
    // column alone; told to ignore it, D stays at chance, its first layer's weights on the
    // column stay exactly 0 (under the gradient penalty too), and the published snapshot scores
    // a row the same whatever the column holds.
    const COL: usize = 5;
    let train = |ignore_obs: Vec<usize>, regularised: bool| {
        let settings = DiscSettings { ignore_obs, ..DiscSettings::default() };
        let mut d = if regularised {
            Discriminator::new(DiscConfig { seed: 9, settings, ..DiscConfig::default() }).expect("valid config")
        } else {
            unregularised(9, 2e-3, settings)
        };
        let mut rng = ChaCha8Rng::seed_from_u64(31);
        for (shift, expert) in [(2.0, true), (-2.0, false)] {
            let mut o = obs_rows(&mut rng, 4000);
            o.chunks_exact_mut(OBS).for_each(|row| row[COL] = shift + 0.1 * gaussian(&mut rng));
            let a = uniform_acts(&mut rng, 4000);
            if expert { d.add_expert(&o, &a) } else { d.add_agent(&o, &a) }.expect("fits");
        }
        let mut m = None;
        for _ in 0..400 {
            m = Some(d.train_step().expect("a step"));
        }
        (d, m.expect("steps ran"))
    };
    let (_, seen) = train(Vec::new(), false);
    let (blind, unseen) = train(vec![COL], false);
    let (penalised, _) = train(vec![COL], true);
    eprintln!(
        "mean D expert / agent: {:.3} / {:.3} reading column {COL}, {:.3} / {:.3} ignoring it",
        seen.d_expert, seen.d_agent, unseen.d_expert, unseen.d_agent
    );
    assert!(seen.d_expert > 0.9 && seen.d_agent < 0.1, "{seen:?}");
    assert!((unseen.d_expert - 0.5).abs() < 0.1 && (unseen.d_agent - 0.5).abs() < 0.1, "{unseen:?}");
    for d in [&blind, &penalised] {
        assert_eq!(d.net().ignored_obs(), &[COL]);
        let data = d.varmap().data().lock().expect("varmap");
        let w = data["disc.l0.weight"].as_tensor().to_vec2::<f32>().expect("a matrix");
        assert!(w.iter().all(|row| row[COL] == 0.0), "weights on the ignored column moved");
        assert!(w.iter().any(|row| row[COL + 1] != 0.0));
    }
    let scorer = DiscScorer::from_snapshot(&penalised.snapshot(Header::new("run", "disc", 1)).expect("snapshot"))
        .expect("a valid snapshot");
    let mut o = obs_rows(&mut ChaCha8Rng::seed_from_u64(32), 2);
    o[OBS + COL] = o[COL] + 3.0;
    o.copy_within(..COL, OBS);
    o.copy_within(COL + 1..OBS, OBS + COL + 1);
    let a = vec![0.3; 2 * ACT];
    let l = scorer.logits(&o, &a).expect("fits");
    assert_eq!(l[0], l[1], "rows differing in the ignored column alone");
    let trained = penalised.logits(&o, &a).expect("fits");
    assert!(trained.iter().zip(&l).all(|(t, s)| (t - s).abs() < 1e-4), "{trained:?} against {l:?}");
}
