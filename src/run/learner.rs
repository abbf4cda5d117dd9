//! The learner role: PPO over zenoh, plus what a run leaves on disk
//! (config.toml, checkpoints/, metrics.csv, summary.json, curve.svg).

use super::evaluate::EvalResult;
use super::monitor::Monitor;
use super::plot::write_curve;
use super::select::{select, FINAL, TRAINING_BEST};
use super::{Role, RunContext};
use crate::config::TrainConfig;
use crate::policy_file;
use crate::transport::{Bus, LearnerLink, ZenohArgs};
use anyhow::Context;
use serde_json::json;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use trgail_actor::{TaskModel, ACT_DIM, OBS_DIM};
use trgail_learner::{BcPlan, LearnerService, Ppo, ServiceConfig};
use trgail_proto::NetSpec;
use trgail_proto::{decode, PolicySnapshot};

/// Evaluation rounds of a BC-only run (points of its learning curve).
const BC_ROUNDS: usize = 10;

/// Behaviour cloning for bc, bc+ppo and trgail+bc: the demonstrations flattened, the actions clipped to
/// the task's control range (what the environment applies).
fn bc_plan(ctx: &RunContext) -> anyhow::Result<Option<BcPlan>> {
    let (cfg, tm) = (&ctx.cfg, &ctx.tm);
    if !cfg.algo.uses_bc() {
        return Ok(None);
    }
    let batches = ctx.demos()?;
    let (mut obs, mut act) = (Vec::new(), Vec::new());
    for b in &batches {
        obs.extend_from_slice(&b.obs);
        act.extend(b.action.chunks_exact(ACT_DIM).flat_map(|a| {
            a.iter().enumerate().map(|(k, &v)| v.clamp(tm.ctrl_lo[k] as f32, tm.ctrl_hi[k] as f32))
        }));
    }
    Ok(Some(BcPlan {
        cfg: trgail_learner::BcConfig { seed: cfg.seed, ..cfg.bc.clone() },
        obs,
        act,
        only: cfg.algo == crate::config::Algo::Bc,
        rounds: BC_ROUNDS,
    }))
}

/// A started learner: session open, subscriptions declared, ready to run.
pub struct LearnerRole {
    cfg: TrainConfig,
    run_dir: PathBuf,
    tm: Arc<TaskModel>,
    bus: Arc<Bus>,
    service: LearnerService,
    link: LearnerLink,
    monitor: Arc<Mutex<Monitor>>,
    actors: ActorWatch,
}

/// Logs actors joining and leaving (their liveliness tokens) and counts them.
struct ActorWatch {
    _sub: zenoh::pubsub::Subscriber<()>,
    seen: Arc<Mutex<std::collections::BTreeSet<String>>>,
    /// Set once training ended: actors leaving then are expected, not a warning.
    ended: Arc<AtomicBool>,
}

impl ActorWatch {
    fn new(bus: &Bus) -> anyhow::Result<ActorWatch> {
        let (sub, rx) = bus.watch_alive("actor")?;
        let seen = Arc::new(Mutex::new(std::collections::BTreeSet::new()));
        let set = seen.clone();
        let ended = Arc::new(AtomicBool::new(false));
        let over = ended.clone();
        std::thread::Builder::new().name("actor-watch".into()).spawn(move || {
            // Ends when the subscription (and with it the sender) is dropped.
            for (id, alive) in rx {
                if alive {
                    set.lock().unwrap_or_else(PoisonError::into_inner).insert(id.clone());
                    tracing::info!(actor = %id, "actor joined");
                } else if over.load(Ordering::Relaxed) {
                    tracing::info!(actor = %id, "actor left (the run is over)");
                } else {
                    tracing::warn!(actor = %id, "actor left (liveliness lost); training goes on with the others");
                }
            }
        })?;
        Ok(ActorWatch { _sub: sub, seen, ended })
    }

    fn seen(&self) -> Vec<String> {
        self.seen.lock().unwrap_or_else(PoisonError::into_inner).iter().cloned().collect()
    }
}

