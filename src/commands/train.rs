//! `trgail train`, `trgail learner`, `trgail actor`: the training roles,
//! together in one process or each on its own.

use crate::cli::{ActorArgs, DiscriminatorArgs, ExpertStreamArgs, LearnerArgs, TrainArgs};
use crate::config::TrainConfig;
use crate::run::{actor, discriminator::DiscRole, expert_stream::ExpertStream, learner::LearnerRole};
use crate::transport::{free_port, ZenohArgs};
use anyhow::Context;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, SystemTime, UNIX_EPOCH};
use trgail_actor::{env_seed, TaskModel, WorkerConfig};

/// `trgail train`: the learner and `actors` actors in this process, each role
/// with its own zenoh session, peers on a loopback port (no router).
pub fn train(args: &TrainArgs) -> anyhow::Result<()> {
    let mut cfg = args.settings.resolve()?;
    if let Some(v) = args.actors {
        cfg.actors = v;
    }
    if let Some(v) = args.envs_per_actor {
        cfg.envs_per_actor = v;
    }
    if let Some(v) = args.threads_per_actor {
        cfg.threads_per_actor = v;
    }
    if args.no_record {
        cfg.record = false;
    }
    let run_dir = args.run_dir.clone().unwrap_or_else(|| default_run_dir(&cfg));
    let stop = Arc::new(AtomicBool::new(false));
    let summary = train_embedded(&cfg, &run_dir, args.resume.as_deref(), !args.no_progress, stop)?;
    println!("{}", serde_json::to_string_pretty(&summary)?);
    eprintln!("run directory: {}", run_dir.display());
    Ok(())
}

/// Runs a whole training in-process and returns summary.json's content
/// (with the actors' time profile under `actors`). Setting `stop` ends the
/// training early (the run is still evaluated and written).
pub fn train_embedded(
    cfg: &TrainConfig,
    run_dir: &std::path::Path,
    resume: Option<&std::path::Path>,
    progress: bool,
    stop: Arc<AtomicBool>,
) -> anyhow::Result<serde_json::Value> {
    let run = format!("train-{}", std::process::id());
    let port = free_port()?;
    let learner_z = ZenohArgs::loopback(&run, Some(port), None);
    let tm = cfg.task_model()?;
    let role = LearnerRole::start(cfg, tm.clone(), &learner_z, run_dir, resume, progress, Duration::from_secs(60))?;
    let actors_stop = Arc::new(AtomicBool::new(false));
    let recorder = if cfg.record {
        Some(start_recorder(&run, port, &run_dir.join("log.mcap"))?)
    } else {
        None
    };
    let imitation = if cfg.algo.uses_discriminator() {
        Some(start_imitation(cfg, &tm, &run, port, run_dir, resume, actors_stop.clone())?)
    } else {
        None
    };
    let mut actors = Vec::new();
    for i in 0..cfg.actors {
        let id = format!("actor-{i}");
        let zenoh = ZenohArgs::loopback(&run, None, Some(port));
        let worker = WorkerConfig {
            n_envs: cfg.envs_per_actor,
            threads: cfg.threads_per_actor,
            fragment_steps: cfg.fragment_steps,
            seed: env_seed(cfg.seed, 1000 + i),
            backpressure: Some(cfg.credits()),
            max_fragments: None,
        };
        let (tm, stop) = (tm.clone(), actors_stop.clone());
        actors.push(
            std::thread::Builder::new()
                .name(id.clone())
                .spawn(move || actor::run(&id, tm, worker, &zenoh, None, stop))?,
        );
    }
    let result = role.run(&stop);
    actors_stop.store(true, Ordering::Relaxed);
    let mut profile = Vec::new();
    for a in actors {
        match a.join() {
            Ok(Ok(s)) => profile.push(serde_json::json!({
                "fragments": s.fragments, "env_steps": s.env_steps, "episodes": s.episodes,
                "infer_s": s.infer_s, "step_s": s.step_s, "send_s": s.send_s, "wait_s": s.wait_s,
            })),
            Ok(Err(e)) => tracing::warn!("actor failed: {e:#}"),
            Err(_) => tracing::warn!("actor thread panicked"),
        }
    }
    let mut summary = result?;
    summary["actors"] = profile.into();
    if let Some((expert, disc)) = imitation {
        match disc.join() {
            Ok(Ok(d)) => summary["discriminator"] = serde_json::to_value(&d)?,
            Ok(Err(e)) => tracing::warn!("discriminator failed: {e:#}"),
            Err(_) => tracing::warn!("discriminator thread panicked"),
        }
        if expert.join().is_err() {
            tracing::warn!("expert stream thread panicked");
        }
    }
    if let Some((stop, handle)) = recorder {
        stop.store(true, Ordering::Relaxed);
        match handle.join() {
            Ok(Ok(stats)) => summary["log"] = serde_json::json!({ "file": "log.mcap", "samples": stats.writer.messages }),
            Ok(Err(e)) => tracing::warn!("recorder failed: {e:#}"),
            Err(_) => tracing::warn!("recorder thread panicked"),
        }
    }
    std::fs::write(run_dir.join("summary.json"), serde_json::to_string_pretty(&summary)?)?;
    Ok(summary)
}

