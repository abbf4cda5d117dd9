//! `trgail bench env`: the environment's step rate against the raw limit.
//!
//! Three loops on the same model, measured in the same run:
//! - env: a `VecEnv` of N envs on K threads with uniform random actions
//!   (clipping, 5 MuJoCo steps, kinematics, observation, rewards, auto-reset);
//! - raw: K threads, each looping bare `mj_step` over its share of N states,
//!   with random controls changed every 5 steps and a reset every 500 steps
//!   (the same physics regime as the env loop, none of its bookkeeping);
//! - env on 1 thread, when K > 1, for the scaling ratio.
//!
//! `ratio` = env_steps_per_s × frame_skip / raw_mj_steps_per_s.

use super::{load_task, print_json};
use crate::cli::BenchEnvArgs;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::json;
use std::sync::Arc;
use std::time::{Duration, Instant};
use trgail_actor::mujoco::Data;
use trgail_actor::rollout::{BatchPolicy, ScriptedPolicy};
use trgail_actor::{TaskModel, VecEnv, ACT_DIM, EPISODE_STEPS, FRAME_SKIP};

/// Runs the benchmark and prints its figures.
pub fn run(args: &BenchEnvArgs) -> anyhow::Result<()> {
    let tm = load_task(&args.task)?;
    let (n, k) = (args.envs as usize, args.threads as usize);
    let secs = Duration::from_secs_f64(args.seconds);
    let env_rate = env_steps_per_s(&tm, n, k, secs)?;
    let raw_rate = raw_mj_steps_per_s(&tm, n, k, secs)?;
    let ratio = env_rate * FRAME_SKIP as f64 / raw_rate;
    let single = if k > 1 { Some(env_steps_per_s(&tm, n, 1, secs)?) } else { None };
    let v = json!({
        "task": tm.task.name(),
        "envs": n,
        "threads": k,
        "seconds": args.seconds,
        "frame_skip": FRAME_SKIP,
        "env_steps_per_s": env_rate,
        "raw_mj_steps_per_s": raw_rate,
        "ratio": ratio,
        "env_steps_per_s_1_thread": single,
        "thread_scaling": single.map(|s| env_rate / s),
    });
    if args.json {
        return print_json(&v);
    }
    println!("task {}  envs {n}  threads {k}  {:.1} s per loop", tm.task, args.seconds);
    println!("env steps/s        {env_rate:>12.0}");
    println!("raw mj_step/s      {raw_rate:>12.0}   (= {:.0} env steps/s at frame skip {FRAME_SKIP})", raw_rate / FRAME_SKIP as f64);
    println!("ratio              {ratio:>12.3}   (env x frame skip / raw)");
    if let Some(s) = single {
        println!("1-thread env/s     {s:>12.0}   scaling {:.2}x", env_rate / s);
    }
    Ok(())
}

/// Steps a VecEnv with random actions for `secs` (after a short warm-up).
fn env_steps_per_s(tm: &Arc<TaskModel>, n: usize, k: usize, secs: Duration) -> anyhow::Result<f64> {
    let mut venv = VecEnv::new(tm.clone(), n, k, 1)?;
    let mut policy = ScriptedPolicy::random(tm, 1);
    let mut obs = venv.reset()?.to_vec();
    let mut actions = vec![0.0f32; n * ACT_DIM];
    let mut steps = 0u64;
    let mut run_for = |dur: Duration, steps: &mut u64| -> anyhow::Result<f64> {
        let start = Instant::now();
        loop {
            for _ in 0..10 {
                policy.act(&obs, &mut actions);
                let s = venv.step(&actions)?;
                obs.copy_from_slice(s.obs);
                *steps += n as u64;
            }
            if start.elapsed() >= dur {
                return Ok(start.elapsed().as_secs_f64());
            }
        }
    };
    run_for(secs / 10, &mut steps)?;
    steps = 0;
    let t = run_for(secs, &mut steps)?;
    Ok(steps as f64 / t)
}

/// Bare `mj_step` on `k` threads over `n` states of the same model.
fn raw_mj_steps_per_s(tm: &Arc<TaskModel>, n: usize, k: usize, secs: Duration) -> anyhow::Result<f64> {
    let k = k.min(n);
    let results: Vec<anyhow::Result<(u64, f64)>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..k)
            .map(|t| {
                let count = (t + 1) * n / k - t * n / k;
                s.spawn(move || raw_thread(tm, count, t as u64, secs))
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|_| Err(anyhow::anyhow!("raw benchmark thread panicked"))))
            .collect()
    });
    let mut total = 0.0;
    for r in results {
        let (steps, t) = r?;
        total += steps as f64 / t;
    }
    Ok(total)
}

fn raw_thread(tm: &TaskModel, count: usize, seed: u64, secs: Duration) -> anyhow::Result<(u64, f64)> {
    let mut datas = (0..count)
        .map(|_| Data::new(tm.model.clone()))
        .collect::<Result<Vec<_>, _>>()?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    // Control range per actuator index (the task maps arm joints to actuators).
    let mut range = vec![(0.0, 0.0); tm.model.nu()];
    for k in 0..ACT_DIM {
        range[tm.arm_actuator[k]] = (tm.ctrl_lo[k], tm.ctrl_hi[k]);
    }
    let reset_every = (EPISODE_STEPS * FRAME_SKIP) as u64;
    let mut run_for = |dur: Duration| -> anyhow::Result<(u64, f64)> {
        let start = Instant::now();
        let mut steps = 0u64;
        loop {
            // Same access pattern as the env loop: FRAME_SKIP steps per state in a row.
            for d in datas.iter_mut() {
                for (c, &(lo, hi)) in d.ctrl_mut().iter_mut().zip(&range) {
                    *c = rng.random_range(lo..=hi);
                }
                if steps % reset_every == 0 {
                    d.reset()?;
                }
                d.step(FRAME_SKIP)?;
            }
            steps += FRAME_SKIP as u64;
            if start.elapsed() >= dur {
                return Ok((steps * count as u64, start.elapsed().as_secs_f64()));
            }
        }
    };
    run_for(secs / 10)?;
    run_for(secs)
}
