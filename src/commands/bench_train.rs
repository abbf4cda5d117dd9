//! `trgail bench train`: training end to end over zenoh against its own no-learning limit
//! and, for an imitation algorithm, against PPO.
//!
//! Measurements in the same run, each in `--windows` windows of `--seconds / windows`,
//! interleaved with the order reversed every round (pure env, end to end[, PPO] | [PPO,] end
//! to end, pure env | …), so a drift or swing in the machine's speed hits every side of a
//! ratio alike:
//! - **end to end**: the embedded training (learner + actors on one shared zenoh
//!   session, delivery in-process); `env_steps_per_s` counts the env steps the learner
//!   consumed from its first update to its last, over all its windows (the start-up before
//!   the first update, a fixed cost, is `windows.startup_s`);
//! - **pure env**: the same actors (same envs, threads and policy inference
//!   with the initial snapshot), stepping with no learning and no transport;
//! - with `--algo trgail|gail|bc+ppo`: the same end-to-end run with `--algo ppo` as the
//!   baseline, and `ratio_vs_ppo` (the discriminator must not be the bottleneck).
//!
//! The JSON also shows where the time went in the first end-to-end window (`profile`; the
//! per-step and roofline figures add up every end-to-end window): the
//! learner's wall seconds by phase
//! (waiting for fragments, scoring them with D, the update's prep / shuffle / forward /
//! backward / optimizer, publishing, reporting), the actors' inference / env stepping /
//! publishing / waiting seconds, the discriminator's training and publishing, and every
//! role's CPU seconds against the process's. `roofline` sets the update's GFLOP/s against
//! bare loops of the same matrix products (candle's matmul and the learner's own kernels),
//! measured last in the same run, alone and again beside the pure-env threads (the cores
//! shared as in a run: what a GEMM gets per CPU second there), and with a bare loop of the
//! update's element-wise work on top, the learner's floor. `windows.steal_share` is the share of the machine's CPU
//! time the hypervisor took in each window, in the order they ran (a shared VM's noise,
//! named). `per_env_step` puts every role's CPU µs, instructions and
//! cycles per env step (hardware counters where the machine has them) beside the pure loop's,
//! and models `ratio` from them: whether the gap is the actors' or the learner's, and whether
//! it is more work or the same work in more cycles.

use super::print_json;
use crate::run::embedded::train_embedded;
use crate::run::{RunContext, Timeouts};
use crate::cli::BenchTrainArgs;
use crate::config::{Algo, TrainConfig};
use crate::run::counters::ThreadCounts;
use crate::run::cpu::{process_cpu_s, MachineTicks, ThreadStart};
use serde_json::{json, Value};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use trgail_actor::eval::{BatchPolicy, SnapshotPolicy};
use trgail_actor::{env_seed, TaskModel, VecEnv, ACT_DIM, OBS_DIM};
use trgail_learner::Ppo;
use trgail_nets::InferencePolicy;
use trgail_proto::NetSpec;
use trgail_proto::Header;

