//! The embedded run (`trgail train`): every role of a run in this process on one shared zenoh
//! session listening on a loopback port, no router: start all, run the learner, stop and join
//! the rest. Sharing the session makes zenoh deliver among the roles inside the process (no
//! TCP link, no batching thread between them); a role still sees only what it subscribed to.

use super::actor::ActorPlacement;
use super::{join_all, spawn, Role, RunContext, Running};
use crate::transport::ZenohArgs;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Runs a whole training of `ctx` in-process and returns summary.json's content: the
/// learner's summary with every other role's under `actors`, `discriminator`,
/// `expert_stream` and `log`. Setting `stop` ends the training early (the run is still
/// evaluated and written). `resume` is the learner's checkpoint directory; its
/// discriminator resumes from `D/disc/latest` beside it when there is one.
pub fn train_embedded(
    ctx: &RunContext,
    resume: Option<&Path>,
    progress: bool,
    stop: Arc<AtomicBool>,
) -> anyhow::Result<serde_json::Value> {
    let run = format!("train-{}", std::process::id());
    let zenoh = ZenohArgs::loopback(&run, None, None).shared("learner")?;
    let learner = ctx.learner(&zenoh, resume, progress)?;
    let others = Arc::new(AtomicBool::new(false));
    let mut roles: Vec<Running> = Vec::new();
    let started = (|| -> anyhow::Result<()> {
        // The recorder subscribes before anything else publishes, so it sees everything.
        if ctx.cfg.record {
            roles.push(spawn("log", ctx.recorder(&zenoh, &ctx.run_dir.join("log.mcap"))?, others.clone())?);
        }
        if ctx.cfg.algo.uses_discriminator() {
            roles.push(spawn("expert_stream", ctx.expert_stream(&zenoh)?, others.clone())?);
            let disc_resume = disc_checkpoint_beside(resume);
            roles.push(spawn("discriminator", ctx.discriminator(&zenoh, disc_resume.as_deref())?, others.clone())?);
        }
        for i in 0..ctx.cfg.actors {
            let actor = ctx.actor(&zenoh, ActorPlacement::embedded(ctx, i))?;
            roles.push(spawn(&format!("actor-{i}"), actor, others.clone())?);
        }
        Ok(())
    })();
    let result = started.and_then(|()| learner.run(stop));
    others.store(true, Ordering::Relaxed);
    let joined = join_all(roles);
    drop(zenoh);
    let mut summary = result?;
    let mut actors = Vec::new();
    for (name, v) in joined {
        if name.starts_with("actor-") {
            actors.push(v);
        } else {
            summary[name] = v;
        }
    }
    summary["actors"] = actors.into();
    std::fs::write(ctx.run_dir.join("summary.json"), serde_json::to_string_pretty(&summary)?)?;
    Ok(summary)
}

/// The discriminator checkpoint `D/disc/latest` of the run whose learner checkpoint is
/// `D/checkpoints/latest`, when it exists.
fn disc_checkpoint_beside(resume: Option<&Path>) -> Option<std::path::PathBuf> {
    let resume = resume?;
    let dir = resume.parent()?.parent()?.join("disc").join("latest");
    if dir.join(trgail_discriminator::CHECKPOINT_META).is_file() {
        Some(dir)
    } else {
        tracing::warn!("no discriminator checkpoint beside the resumed learner's: the discriminator starts fresh");
        None
    }
}
