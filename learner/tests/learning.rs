//! PPO learns a tiny continuous-control task end to end, through the same path the real system
//! uses: snapshots → `InferencePolicy` sampling → `RolloutFragment`s → `Ppo::update`.
//!
//! The task ("match the target", in `common`): the observation is a target `g ∈ [-1, 1]²`, the
//! reward is `−‖clip(a, −2, 2) − g‖²`, a fresh target every step, episodes truncated after 5
//! steps (so every episode ends at the time limit, as in the arm tasks, and fragment
//! boundaries fall mid-episode). Two actors × 8 envs, fragments of 32 steps.

mod common;

use std::time::Instant;

use common::{collect, policy_of, reward, target, Envs, DIM, N_ENVS, STEPS};
use rand::rngs::StdRng;
use rand::SeedableRng;
use trgail_learner::{Ppo, PpoConfig, UpdateMetrics};
use trgail_nets::InferencePolicy;

/// Mean reward of the policy's mean action over 1,000 fixed targets.
fn deterministic_reward(policy: &InferencePolicy) -> f64 {
    let mut rng = StdRng::seed_from_u64(12345);
    let goals: Vec<f32> = (0..1000).flat_map(|_| target(&mut rng)).collect();
    let (mut a, mut lp) = (vec![0.0; goals.len()], vec![0.0; 1000]);
    policy.act(&goals, true, &mut rng, &mut a, &mut lp).unwrap();
    let total: f64 = a
        .chunks(DIM)
        .zip(goals.chunks(DIM))
        .map(|(a, g)| f64::from(reward(a, g)))
        .sum();
    total / 1000.0
}

#[test]
fn ppo_learns_to_match_the_target() {
    let start = Instant::now();
    // The defaults, except 8 minibatches (of 128) instead of 32: with 1,024-sample batches
    // that keeps the per-step overhead from dominating a test that should take seconds.
    let cfg = PpoConfig {
        seed: 7,
        num_minibatches: 8,
        ..PpoConfig::default()
    };
    let mut ppo = Ppo::new(cfg.clone(), cfg.net_spec(DIM as u32, DIM as u32)).unwrap();
    let mut actors = [Envs::new("actor-0", 1), Envs::new("actor-1", 2)];
    let before = deterministic_reward(&policy_of(&ppo));
    let updates = 20;
    let mut sampled = Vec::new();
    let mut last: Option<UpdateMetrics> = None;
    for u in 0..updates {
        let (fragments, rewards) = collect(&ppo, &mut actors);
        let mean = rewards.iter().flatten().map(|&r| f64::from(r)).sum::<f64>()
            / (4 * STEPS * N_ENVS) as f64;
        sampled.push(mean);
        ppo.add_env_steps((4 * STEPS * N_ENVS) as u64);
        let m = ppo
            .update(&fragments, &rewards, u as f64 / updates as f64)
            .unwrap();
        assert!(
            m.approx_kl.is_finite() && m.approx_kl < 0.5,
            "update {u}: {m:?}"
        );
        assert_eq!(m.samples, 4 * STEPS * N_ENVS);
        // The phases' CPU seconds fit in the update's, and none exceeds its wall time.
        let (cpu, wall) = (&m.cpu_times, &m.times);
        let phases = [(cpu.prep_s, wall.prep_s), (cpu.shuffle_s, wall.shuffle_s), (cpu.forward_s, wall.forward_s), (cpu.backward_s, wall.backward_s), (cpu.optimizer_s, wall.optimizer_s)];
        assert!(phases.iter().all(|&(c, w)| c >= 0.0 && c <= w + 2e-3), "update {u}: cpu {cpu:?} against wall {wall:?}");
        let sum: f64 = phases.iter().map(|p| p.0).sum();
        assert!(sum <= m.update_cpu_seconds + 2e-3 && m.update_cpu_seconds <= m.update_seconds + 2e-3, "update {u}: phases {sum} s, update cpu {} s, wall {} s", m.update_cpu_seconds, m.update_seconds);
        eprintln!(
            "update {u}: sampled reward {mean:.3}, kl {:.4}, clipfrac {:.3}",
            m.approx_kl, m.clipfrac
        );
        last = Some(m);
    }
    let after = deterministic_reward(&policy_of(&ppo));
    let secs = start.elapsed().as_secs_f64();
    let first: f64 = sampled[..3].iter().sum::<f64>() / 3.0;
    let final_: f64 = sampled[updates - 3..].iter().sum::<f64>() / 3.0;
    println!(
        "deterministic reward {before:.3} -> {after:.3}; sampled reward {first:.3} -> {final_:.3}; \
         {updates} updates of {} samples in {secs:.2} s; last {last:?}",
        4 * STEPS * N_ENVS
    );
    assert_eq!(ppo.version(), updates as u64);

    // Margins. The initial policy's mean is ≈ 0 (head gain 0.01), so its deterministic reward
    // is ≈ −E‖g‖² = −2/3 (measured on 1,000 fixed targets, sampling error ≈ ±0.02). Requiring
    // −0.15 needs the mean action to track the target: a policy whose mean ignores the target
    // cannot do better than −2/3, whatever its luck, because the evaluation targets are fixed
    // and independent of training. The sampled reward starts near −2.4 (σ = 1, actions clipped
    // at ±2); requiring a gain of 0.5 between the first and last 3-update averages (3,072
    // samples each, standard error ≈ 0.03) cannot come from noise either.
    assert!(
        (before + 2.0 / 3.0).abs() < 0.1,
        "initial deterministic reward {before}"
    );
    assert!(
        after > -0.15,
        "deterministic reward only went from {before:.3} to {after:.3}"
    );
    assert!(
        final_ > first + 0.5,
        "sampled reward only went from {first:.3} to {final_:.3}"
    );
}

