//! `trgail bench env`: the environment's step rate against the raw limit.
//!
//! Three loops on the same model, measured in the same run:
//! - env: a `VecEnv` of N envs on K threads with uniform random actions
//!   (clipping, 5 MuJoCo steps, kinematics, observation, rewards, auto-reset);
//! - raw: K threads, each looping bare `mj_step` over its share of N states,
//!   with random controls changed every 5 steps and a reset every 500 steps
//!   (the same physics regime as the env loop, none of its bookkeeping);
//! - env and raw on 1 thread, when K > 1, for the scaling ratios (the raw
//!   one shows what the machine itself gives).
//!
//! The loops run in alternating rounds of 100 ms, so a change in machine
//! speed during the run affects every loop alike.
//!
//! `ratio` = env_steps_per_s × frame_skip / raw_mj_steps_per_s.

use super::{load_task, print_json};
use crate::cli::BenchEnvArgs;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::json;
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};
use trgail_actor::mujoco::Data;
use trgail_actor::eval::{BatchPolicy, ScriptedPolicy};
use trgail_actor::{TaskModel, VecEnv, ACT_DIM, EPISODE_STEPS, FRAME_SKIP};

/// Length of one measuring round; the loops alternate round by round so
/// that drifts in machine speed hit all of them alike.
const ROUND: Duration = Duration::from_millis(100);

/// Runs the benchmark and prints its figures.
pub fn run(args: &BenchEnvArgs) -> anyhow::Result<()> {
    let tm = load_task(&args.task)?;
    let (n, k) = (args.envs as usize, args.threads as usize);
    let mut env = EnvLoop::new(&tm, n, k)?;
    let mut raw = RawLoop::new(&tm, n, k)?;
    let mut single = if k > 1 {
        Some((EnvLoop::new(&tm, n, 1)?, RawLoop::new(&tm, n, 1)?))
    } else {
        None
    };
    // Warm-up, then interleaved rounds.
    env.run_for(ROUND)?;
    raw.run_for(ROUND)?;
    let rounds = ((args.seconds / ROUND.as_secs_f64()).ceil() as usize).max(1);
    let [mut e, mut r, mut s, mut sr] = [(); 4].map(|_| Rate::default());
    for _ in 0..rounds {
        e.add(env.run_for(ROUND)?);
        r.add(raw.run_for(ROUND)?);
        if let Some((env1, raw1)) = single.as_mut() {
            s.add(env1.run_for(ROUND)?);
            sr.add(raw1.run_for(ROUND)?);
        }
    }
    let (env_rate, raw_rate) = (e.per_s(), r.per_s());
    let ratio = env_rate * FRAME_SKIP as f64 / raw_rate;
    let single = single.map(|_| s.per_s());
    let raw_single = single.map(|_| sr.per_s());
    let v = json!({
        "task": tm.task.name(),
        "envs": n,
        "threads": k,
        "seconds": args.seconds,
        "rounds": rounds,
        "frame_skip": FRAME_SKIP,
        "env_steps_per_s": env_rate,
        "raw_mj_steps_per_s": raw_rate,
        "ratio": ratio,
        "env_steps_per_s_1_thread": single,
        "thread_scaling": single.map(|s| env_rate / s),
        "raw_mj_steps_per_s_1_thread": raw_single,
        "raw_thread_scaling": raw_single.map(|s| raw_rate / s),
    });
    if args.json {
        return print_json(&v);
    }
    println!("task {}  envs {n}  threads {k}  {rounds} interleaved rounds of {} ms", tm.task, ROUND.as_millis());
    println!("env steps/s        {env_rate:>12.0}");
    println!(
        "raw mj_step/s      {raw_rate:>12.0}   (= {:.0} env steps/s at frame skip {FRAME_SKIP})",
        raw_rate / FRAME_SKIP as f64
    );
    println!("ratio              {ratio:>12.3}   (env x frame skip / raw)");
    if let (Some(s), Some(rs)) = (single, raw_single) {
        println!("1-thread env/s     {s:>12.0}   env scaling {:.2}x", env_rate / s);
        println!("1-thread raw/s     {rs:>12.0}   raw scaling {:.2}x (what the machine gives)", raw_rate / rs);
    }
    Ok(())
}

/// Steps and seconds summed over rounds.
#[derive(Debug, Default)]
struct Rate {
    steps: u64,
    secs: f64,
}

impl Rate {
    fn add(&mut self, (steps, secs): (u64, f64)) {
        self.steps += steps;
        self.secs += secs;
    }
    fn per_s(&self) -> f64 {
        self.steps as f64 / self.secs
    }
}

/// A VecEnv stepped with uniform random actions.
struct EnvLoop {
    venv: VecEnv,
    policy: ScriptedPolicy,
    obs: Vec<f32>,
    actions: Vec<f32>,
}

