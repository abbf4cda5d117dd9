//! RL correctness shown by learning, on real MuJoCo over real zenoh: a short
//! PPO run on the Pusher dense reward must beat the random and the zero
//! policies' returns by a wide margin.
//!
//! Why it cannot pass by chance: over 100 episodes the uniform random policy
//! returns −149 ± 1.5 (standard error), and the zero policy −54.5 ± 0.3 (its
//! control cost is 0; only the object–goal and object–hand distances count).
//! PPO's initial policy has a near-zero mean action (policy head gain 0.01),
//! so its deterministic evaluation starts at about the zero policy's −54.
//! Reaching ≥ 10 above that on 20 evaluation episodes needs the hand to move
//! toward the object and push it, which only learning produces.
//!
//! Budget: at 120k env steps the final return over runs on a 2.0 GHz Xeon VM was
//! −31.4 … −42.4 (9 runs, mean −36.4) and a clean-clone `.ci/run` got −44.9, under
//! the bar; at 160k −31.2, −32.1, −31.8, −35.0 (~3 sd above it), for ~5 s more.

mod common;


#[test]
fn ppo_learns_pusher_dense_reward_on_a_small_budget() {
    let dir = common::temp_dir("learning");
    let cfg = trgail::config::TrainConfig {
        algo: trgail::config::Algo::Ppo,
        reward: trgail_learner::RewardKind::Dense,
        steps: 160_000,
        actors: 2,
        envs_per_actor: 8,
        fragment_steps: 64,
        max_policy_lag: 1,
        checkpoint_every: 0,
        eval_episodes: 20,
        ..Default::default()
    };
    let s = common::embedded(&cfg, &dir, None).unwrap();
    let ret = s["final_eval"]["mean_return"].as_f64().unwrap();
    eprintln!("final deterministic return {ret:.1} after {} steps, {:.0} steps/s", s["env_steps"], s["env_steps_per_s"]);
    assert!(ret > -44.0, "PPO did not learn: {s}");
    // The learning curve shows it too: the last window's return beats the first by far.
    let csv = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    let returns: Vec<f64> = csv
        .lines()
        .skip(1)
        .filter_map(|l| l.split(',').nth(6)?.parse().ok())
        .filter(|r: &f64| r.is_finite())
        .collect();
    let (first, last) = (returns[0], *returns.last().unwrap());
    assert!(last > first + 30.0, "training return {first:.1} -> {last:.1}");
}