/// Runs both measurements and prints them.
pub fn run(args: &BenchTrainArgs) -> anyhow::Result<()> {
    let mut cfg = TrainConfig {
        algo: args.algo,
        task: args.task.name().into(),
        steps: u64::MAX / 2,
        checkpoint_every: 0,
        eval_episodes: 1,
        ..TrainConfig::default()
    };
    args.actor.apply(&mut cfg);
    cfg.validate()?;
    let tmp;
    let run_dir = match &args.run_dir {
        Some(d) => d.clone(),
        None => {
            tmp = std::env::temp_dir().join(format!("trgail-bench-train-{}", std::process::id()));
            tmp.clone()
        }
    };
    // Interleaved windows, the order reversed every round (A B, B A, A B, …): a drift of
    // the machine's speed hits every side alike, and more, shorter windows average out the
    // swings of a shared VM (two threads' rate here moves ±20 % within seconds).
    let rounds = args.windows.max(2) as usize;
    let window_s = args.seconds / rounds as f64;
    let ppo_cfg = TrainConfig { algo: Algo::Ppo, ..cfg.clone() };
    let with_baseline = cfg.algo != Algo::Ppo;
    // The share of the machine's CPU time the hypervisor took in each window, in order.
    let mut steal = Vec::new();
    let (mut pures, mut trains, mut ppos) = (Vec::new(), Vec::new(), Vec::new());
    for round in 0..rounds {
        let mut sides = vec![Side::Pure, Side::Train];
        if with_baseline {
            sides.push(Side::Ppo);
        }
        if round % 2 == 1 {
            sides.reverse();
        }
        let n = round + 1;
        for side in sides {
            match side {
                Side::Pure => pures.push(windowed(&mut steal, || pure_env_run(&cfg, window_s))?),
                Side::Train => trains.push(windowed(&mut steal, || timed_run(&cfg, &run_dir.join(n.to_string()), window_s))?),
                Side::Ppo => ppos.push(windowed(&mut steal, || timed_run(&ppo_cfg, &run_dir.join(format!("ppo-{n}")), window_s))?),
            }
        }
    }
    // The roofline last, once every window's threads have stopped.
    let spec = NetSpec { obs_dim: OBS_DIM as u32, act_dim: ACT_DIM as u32, hidden: cfg.ppo.hidden.clone(), ..NetSpec::default() };
    let rows = cfg.samples_per_update().div_ceil(cfg.ppo.num_minibatches.max(1));
    let beside_envs = host_loops_beside_envs(&cfg, &spec, rows, 2.0)?;
    let gemm = Gemm {
        candle: super::roofline::gemm_gflops(&spec, rows, 2.0)?,
        host: super::roofline::host_gemm_gflops(&spec, rows, 2.0),
        elementwise_s: super::roofline::host_elementwise_s(&spec, rows, 1.0)?,
        beside_envs,
    };
    let pure_all = pures.iter().skip(1).fold(pures[0], |a, b| a.merged(b));
    let pure = pure_all.steps_per_s();
    let all = |runs: &[Value]| steps_per_s(&runs.iter().collect::<Vec<_>>());
    let e2e = all(&trains);
    let windows = json!({
        "seconds_each": window_s,
        "pure_env_steps_per_s": pures.iter().map(PureRun::steps_per_s).collect::<Vec<_>>(),
        "env_steps_per_s": trains.iter().map(|t| steps_per_s(&[t])).collect::<Vec<_>>(),
        "startup_s": trains.iter().map(|t| t["startup_s"].clone()).collect::<Vec<_>>(),
        "ppo_env_steps_per_s": with_baseline.then(|| ppos.iter().map(|t| steps_per_s(&[t])).collect::<Vec<_>>()),
        "steal_share": steal,
    });
    let baseline = with_baseline.then(|| all(&ppos));
    let summary = &trains[0];
    // Every end-to-end window's counts together, for the figures per step and per CPU second.
    let costs = trains.iter().skip(1).fold(summary.clone(), |a, b| sum_numbers(&a, b));
    let mut v = json!({
        "task": args.task.name(),
        "algo": cfg.algo.name(),
        "actors": cfg.actors,
        "envs_per_actor": cfg.envs_per_actor,
        "fragment_steps": cfg.fragment_steps,
        "max_policy_lag": cfg.max_policy_lag,
        "seconds": args.seconds,
        "env_steps_per_s": e2e,
        "pure_env_steps_per_s": pure,
        "ratio": e2e / pure,
        "windows_per_side": rounds,
        "env_steps": costs["env_steps"].as_u64().unwrap_or(0),
        "updates": costs["updates"].as_u64().unwrap_or(0),
        "windows": windows,
        "profile": profile(summary),
        "roofline": roofline(&costs["profile"], &spec, rows, &gemm),
        "per_env_step": per_env_step(&costs, &pure_all, super::roofline::update_flops_per_sample_epoch(&spec), rows, &gemm),
    });
    if let Some(ppo) = baseline {
        v["ppo_env_steps_per_s"] = json!(ppo);
        v["ratio_vs_ppo"] = json!(e2e / ppo.max(1e-9));
    }
    if args.json {
        return print_json(&v);
    }
    println!("{}", serde_json::to_string_pretty(&v)?);
    Ok(())
}

/// Runs one measurement window and appends the share of the machine's CPU time stolen
/// during it to `steal` (`None` where `/proc/stat` cannot be read).
fn windowed<T>(steal: &mut Vec<Option<f64>>, f: impl FnOnce() -> anyhow::Result<T>) -> anyhow::Result<T> {
    let before = MachineTicks::now();
    let v = f()?;
    steal.push(before.zip(MachineTicks::now()).map(|(a, b)| a.steal_share(&b)));
    Ok(v)
}

