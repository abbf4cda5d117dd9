//! Throughput of `Ppo::update` on batches of the arm tasks' shape (23-dim observations, 7-dim
//! actions, 100-step episodes), default config (10 epochs × 32 minibatches): by default the
//! batch `trgail bench train` updates on (2 actors × 8 envs × 256 steps = 4,096 transitions,
//! minibatches of 128); `BENCH_ENVS` and `BENCH_STEPS` set envs per actor and steps.
//!
//! ```sh
//! RAYON_NUM_THREADS=1 cargo run --release -p trgail-learner --example bench_update
//! RAYON_NUM_THREADS=2 cargo run --release -p trgail-learner --example bench_update
//! ```

use std::time::Instant;

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use trgail_learner::{Ppo, PpoConfig};
use trgail_nets::InferencePolicy;
use trgail_proto::{Header, RolloutFragment};

/// `count` fragments of `n_envs × steps` from `policy` on random observations, episodes
/// truncated every 100 steps.
fn fragments(
    policy: &InferencePolicy,
    count: usize,
    n_envs: usize,
    steps: usize,
    rng: &mut StdRng,
) -> Vec<RolloutFragment> {
    let (od, ad) = (23, 7);
    (0..count)
        .map(|k| {
            let n = n_envs * steps;
            let obs: Vec<f32> = (0..n * od).map(|_| rng.random_range(-2.0..2.0)).collect();
            let (mut action, mut logp) = (vec![0.0; n * ad], vec![0.0; n]);
            policy
                .act(&obs, false, rng, &mut action, &mut logp)
                .expect("shapes match");
            let truncated: Vec<bool> = (0..n)
                .map(|i| ((k * steps) + i / n_envs) % 100 == 99)
                .collect();
            let final_obs_index: Vec<u32> =
                (0..n as u32).filter(|&i| truncated[i as usize]).collect();
            RolloutFragment {
                header: Header::new("bench", format!("actor-{}", k % 4), k as u64),
                policy_version: policy.version(),
                n_envs: n_envs as u32,
                steps: steps as u32,
                obs_dim: od as u32,
                act_dim: ad as u32,
                obs,
                action,
                logp,
                task_reward: (0..n)
                    .map(|_| f32::from(u8::from(rng.random_bool(0.2))))
                    .collect(),
                dense_reward: (0..n).map(|_| rng.random_range(-1.0..0.0)).collect(),
                terminated: vec![false; n],
                final_obs: (0..final_obs_index.len() * od)
                    .map(|_| rng.random_range(-2.0..2.0))
                    .collect(),
                final_obs_index,
                truncated,
                next_obs: (0..n_envs * od)
                    .map(|_| rng.random_range(-2.0..2.0))
                    .collect(),
            }
        })
        .collect()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let threads = std::env::var("RAYON_NUM_THREADS").unwrap_or_else(|_| "unset".into());
    let cfg = PpoConfig::default();
    let mut ppo = Ppo::new(cfg.clone(), cfg.net_spec(23, 7))?;
    let mut rng = StdRng::seed_from_u64(0);
    let var = |name: &str, default: usize| std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default);
    let (envs, steps) = (var("BENCH_ENVS", 8), var("BENCH_STEPS", 256));
    let updates = 8;
    let mut rates = Vec::new();
    for u in 0..updates {
        let policy =
            InferencePolicy::from_snapshot(&ppo.snapshot(Header::new("bench", "learner", u))?)?;
        let batch = fragments(&policy, 2, envs, steps, &mut rng);
        let rewards: Vec<Vec<f32>> = batch.iter().map(|f| f.dense_reward.clone()).collect();
        let t = Instant::now();
        let m = ppo.update(&batch, &rewards, u as f64 / updates as f64)?;
        let s = t.elapsed().as_secs_f64();
        rates.push(m.samples as f64 / s);
        println!(
            "update {u}: {} samples in {s:.3} s = {:.0} samples/s ({} epochs; pg {:.4} v {:.4} kl {:.4} clipfrac {:.3})",
            m.samples,
            m.samples as f64 / s,
            m.epochs,
            m.policy_loss,
            m.value_loss,
            m.approx_kl,
            m.clipfrac
        );
    }
    rates.sort_by(f64::total_cmp);
    println!(
        "RAYON_NUM_THREADS={threads}: median {:.0} samples/s per update (10 epochs)",
        rates[rates.len() / 2]
    );
    Ok(())
}