type RoleThread<T> = std::thread::JoinHandle<T>;

/// The expert stream and the discriminator on the run's loopback port, each with its own
/// session; both stop when `stop` is set.
fn start_imitation(
    cfg: &TrainConfig,
    tm: &TaskModel,
    run: &str,
    port: u16,
    run_dir: &std::path::Path,
    resume: Option<&std::path::Path>,
    stop: Arc<AtomicBool>,
) -> anyhow::Result<(RoleThread<()>, RoleThread<anyhow::Result<trgail_discriminator::DiscSummary>>)> {
    let expert = ExpertStream::start(
        &ZenohArgs::loopback(run, None, Some(port)),
        tm.task,
        cfg.demos.as_deref(),
        cfg.trajectories,
        None,
        stop.clone(),
    )?;
    let s = stop.clone();
    let expert = std::thread::Builder::new().name("expert-stream".into()).spawn(move || expert.serve(&s))?;
    // A learner resumed from D/checkpoints/latest resumes its discriminator from D/disc/latest.
    let disc_resume = resume
        .and_then(|r| r.parent()?.parent().map(|d| d.join("disc").join("latest")))
        .filter(|d| d.join(trgail_discriminator::CHECKPOINT_META).is_file());
    if resume.is_some() && disc_resume.is_none() {
        tracing::warn!("no discriminator checkpoint beside the resumed learner's: the discriminator starts fresh");
    }
    let disc = DiscRole::start(
        cfg,
        tm,
        &ZenohArgs::loopback(run, None, Some(port)),
        run_dir,
        disc_resume.as_deref(),
        Duration::from_secs(60),
        None,
        stop,
    )?;
    let disc = std::thread::Builder::new().name("discriminator".into()).spawn(move || disc.run())?;
    Ok((expert, disc))
}

/// A recorder on the run's loopback port; returns once its subscription is declared.
fn start_recorder(
    run: &str,
    port: u16,
    out: &std::path::Path,
) -> anyhow::Result<(Arc<AtomicBool>, std::thread::JoinHandle<anyhow::Result<crate::record::RecordStats>>)> {
    let (stop, ready) = (Arc::new(AtomicBool::new(false)), Arc::new(AtomicBool::new(false)));
    let zenoh = ZenohArgs::loopback(run, None, Some(port));
    let (s, r, out) = (stop.clone(), ready.clone(), out.to_path_buf());
    let handle = std::thread::Builder::new()
        .name("recorder".into())
        .spawn(move || crate::record::run(&zenoh, &out, s, None, Some(r)))?;
    let t = std::time::Instant::now();
    while !ready.load(Ordering::SeqCst) && !handle.is_finished() && t.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(5));
    }
    Ok((stop, handle))
}