/// Where the run's time went: the learner's wall time by phase, the actors' and the
/// discriminator's own figures, and the CPU seconds of every role's thread against the
/// process's (the rest: zenoh's threads, decoding in subscriber callbacks).
fn profile(summary: &Value) -> Value {
    let cpu = |v: &Value| v["cpu_s"].as_f64().unwrap_or(0.0);
    let process = summary["process_cpu_s"].as_f64().unwrap_or(f64::NAN);
    let actors: f64 = summary["actors"].as_array().map_or(0.0, |a| a.iter().map(cpu).sum());
    let roles = [
        ("learner", cpu(summary)),
        ("actors", actors),
        ("discriminator", cpu(&summary["discriminator"])),
        ("expert_stream", cpu(&summary["expert_stream"])),
        ("recorder", cpu(&summary["log"])),
    ];
    let mut cpu_s = serde_json::Map::new();
    cpu_s.insert("process".into(), json!(process));
    for (name, s) in roles {
        cpu_s.insert(name.into(), json!(s));
    }
    cpu_s.insert("other_threads".into(), json!(process - roles.iter().map(|r| r.1).sum::<f64>()));
    let learner = &summary["profile"];
    let wall = summary["wall_s"].as_f64().unwrap_or(f64::NAN);
    // The discriminator's share: its own training thread, and the learner scoring batches.
    let disc_cpu = cpu(&summary["discriminator"]) + learner["reward_s"].as_f64().unwrap_or(0.0);
    json!({
        "learner_wall_s": wall,
        "learner": learner,
        "learner_update_share": learner["update_s"].as_f64().unwrap_or(0.0) / wall.max(1e-9),
        "cpu_s": cpu_s,
        "discriminator_cpu_share": disc_cpu / process.max(1e-9),
        "actors": summary["actors"],
        "discriminator": summary["discriminator"],
    })
}

/// One role's cost per env step: CPU µs (and the kernel's part of it), user-space
/// instructions and cycles, their ratio, and how often the scheduler preempted it per 1,000
/// steps.
fn step_costs(cpu_s: f64, counts: &ThreadCounts, env_steps: f64) -> Value {
    let per = |x: Option<u64>| x.map(|x| x as f64 / env_steps.max(1.0));
    let ipc = match (counts.instructions, counts.cycles) {
        (Some(i), Some(c)) if c > 0 => Some(i as f64 / c as f64),
        _ => None,
    };
    json!({
        "cpu_us": cpu_s / env_steps.max(1.0) * 1e6,
        "system_us": counts.system_s / env_steps.max(1.0) * 1e6,
        "instructions": per(counts.instructions),
        "cycles": per(counts.cycles),
        "ipc": ipc,
        "involuntary_switches_per_1k": counts.involuntary_switches as f64 / env_steps.max(1.0) * 1e3,
    })
}

