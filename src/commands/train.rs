//! `trgail train` (every role in one process) and the standalone role commands `learner`,
//! `discriminator`, `expert-stream`, `actor`: each builds its run config from the flags, a
//! [`RunContext`] from that, and starts its roles from the context.

use crate::cli::{ActorArgs, CheckpointKind, DiscriminatorArgs, ExpertStreamArgs, LearnerArgs, TrainArgs};
use crate::config::TrainConfig;
use crate::run::actor::ActorPlacement;
use crate::run::embedded::train_embedded;
use crate::run::{Role, RunContext, Timeouts};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, SystemTime, UNIX_EPOCH};
use trgail_actor::Credits;

/// `trgail train`: every role in this process on one shared zenoh session listening on a
/// loopback port (no router).
pub fn train(args: &TrainArgs) -> anyhow::Result<()> {
    let mut cfg = args.settings.resolve()?;
    if args.no_record {
        cfg.record = false;
    }
    let run_dir = args.dirs.run_dir.clone().unwrap_or_else(|| default_run_dir(&cfg));
    let ctx = RunContext::new(cfg, &run_dir, Timeouts::embedded())?;
    let stop = Arc::new(AtomicBool::new(false));
    let resume = args.dirs.resume_dir(&run_dir, CheckpointKind::Learner);
    let summary = train_embedded(&ctx, resume.as_deref(), !args.no_progress, stop)?;
    println!("{}", serde_json::to_string_pretty(&summary)?);
    eprintln!("run directory: {}", run_dir.display());
    Ok(())
}

/// `runs/<task>-<algo>-<unix time>`.
pub fn default_run_dir(cfg: &TrainConfig) -> PathBuf {
    let t = SystemTime::now().duration_since(UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0);
    PathBuf::from("runs").join(format!("{}-{}-{t}", cfg.task, cfg.algo.name().replace('+', "-")))
}

/// Runs one role to its end (SIGINT or SIGTERM ends it early, cleanly: a learner still
/// evaluates and writes its run) and prints its summary as JSON.
fn run_alone<R: Role>(role: R, stop: Arc<AtomicBool>) -> anyhow::Result<()> {
    super::record::stop_on_signals(stop.clone())?;
    let summary = role.run(stop)?;
    println!("{}", serde_json::to_string_pretty(&summary)?);
    Ok(())
}

/// `trgail learner`: the learner role alone.
pub fn learner(args: &LearnerArgs) -> anyhow::Result<()> {
    let cfg = args.settings.resolve()?;
    let run_dir = args.dirs.run_dir.clone().unwrap_or_else(|| default_run_dir(&cfg));
    let ctx = RunContext::new(cfg, &run_dir, Timeouts::from_secs(args.idle.idle_timeout, None))?;
    let resume = args.dirs.resume_dir(&run_dir, CheckpointKind::Learner);
    let role = ctx.learner(&args.zenoh, resume.as_deref(), false)?;
    run_alone(role, Arc::new(AtomicBool::new(false)))
}

/// `trgail discriminator`: the discriminator role alone.
pub fn discriminator(args: &DiscriminatorArgs) -> anyhow::Result<()> {
    let cfg = args.settings.resolve()?;
    let run_dir = args.dirs.run_dir.clone().unwrap_or_else(|| default_run_dir(&cfg));
    let timeouts = Timeouts::from_secs(args.idle.idle_timeout, Some(args.learner_timeout.learner_timeout));
    let ctx = RunContext::new(cfg, &run_dir, timeouts)?;
    let resume = args.dirs.resume_dir(&run_dir, CheckpointKind::Discriminator);
    let role = ctx.discriminator(&args.zenoh, resume.as_deref())?;
    run_alone(role, Arc::new(AtomicBool::new(false)))
}

/// `trgail expert-stream`: the expert stream alone.
pub fn expert_stream(args: &ExpertStreamArgs) -> anyhow::Result<()> {
    let mut cfg = args.run.load(None)?;
    args.demos.apply(&mut cfg);
    let timeouts = Timeouts::from_secs(crate::run::IDLE_TIMEOUT_S, Some(args.learner_timeout.learner_timeout));
    // These roles write nothing; the directory is the one a run of this config would use.
    let run_dir = default_run_dir(&cfg);
    let ctx = RunContext::new(cfg, &run_dir, timeouts)?;
    let stream = ctx.expert_stream(&args.zenoh)?;
    eprintln!("serving {} {} trajectories on run {:?}", stream.trajectories(), ctx.cfg.task, args.zenoh.run);
    let stop = Arc::new(AtomicBool::new(false));
    if let Some(secs) = args.seconds {
        let s = stop.clone();
        std::thread::spawn(move || {
            std::thread::sleep(Duration::from_secs_f64(secs));
            s.store(true, Ordering::Relaxed);
        });
    }
    run_alone(stream, stop)
}

/// `trgail actor`: one actor role alone.
pub fn actor(args: &ActorArgs) -> anyhow::Result<()> {
    let mut cfg = args.run.load(None)?;
    args.actor.apply(&mut cfg);
    let timeouts = Timeouts::from_secs(crate::run::IDLE_TIMEOUT_S, Some(args.learner_timeout.learner_timeout));
    // These roles write nothing; the directory is the one a run of this config would use.
    let run_dir = default_run_dir(&cfg);
    let ctx = RunContext::new(cfg, &run_dir, timeouts)?;
    let n = args.fragments_per_version;
    let placement = ActorPlacement {
        id: args.id.clone(),
        index: args.index.unwrap_or_else(|| ActorPlacement::index_of_id(&args.id)),
        backpressure: (n > 0).then(|| Credits { per_version: n, lead: n * (ctx.cfg.max_policy_lag + 1) }),
        max_fragments: args.max_fragments,
    };
    let role = ctx.actor(&args.zenoh, placement)?;
    run_alone(role, Arc::new(AtomicBool::new(false)))
}