impl EnvLoop {
    fn new(tm: &Arc<TaskModel>, n: usize, k: usize) -> anyhow::Result<EnvLoop> {
        let mut venv = VecEnv::new(tm.clone(), n, k, 1)?;
        let obs = venv.reset()?.to_vec();
        Ok(EnvLoop {
            venv,
            policy: ScriptedPolicy::random(tm, 1),
            obs,
            actions: vec![0.0; n * ACT_DIM],
        })
    }

    /// Env steps taken and seconds spent in about `dur`.
    fn run_for(&mut self, dur: Duration) -> anyhow::Result<(u64, f64)> {
        let start = Instant::now();
        let mut steps = 0u64;
        while start.elapsed() < dur {
            self.policy.act(&self.obs, &mut self.actions)?;
            let s = self.venv.step(&self.actions)?;
            self.obs.copy_from_slice(s.obs);
            steps += self.venv.len() as u64;
        }
        Ok((steps, start.elapsed().as_secs_f64()))
    }
}

/// Bare `mj_step` over `n` states split across `k` threads, with random
/// controls changed every frame-skip steps and a reset every episode length.
/// Like the VecEnv, it uses the caller's thread plus k−1 persistent threads.
struct RawLoop {
    tm: Arc<TaskModel>,
    local: RawGroup,
    workers: Vec<RawWorker>,
}

/// The states one thread steps, with that thread's RNG and step count.
struct RawGroup {
    datas: Vec<Data>,
    rng: ChaCha8Rng,
    steps: u64,
}

struct RawWorker {
    go: mpsc::Sender<Duration>,
    done: mpsc::Receiver<anyhow::Result<u64>>,
}

impl RawLoop {
    fn new(tm: &Arc<TaskModel>, n: usize, k: usize) -> anyhow::Result<RawLoop> {
        let k = k.min(n);
        let mut groups = Vec::with_capacity(k);
        for t in 0..k {
            let count = (t + 1) * n / k - t * n / k;
            let datas = (0..count)
                .map(|_| Data::new(tm.model.clone()))
                .collect::<Result<Vec<_>, _>>()?;
            groups.push(RawGroup {
                datas,
                rng: ChaCha8Rng::seed_from_u64(t as u64),
                steps: 0,
            });
        }
        let local = groups.remove(0);
        let workers = groups
            .into_iter()
            .map(|mut g| {
                let (go, go_rx) = mpsc::channel::<Duration>();
                let (done_tx, done) = mpsc::channel();
                let tm = tm.clone();
                // The thread ends when `go` is dropped with the loop.
                std::thread::spawn(move || {
                    while let Ok(dur) = go_rx.recv() {
                        if done_tx.send(raw_steps(&tm, &mut g, dur)).is_err() {
                            return;
                        }
                    }
                });
                RawWorker { go, done }
            })
            .collect();
        Ok(RawLoop {
            tm: tm.clone(),
            local,
            workers,
        })
    }

    /// mj_steps taken (all threads) and seconds spent in about `dur`.
    fn run_for(&mut self, dur: Duration) -> anyhow::Result<(u64, f64)> {
        let start = Instant::now();
        for w in &self.workers {
            w.go.send(dur).map_err(|_| anyhow::anyhow!("raw benchmark thread stopped"))?;
        }
        let mut total = raw_steps(&self.tm, &mut self.local, dur)?;
        for w in &self.workers {
            total += w.done.recv().map_err(|_| anyhow::anyhow!("raw benchmark thread stopped"))??;
        }
        Ok((total, start.elapsed().as_secs_f64()))
    }
}

fn raw_steps(tm: &TaskModel, g: &mut RawGroup, dur: Duration) -> anyhow::Result<u64> {
    let RawGroup { datas, rng, steps } = g;
    // Control range per actuator index (the task maps arm joints to actuators).
    let mut range = vec![(0.0, 0.0); tm.model.nu()];
    for k in 0..ACT_DIM {
        range[tm.arm_actuator[k]] = (tm.ctrl_lo[k], tm.ctrl_hi[k]);
    }
    let reset_every = (EPISODE_STEPS * FRAME_SKIP) as u64;
    let start = Instant::now();
    let mut taken = 0u64;
    while start.elapsed() < dur {
        // Same access pattern as the env loop: FRAME_SKIP steps per state in a row.
        for d in datas.iter_mut() {
            for (c, &(lo, hi)) in d.ctrl_mut().iter_mut().zip(&range) {
                *c = rng.random_range(lo..=hi);
            }
            if *steps % reset_every == 0 {
                d.reset()?;
            }
            d.step(FRAME_SKIP)?;
        }
        *steps += FRAME_SKIP as u64;
        taken += FRAME_SKIP as u64 * datas.len() as u64;
    }
    Ok(taken)
}