impl LearnerRole {
    /// Opens the learner's session and prepares the run directory of `ctx` (config.toml,
    /// checkpoints/); resumes from the checkpoint directory `resume` if given. The final
    /// evaluation steps `ctx`'s task model; `progress` draws a progress bar.
    pub fn start(ctx: &RunContext, zenoh: &ZenohArgs, resume: Option<&Path>, progress: bool) -> anyhow::Result<LearnerRole> {
        let (cfg, run_dir, tm, idle_timeout) = (&ctx.cfg, &ctx.run_dir, ctx.tm.clone(), ctx.timeouts.idle);
        std::fs::create_dir_all(run_dir.join("checkpoints"))
            .with_context(|| format!("cannot create run directory {}", run_dir.display()))?;
        std::fs::write(run_dir.join("config.toml"), cfg.to_toml()?)
            .with_context(|| format!("write {}/config.toml", run_dir.display()))?;
        if resume.is_some() && cfg.algo == crate::config::Algo::Bc {
            anyhow::bail!("a bc run has nothing to resume (it takes seconds): run it again without --resume");
        }
        let ppo = match resume {
            Some(dir) => {
                let (ppo, _) = Ppo::load_checkpoint(dir).with_context(|| format!("cannot resume from {}", dir.display()))?;
                tracing::info!(version = ppo.version(), env_steps = ppo.env_steps(), "resumed from {}", dir.display());
                if ppo.env_steps() >= cfg.steps {
                    tracing::warn!(
                        "the checkpoint already holds {} of the {} steps: the run is complete and only its \
                         evaluation runs again (for a new run, use another --run-dir, or raise --steps to go on)",
                        ppo.env_steps(),
                        cfg.steps
                    );
                }
                ppo
            }
            None => {
                let spec = NetSpec {
                    obs_dim: OBS_DIM as u32,
                    act_dim: ACT_DIM as u32,
                    hidden: cfg.ppo.hidden.clone(),
                    ..NetSpec::default()
                };
                Ppo::new(cfg.ppo.clone(), spec)?
            }
        };
        let service = LearnerService::new(
            ppo,
            ServiceConfig {
                steps_per_update: cfg.samples_per_update(),
                total_steps: cfg.steps,
                max_policy_lag: cfg.max_policy_lag,
                reward: cfg.reward_config(),
                // A resumed checkpoint already holds the behaviour-cloned policy.
                bc: if resume.is_some() { None } else { bc_plan(ctx)? },
                disc_wait: idle_timeout,
                checkpoint_every: cfg.checkpoint_every,
                checkpoint_dir: Some(run_dir.join("checkpoints")),
                idle_timeout,
            },
        );
        let mut service = service;
        if resume.is_some() {
            service.continue_numbering();
        }
        let bus = Arc::new(Bus::open(zenoh, "learner")?);
        let actors = ActorWatch::new(&bus)?;
        let monitor = Arc::new(Mutex::new(Monitor::new(&bus, run_dir, cfg.steps, progress, resume.is_some())?));
        let hook_monitor = monitor.clone();
        let link = LearnerLink::new(
            bus.clone(),
            Box::new(move |r, bytes| {
                hook_monitor.lock().unwrap_or_else(PoisonError::into_inner).on_report(r, bytes)
            }),
        )?;
        Ok(LearnerRole {
            cfg: cfg.clone(),
            run_dir: run_dir.to_path_buf(),
            tm,
            bus,
            service,
            link,
            monitor,
            actors,
        })
    }

}

impl Role for LearnerRole {
    type Summary = serde_json::Value;

    /// Trains until the step budget is used (or `stop`), then evaluates the
    /// final and best policies and writes the run's files. Returns summary.json's content.
    fn run(mut self, stop: Arc<AtomicBool>) -> anyhow::Result<serde_json::Value> {
        let start = super::cpu::ThreadStart::now();
        let summary = self.service.run(&mut self.link, &stop)?;
        let (cpu_s, counters) = start.elapsed();
        self.actors.ended.store(true, Ordering::Relaxed);
        // The helpers stop now (the evaluation below needs none of them) and exit with success.
        let _finished = super::watch::FinishedStatus::publish(self.bus.clone(), summary.version, summary.env_steps);
        let monitor = self.monitor.lock().unwrap_or_else(PoisonError::into_inner);
        monitor.finish();
        let ckpt = self.run_dir.join("checkpoints");
        let final_snap = self.service.ppo().snapshot(self.bus.header())?;
        let (train_best, best_train) = match &monitor.best {
            Some(b) => (decode::<PolicySnapshot>(&b.snapshot)?, Some(b.score)),
            None => (final_snap.clone(), None),
        };
        let cfg = &self.cfg;
        let candidates = [(TRAINING_BEST, &train_best), (FINAL, &final_snap)];
        let (selection, reports) = select(&self.tm, &candidates, cfg.eval_episodes.max(1), cfg.seed)?;
        let best_snap = candidates[selection.chosen].1;
        // `reports` follows `candidates`: the final policy's is the second.
        let (best_eval, final_eval) = (&reports[selection.chosen], &reports[1]);
        let extra = |e: &EvalResult| -> BTreeMap<String, String> {
            BTreeMap::from([
                ("task".to_string(), cfg.task.clone()),
                ("eval".to_string(), serde_json::to_string(e).unwrap_or_default()),
            ])
        };
        policy_file::save(&final_snap, &ckpt.join("final.safetensors"), &extra(final_eval))?;
        policy_file::save(best_snap, &ckpt.join("best.safetensors"), &extra(best_eval))?;
        let title = format!("{} {} ({:?} reward)", cfg.task, cfg.algo, cfg.reward).to_lowercase();
        write_curve(&self.run_dir.join("curve.svg"), &title, &monitor.points)?;
        let out = json!({
            "task": cfg.task,
            "algo": cfg.algo,
            "reward": cfg.reward,
            "best_score": best_eval.mean_score,
            "final_score": final_eval.mean_score,
            "best_version": best_snap.version,
            "best_training_score": best_train,
            "selection": selection,
            "final_eval": final_eval,
            "best_eval": best_eval,
            "env_steps": summary.env_steps,
            "wall_s": summary.wall_s,
            "run_env_steps": summary.run_env_steps,
            "env_steps_per_s": summary.run_env_steps as f64 / summary.wall_s.max(1e-9),
            "version": summary.version,
            "updates": summary.updates,
            "episodes": monitor.episodes,
            "stale_dropped": summary.stale_dropped,
            "versions_skipped": summary.versions_skipped,
            "rejected": summary.rejected,
            "idle_stop": summary.idle_stop,
            "actors_seen": self.actors.seen(),
            "fragments_by_actor": summary.fragments_by_actor,
            "profile": summary.profile,
            "cpu_s": cpu_s,
            "counters": counters.to_json(),
        });
        std::fs::write(self.run_dir.join("summary.json"), serde_json::to_string_pretty(&out)?)
            .with_context(|| format!("write {}/summary.json", self.run_dir.display()))?;
        Ok(out)
    }
}