/// The end-to-end windows' cost per env step by role (`costs`: their summaries' counts
/// summed) against the pure loop's (all its windows), and what `ratio` would be if one part
/// cost what it does in isolation:
/// `ratio ≈ pure / (actors + learner + rest)` (all in CPU µs per step, the machine's cores
/// fully used), with the learner at its roofline (the update's FLOPs at the bare GEMM rate,
/// alone or beside the pure-env threads), at its floor (the roofline plus the bare loop of its
/// element-wise work, per minibatch step of `rows` rows) or the actors at the pure loop's cost
/// — alone, or beside the learner's bare loops (the pure cost times `env_step_sharing_factor`,
/// the pure threads' cost beside those loops over their cost alone just before; `machine`:
/// both parts at what the bare loops cost when they share the cores, the figure no code in
/// the actors or the learner can beat short of doing less work).
fn per_env_step(summary: &Value, pure: &PureRun, flops_per_sample_epoch: f64, rows: usize, gemm: &Gemm) -> Value {
    let actors = summary["actors"].as_array().map(Vec::as_slice).unwrap_or_default();
    let steps = actors.iter().filter_map(|a| a["env_steps"].as_u64()).sum::<u64>() as f64;
    let actor_cpu: f64 = actors.iter().filter_map(|a| a["cpu_s"].as_f64()).sum();
    let actor_counts = actors.iter().map(|a| ThreadCounts::from_json(&a["counters"])).reduce(|a, b| a.plus(&b)).unwrap_or_default();
    let learner_cpu = summary["cpu_s"].as_f64().unwrap_or(f64::NAN);
    let rest_cpu = summary["process_cpu_s"].as_f64().unwrap_or(f64::NAN) - actor_cpu - learner_cpu;
    let us = |cpu: f64| cpu / steps.max(1.0) * 1e6;
    let pure_us = pure.cpu_us();
    let (before, beside) = (&gemm.beside_envs.envs_alone, &gemm.beside_envs.envs_beside);
    // What sharing the cores with the learner's bare loops does to an env step, as a factor
    // on the pure loop's cost; the pure loop's cost in the end-to-end windows times that.
    let sharing = beside.cpu_us() / before.cpu_us().max(1e-9);
    let beside_us = pure_us * sharing;
    let (a, l, r) = (us(actor_cpu), us(learner_cpu), us(rest_cpu));
    let profile = &summary["profile"];
    let sample_epochs = profile["sample_epochs"].as_f64().unwrap_or(0.0);
    let at = |gflops: f64| sample_epochs * flops_per_sample_epoch / (gflops * 1e9).max(1e-9) / steps.max(1.0) * 1e6;
    let (roofline_us, loaded_us) = (at(gemm.peak()), at(gemm.beside_envs.gflops));
    // Minibatch steps per env step, each with one pass of the element-wise loop.
    let per_step = |s: f64| sample_epochs / rows.max(1) as f64 * s / steps.max(1.0) * 1e6;
    let (floor_us, floor_loaded_us) = (roofline_us + per_step(gemm.elementwise_s), loaded_us + per_step(gemm.beside_envs.elementwise_s));
    // The learner's CPU µs per step by phase of its updates, and outside them (waiting,
    // scoring with D, publishing, reporting).
    let mut phases = serde_json::Map::new();
    if let Some(p) = profile["update_cpu"].as_object() {
        for (k, v) in p {
            phases.insert(k.trim_end_matches("_s").into(), json!(us(v.as_f64().unwrap_or(f64::NAN))));
        }
    }
    phases.insert("outside_updates".into(), json!(us(learner_cpu - profile["update_cpu_s"].as_f64().unwrap_or(f64::NAN))));
    json!({
        "pure": pure.costs(),
        "pure_before_learner_loops": before.costs(),
        "pure_beside_learner_loops": beside.costs(),
        "env_step_sharing_factor": sharing,
        "actors": step_costs(actor_cpu, &actor_counts, steps),
        "learner": step_costs(learner_cpu, &ThreadCounts::from_json(&summary["counters"]), steps),
        "learner_cpu_us_by_phase": phases,
        "rest_cpu_us": r,
        "learner_at_roofline_us": roofline_us,
        "learner_at_roofline_beside_envs_us": loaded_us,
        "learner_at_floor_us": floor_us,
        "learner_at_floor_beside_envs_us": floor_loaded_us,
        "ratio_model": pure_us / (a + l + r),
        "ratio_if_learner_at_roofline": pure_us / (a + roofline_us + r),
        "ratio_if_learner_at_roofline_beside_envs": pure_us / (a + loaded_us + r),
        "ratio_if_learner_at_floor": pure_us / (a + floor_us + r),
        "ratio_if_learner_at_floor_beside_envs": pure_us / (a + floor_loaded_us + r),
        "ratio_if_actors_as_pure": pure_us / (pure_us + l + r),
        "ratio_if_actors_as_pure_beside_learner_loops": pure_us / (beside_us + l + r),
        "ratio_machine": pure_us / (beside_us + floor_loaded_us + r),
    })
}