pub fn default_run_dir(cfg: &TrainConfig) -> PathBuf {
    let t = SystemTime::now().duration_since(UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0);
    PathBuf::from("runs").join(format!("{}-{}-{t}", cfg.task, cfg.algo.name().replace('+', "-")))
}

/// `trgail learner`: the learner role alone.
pub fn learner(args: &LearnerArgs) -> anyhow::Result<()> {
    let cfg = args.settings.resolve()?;
    let run_dir = args.run_dir.clone().unwrap_or_else(|| default_run_dir(&cfg));
    let role = LearnerRole::start(
        &cfg,
        cfg.task_model()?,
        &args.zenoh,
        &run_dir,
        args.resume.as_deref(),
        false,
        Duration::from_secs_f64(args.idle_timeout),
    )?;
    let stop = AtomicBool::new(false);
    let summary = role.run(&stop)?;
    println!("{}", serde_json::to_string_pretty(&summary)?);
    Ok(())
}

/// `trgail actor`: one actor role alone.
pub fn actor(args: &ActorArgs) -> anyhow::Result<()> {
    let tm = super::load_task(&args.task)?;
    let worker = WorkerConfig {
        n_envs: args.envs,
        threads: args.threads,
        fragment_steps: args.fragment_steps,
        seed: args.seed,
        backpressure: match args.fragments_per_version {
            0 => None,
            n => Some(trgail_actor::Credits { per_version: n, lead: n * (args.max_policy_lag + 1) }),
        },
        max_fragments: args.max_fragments,
    };
    let stop = Arc::new(AtomicBool::new(false));
    let stats = actor::run(
        &args.id,
        tm,
        worker,
        &args.zenoh,
        Some(Duration::from_secs_f64(args.learner_timeout)),
        stop,
    )
    .with_context(|| format!("actor {}", args.id))?;
    println!(
        "{}",
        serde_json::json!({ "fragments": stats.fragments, "env_steps": stats.env_steps, "episodes": stats.episodes, "bad_snapshots": stats.bad_snapshots })
    );
    Ok(())
}

/// `trgail discriminator`: the discriminator role alone.
pub fn discriminator(args: &DiscriminatorArgs) -> anyhow::Result<()> {
    let mut cfg = args.settings.resolve()?;
    if let Some(v) = args.publish_every {
        cfg.disc.publish_every = v;
    }
    let run_dir = args.run_dir.clone().unwrap_or_else(|| default_run_dir(&cfg));
    let stop = Arc::new(AtomicBool::new(false));
    let role = DiscRole::start(
        &cfg,
        &*cfg.task_model()?,
        &args.zenoh,
        &run_dir,
        args.resume.as_deref(),
        Duration::from_secs_f64(args.idle_timeout),
        Some(Duration::from_secs_f64(args.learner_timeout)),
        stop,
    )?;
    let summary = role.run()?;
    println!("{}", serde_json::to_string_pretty(&summary)?);
    Ok(())
}

/// `trgail expert-stream`: the expert stream alone.
pub fn expert_stream(args: &ExpertStreamArgs) -> anyhow::Result<()> {
    let stop = Arc::new(AtomicBool::new(false));
    let stream = ExpertStream::start(
        &args.zenoh,
        args.task,
        args.demos.as_deref(),
        args.trajectories,
        Some(Duration::from_secs_f64(args.learner_timeout)),
        stop.clone(),
    )?;
    eprintln!("serving {} {} trajectories on run {:?}", stream.trajectories(), args.task, args.zenoh.run);
    if let Some(secs) = args.seconds {
        let s = stop.clone();
        std::thread::spawn(move || {
            std::thread::sleep(Duration::from_secs_f64(secs));
            s.store(true, Ordering::Relaxed);
        });
    }
    stream.serve(&stop);
    Ok(())
}
