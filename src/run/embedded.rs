//! The embedded run (`trgail train`): every role of a run in this process, each with its own
//! zenoh session, peers on one loopback port, no router: start all (each actor once its
//! session is linked to every other, see [`ActorRole::await_links`]), run the learner, stop
//! and join the rest.
//!
//! [`ActorRole::await_links`]: super::actor::ActorRole::await_links

use super::actor::ActorPlacement;
use super::{join_all, spawn, Role, RunContext, Running};
use crate::transport::{free_port, ZenohArgs};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// How long an embedded actor waits for its session to be linked to every other before it
/// starts stepping.
const LINK_TIMEOUT: Duration = Duration::from_secs(10);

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
    let port = free_port()?;
    let peer = || ZenohArgs::loopback(&run, None, Some(port));
    let learner = ctx.learner(&ZenohArgs::loopback(&run, Some(port), None), resume, progress)?;
    let others = Arc::new(AtomicBool::new(false));
    let mut roles: Vec<Running> = Vec::new();
    let started = (|| -> anyhow::Result<()> {
        // The recorder subscribes before anything else publishes, so it sees everything.
        if ctx.cfg.record {
            roles.push(spawn("log", ctx.recorder(&peer(), &ctx.run_dir.join("log.mcap"))?, others.clone())?);
        }
        if ctx.cfg.algo.uses_discriminator() {
            roles.push(spawn("expert_stream", ctx.expert_stream(&peer())?, others.clone())?);
            let disc_resume = disc_checkpoint_beside(resume);
            roles.push(spawn("discriminator", ctx.discriminator(&peer(), disc_resume.as_deref())?, others.clone())?);
        }
        let actors = (0..ctx.cfg.actors)
            .map(|i| ctx.actor(&peer(), ActorPlacement::embedded(ctx, i)))
            .collect::<anyhow::Result<Vec<_>>>()?;
        // Every session but the actor's own: the learner's, the others' started above, the
        // other actors'.
        let peers = roles.len() + actors.len();
        for (i, actor) in actors.into_iter().enumerate() {
            actor.await_links(peers, LINK_TIMEOUT);
            roles.push(spawn(&format!("actor-{i}"), actor, others.clone())?);
        }
        Ok(())
    })();
    let result = started.and_then(|()| learner.run(stop));
    others.store(true, Ordering::Relaxed);
    let joined = join_all(roles);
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