/// `a` with every number that `b` also has at the same place added to it (objects by key,
/// arrays by index); anything else is `a`'s. For the additive counts of several windows'
/// summaries (CPU seconds, steps, counters) — a field that is not a count (a rate, a
/// maximum) comes out meaningless, so only counts are read from the result.
fn sum_numbers(a: &Value, b: &Value) -> Value {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => match (x.as_u64(), y.as_u64()) {
            (Some(x), Some(y)) => json!(x + y),
            _ => json!(x.as_f64().unwrap_or(f64::NAN) + y.as_f64().unwrap_or(f64::NAN)),
        },
        (Value::Object(x), Value::Object(y)) => {
            Value::Object(x.iter().map(|(k, v)| (k.clone(), y.get(k).map_or_else(|| v.clone(), |w| sum_numbers(v, w)))).collect())
        }
        (Value::Array(x), Value::Array(y)) => {
            Value::Array(x.iter().enumerate().map(|(i, v)| y.get(i).map_or_else(|| v.clone(), |w| sum_numbers(v, w))).collect())
        }
        _ => a.clone(),
    }
}

/// GFLOP/s of bare matrix-product loops on the update's shapes, measured in the same run:
/// candle's per wall second (it runs alone, so that is its thread's CPU second too), the
/// learner's kernels per CPU second of their thread.
struct Gemm {
    /// candle's matmul, alone on the machine.
    candle: f64,
    /// The learner's own kernels (`trgail_nets::gemm`), alone on the machine.
    host: f64,
    /// CPU seconds of one minibatch step's element-wise work looped alone
    /// ([`super::roofline::host_elementwise_s`]).
    elementwise_s: f64,
    /// The learner's kernels and element-wise loop again, beside the pure-env threads.
    beside_envs: LoopsBesideEnvs,
}

/// The learner's bare loops with the pure-env threads stepping beside them: the machine as
/// the learner has it in a run (its cores shared, its caches refilled by MuJoCo after every
/// switch), and what that sharing does to the env threads.
struct LoopsBesideEnvs {
    /// The learner's own kernels, GFLOP/s per CPU second of their thread.
    gflops: f64,
    /// CPU seconds of one minibatch step's element-wise work.
    elementwise_s: f64,
    /// The pure-env threads alone, just before, as long as [`Self::envs_beside`]: the two
    /// adjacent, so the VM's drift between windows stays out of their ratio.
    envs_alone: PureRun,
    /// The pure-env threads while the loops ran beside them: what an env step costs when its
    /// cores are shared with the learner's bare kernels (no zenoh, no actor code).
    envs_beside: PureRun,
}

impl Gemm {
    /// The roofline: the faster of the two loops alone.
    fn peak(&self) -> f64 {
        self.candle.max(self.host).max(1e-9)
    }
}

/// [`pure_env_run`] alone for `1.5 × seconds`, then again while
/// [`super::roofline::host_gemm_gflops`] (for `seconds`) and
/// [`super::roofline::host_elementwise_s`] (for half as long) run on this thread, the env
/// steps on as many threads as a run has actors.
fn host_loops_beside_envs(cfg: &TrainConfig, spec: &NetSpec, rows: usize, seconds: f64) -> anyhow::Result<LoopsBesideEnvs> {
    let envs_seconds = 1.5 * seconds;
    let envs_alone = pure_env_run(cfg, envs_seconds)?;
    std::thread::scope(|s| {
        let envs = s.spawn(|| pure_env_run(cfg, envs_seconds));
        let gflops = super::roofline::host_gemm_gflops(spec, rows, seconds);
        let elementwise = super::roofline::host_elementwise_s(spec, rows, 0.5 * seconds);
        let envs_beside = envs.join().map_err(|_| anyhow::anyhow!("the pure-env threads beside the host loops panicked"))??;
        Ok(LoopsBesideEnvs { gflops, elementwise_s: elementwise?, envs_alone, envs_beside })
    })
}