/// `min_log_std` holds the policy's σ at its floor while the reward (concave in the action)
/// pays it to narrow: without the floor the same run ends below it, and with the floor
/// released halfway (`min_log_std_release`) it ends below the floor again; pinned to the
/// released floor (`pin_log_std`) it ends on the floor's schedule.
#[test]
fn the_log_std_floor_holds_while_the_policy_narrows() {
    const FLOOR: f32 = -0.1;
    let final_log_std = |floor: PpoConfig| {
        let cfg = PpoConfig { seed: 7, num_minibatches: 8, ..floor };
        let mut ppo = Ppo::new(cfg.clone(), cfg.net_spec(DIM as u32, DIM as u32)).unwrap();
        let mut actors = [Envs::new("actor-0", 1), Envs::new("actor-1", 2)];
        let updates = 20;
        for u in 0..updates {
            let (fragments, rewards) = collect(&ppo, &mut actors);
            ppo.update(&fragments, &rewards, u as f64 / updates as f64).unwrap();
        }
        let log_std: Vec<f32> = policy_of(&ppo).net().log_std().to_vec1().unwrap();
        log_std
    };
    let held = PpoConfig { min_log_std: Some(f64::from(FLOOR)), ..PpoConfig::default() };
    let released = PpoConfig { min_log_std_release: Some(0.5), ..held.clone() };
    // Pinned, the released floor falling to −3 is a ceiling too: σ ends on the schedule's value
    // at the last update (progress 0.95), far below where the free policy narrows to.
    let pinned = PpoConfig { min_log_std_end: -3.0, pin_log_std: true, ..released.clone() };
    let on_schedule = pinned.min_log_std_at(0.95).unwrap() as f32;
    let (free, floored) = (final_log_std(PpoConfig::default()), final_log_std(held));
    let (after_release, after_pin) = (final_log_std(released), final_log_std(pinned));
    eprintln!("log σ after 20 updates: {free:?} free, {floored:?} with the floor {FLOOR}, {after_release:?} with it released at update 10, {after_pin:?} pinned to it (schedule {on_schedule})");
    assert!(free.iter().all(|&s| s < FLOOR), "{free:?}");
    assert!(floored.iter().all(|&s| s == FLOOR), "{floored:?}");
    assert!(after_release.iter().all(|&s| s < FLOOR), "{after_release:?}");
    assert!(free.iter().all(|&s| s > on_schedule + 0.5), "the free policy {free:?} must narrow less than the schedule");
    assert!(after_pin.iter().all(|&s| s == on_schedule), "{after_pin:?} vs {on_schedule}");
    let bad = PpoConfig { min_log_std: Some(0.5), ..PpoConfig::default() };
    let err = Ppo::new(bad.clone(), bad.net_spec(2, 2)).unwrap_err().to_string();
    assert!(err.contains("min_log_std"), "{err}");
}