/// The update's throughput against bare GEMM loops on the same shapes: the faster of the two
/// is the roofline.
fn roofline(learner: &Value, spec: &NetSpec, rows: usize, gemm: &Gemm) -> Value {
    let f = |k: &str| learner[k].as_f64().unwrap_or(0.0);
    let fb = |t: &Value| t["forward_s"].as_f64().unwrap_or(0.0) + t["backward_s"].as_f64().unwrap_or(0.0);
    let sample_epochs = f("sample_epochs");
    let flops = sample_epochs * super::roofline::update_flops_per_sample_epoch(spec);
    let peak = gemm.peak();
    // The learner thread's CPU seconds: the GEMM loops run alone on a core, while the
    // update's wall time also holds the time the actors had the core.
    let (cpu, wall) = (f("update_cpu_s"), f("update_s"));
    let update_gflops = flops / cpu.max(1e-9) / 1e9;
    let fb_gflops = flops / fb(&learner["update_cpu"]).max(1e-9) / 1e9;
    json!({
        "minibatch_rows": rows,
        "flops_per_sample_epoch": super::roofline::update_flops_per_sample_epoch(spec),
        "sample_epochs_per_update_cpu_s": sample_epochs / cpu.max(1e-9),
        "update_gflops": update_gflops,
        "update_gflops_wall": flops / wall.max(1e-9) / 1e9,
        "forward_backward_gflops": fb_gflops,
        "forward_backward_gflops_wall": flops / fb(&learner["update"]).max(1e-9) / 1e9,
        "gemm_gflops": gemm.candle,
        "host_gemm_gflops": gemm.host,
        "host_gemm_gflops_beside_envs": gemm.beside_envs.gflops,
        "update_fraction_of_gemm_beside_envs": update_gflops / gemm.beside_envs.gflops.max(1e-9),
        "host_gemm_isa": trgail_nets::gemm::Isa::detect().name(),
        "roofline_gflops": peak,
        "update_fraction_of_gemm": update_gflops / peak,
        "forward_backward_fraction_of_gemm": fb_gflops / peak,
    })
}

/// Env steps per second over several end-to-end windows together, from the first update
/// to the last (the steady rate: the start-up, until the first update, is `startup_s`).
fn steps_per_s(runs: &[&Value]) -> f64 {
    let sum = |k: &str| runs.iter().map(|r| r[k].as_f64().unwrap_or(0.0)).sum::<f64>();
    sum("steady_env_steps") / sum("steady_s").max(1e-9)
}

/// `(env steps, seconds)` between the first and the last row of a run's `metrics.csv`, and the
/// wall seconds of its first row.
fn steady_span(run_dir: &std::path::Path) -> anyhow::Result<(f64, f64, f64)> {
    let path = run_dir.join("metrics.csv");
    let text = std::fs::read_to_string(&path).map_err(|e| anyhow::anyhow!("reading {}: {e}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).ok_or_else(|| anyhow::anyhow!("{} has no {name} column", path.display()));
    let (steps, wall) = (col("env_steps")?, col("wall_s")?);
    let rows: Vec<(f64, f64)> = lines
        .filter_map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            Some((f.get(steps)?.parse().ok()?, f.get(wall)?.parse().ok()?))
        })
        .collect();
    match (rows.first(), rows.last()) {
        (Some(a), Some(b)) if rows.len() >= 2 => Ok((b.0 - a.0, b.1 - a.1, a.1)),
        _ => anyhow::bail!("{}: fewer than two updates in the window; give --seconds more", path.display()),
    }
}

/// The embedded training of `cfg`, stopped after `seconds`; its summary gets the process's
/// CPU seconds over the run as `process_cpu_s`.
fn timed_run(cfg: &TrainConfig, run_dir: &std::path::Path, seconds: f64) -> anyhow::Result<serde_json::Value> {
    let stop = Arc::new(AtomicBool::new(false));
    let timer = {
        let stop = stop.clone();
        std::thread::spawn(move || {
            std::thread::sleep(Duration::from_secs_f64(seconds));
            stop.store(true, Ordering::Relaxed);
        })
    };
    let ctx = RunContext::new(cfg.clone(), run_dir, Timeouts::embedded())?;
    let cpu = process_cpu_s();
    let mut summary = train_embedded(&ctx, None, false, stop)?;
    summary["process_cpu_s"] = json!(process_cpu_s() - cpu);
    let (steps, secs, startup) = steady_span(run_dir)?;
    summary["steady_env_steps"] = json!(steps);
    summary["steady_s"] = json!(secs);
    summary["startup_s"] = json!(startup);
    let _ = timer.join();
    Ok(summary)
}

/// The sides of the comparison, one window each per round.
#[derive(Debug, Clone, Copy)]
enum Side {
    /// The envs and inference alone.
    Pure,
    /// The run under test, end to end.
    Train,
    /// The PPO baseline of an imitation algorithm.
    Ppo,
}

/// The pure-env loop of one window (or several): its wall seconds, steps and what its
/// threads spent.
#[derive(Debug, Clone, Copy)]
struct PureRun {
    seconds: f64,
    env_steps: u64,
    cpu_s: f64,
    counts: ThreadCounts,
}

impl PureRun {
    /// Env steps per wall second.
    fn steps_per_s(&self) -> f64 {
        self.env_steps as f64 / self.seconds.max(1e-9)
    }

    /// Its threads' CPU µs per env step.
    fn cpu_us(&self) -> f64 {
        self.cpu_s / (self.env_steps as f64).max(1.0) * 1e6
    }

    /// Its [`step_costs`].
    fn costs(&self) -> Value {
        step_costs(self.cpu_s, &self.counts, self.env_steps as f64)
    }

    /// Windows together: their seconds, steps and CPU summed.
    fn merged(&self, other: &PureRun) -> PureRun {
        PureRun {
            seconds: self.seconds + other.seconds,
            env_steps: self.env_steps + other.env_steps,
            cpu_s: self.cpu_s + other.cpu_s,
            counts: self.counts.plus(&other.counts),
        }
    }
}

/// The actors' envs with policy inference only: `cfg.actors` threads, `seconds` long.
fn pure_env_run(cfg: &TrainConfig, seconds: f64) -> anyhow::Result<PureRun> {
    let tm = TaskModel::load(cfg.task.parse()?, None)?;
    let spec = NetSpec { obs_dim: OBS_DIM as u32, act_dim: ACT_DIM as u32, ..NetSpec::default() };
    let snap = Ppo::new(cfg.ppo.clone(), spec)?.snapshot(Header::new("bench", "bench", 0))?;
    let steps = Arc::new(AtomicU64::new(0));
    let start = Instant::now();
    let results: Vec<anyhow::Result<(f64, ThreadCounts)>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..cfg.actors)
            .map(|i| {
                let (tm, snap, steps) = (tm.clone(), snap.clone(), steps.clone());
                // Named, so a profiler tells these threads from the learner's and the actors'.
                std::thread::Builder::new().name(format!("pure-{i}")).spawn_scoped(s, move || -> anyhow::Result<(f64, ThreadCounts)> {
                    let n = cfg.envs_per_actor;
                    let mut venv = VecEnv::new(tm, n, cfg.threads_per_actor, env_seed(0, i))?;
                    let mut policy = SnapshotPolicy::new(InferencePolicy::from_snapshot(&snap)?, false, i as u64);
                    let mut obs = venv.reset()?.to_vec();
                    let mut actions = vec![0.0; n * ACT_DIM];
                    let own = ThreadStart::now();
                    while start.elapsed().as_secs_f64() < seconds {
                        policy.act(&obs, &mut actions)?;
                        obs.copy_from_slice(venv.step(&actions)?.obs);
                        steps.fetch_add(n as u64, Ordering::Relaxed);
                    }
                    Ok(own.elapsed())
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| match h {
                Ok(h) => h.join().unwrap_or_else(|_| Err(anyhow::anyhow!("thread panicked"))),
                Err(e) => Err(anyhow::anyhow!("cannot start a pure-env thread: {e}")),
            })
            .collect()
    });
    let threads = results.into_iter().collect::<anyhow::Result<Vec<_>>>()?;
    let env_steps = steps.load(Ordering::Relaxed);
    Ok(PureRun {
        seconds: start.elapsed().as_secs_f64(),
        env_steps,
        cpu_s: threads.iter().map(|t| t.0).sum(),
        counts: threads.iter().map(|t| t.1).reduce(|a, b| a.plus(&b)).unwrap_or_default(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn window_counts_add_by_place_and_keep_the_rest() {
        let a = json!({"cpu_s": 1.5, "steps": 10, "actors": [{"cpu_s": 1.0}, {"cpu_s": 2.0}], "name": "x", "only_a": 3});
        let b = json!({"cpu_s": 0.25, "steps": 5, "actors": [{"cpu_s": 0.5}], "name": "y", "only_b": 4});
        let s = sum_numbers(&a, &b);
        assert_eq!(s, json!({"cpu_s": 1.75, "steps": 15, "actors": [{"cpu_s": 1.5}, {"cpu_s": 2.0}], "name": "x", "only_a": 3}));
        assert!(s["steps"].is_u64(), "integer counts stay integers");
    }
}
