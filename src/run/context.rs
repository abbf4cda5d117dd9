//! [`RunContext`]: what every role of a run is built from, and the builder methods that start
//! each role from it and its zenoh arguments.

use super::actor::{ActorPlacement, ActorRole};
use super::discriminator::DiscRole;
use super::expert_stream::ExpertStream;
use super::learner::LearnerRole;
use super::recorder::RecorderRole;
use super::{IDLE_TIMEOUT_S, LEARNER_TIMEOUT_S};
use crate::config::TrainConfig;
use crate::transport::ZenohArgs;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;
use trgail_actor::TaskModel;

/// When a role gives up on its peers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timeouts {
    /// Stop after this long without input.
    pub idle: Duration,
    /// Stop once the learner, having been seen, is gone this long (`None`: never; in-process
    /// roles are stopped by the run instead).
    pub learner: Option<Duration>,
}

impl Default for Timeouts {
    /// [`IDLE_TIMEOUT_S`] and [`LEARNER_TIMEOUT_S`], the command line's defaults.
    fn default() -> Self {
        Timeouts {
            idle: Duration::from_secs_f64(IDLE_TIMEOUT_S),
            learner: Some(Duration::from_secs_f64(LEARNER_TIMEOUT_S)),
        }
    }
}

impl Timeouts {
    /// An in-process run's: the default idle timeout, and no learner timeout (the run stops
    /// its roles itself).
    pub fn embedded() -> Timeouts {
        Timeouts { learner: None, ..Timeouts::default() }
    }

    /// The command line's `--idle-timeout` and `--learner-timeout` seconds.
    pub fn from_secs(idle: f64, learner: Option<f64>) -> Timeouts {
        Timeouts { idle: Duration::from_secs_f64(idle), learner: learner.map(Duration::from_secs_f64) }
    }
}

/// One run's settings, task model and directory: every role is started from it.
#[derive(Clone)]
pub struct RunContext {
    /// The run config (validated).
    pub cfg: TrainConfig,
    /// The compiled model of `cfg.task`, loaded once and shared by every role.
    pub tm: Arc<TaskModel>,
    /// The run directory.
    pub run_dir: PathBuf,
    /// The roles' timeouts.
    pub timeouts: Timeouts,
}

impl RunContext {
    /// Validates `cfg` and loads its task model ([`TrainConfig::task_model`]).
    pub fn new(cfg: TrainConfig, run_dir: &Path, timeouts: Timeouts) -> anyhow::Result<RunContext> {
        cfg.validate()?;
        let tm = cfg.task_model()?;
        Ok(RunContext { cfg, tm, run_dir: run_dir.to_path_buf(), timeouts })
    }

    /// [`Self::new`] with a task model the caller already loaded; it must be `cfg.task`'s.
    pub fn with_model(
        cfg: TrainConfig,
        tm: Arc<TaskModel>,
        run_dir: &Path,
        timeouts: Timeouts,
    ) -> anyhow::Result<RunContext> {
        cfg.validate()?;
        if tm.task.name() != cfg.task {
            anyhow::bail!("the {} model was given for a {} run", tm.task, cfg.task);
        }
        Ok(RunContext { cfg, tm, run_dir: run_dir.to_path_buf(), timeouts })
    }

    /// The learner, resumed from the checkpoint directory `resume` if given; `progress`
    /// draws a progress bar instead of log lines.
    pub fn learner(&self, zenoh: &ZenohArgs, resume: Option<&Path>, progress: bool) -> anyhow::Result<LearnerRole> {
        LearnerRole::start(self, zenoh, resume, progress)
    }

    /// The discriminator, resumed from the discriminator checkpoint `resume` if given.
    pub fn discriminator(&self, zenoh: &ZenohArgs, resume: Option<&Path>) -> anyhow::Result<DiscRole> {
        DiscRole::start(self, zenoh, resume)
    }

    /// The expert stream of the run's demonstrations.
    pub fn expert_stream(&self, zenoh: &ZenohArgs) -> anyhow::Result<ExpertStream> {
        ExpertStream::start(self, zenoh)
    }

    /// One actor, placed by `placement` (its id, seed index, backpressure).
    pub fn actor(&self, zenoh: &ZenohArgs, placement: ActorPlacement) -> anyhow::Result<ActorRole> {
        ActorRole::start(self, zenoh, placement)
    }

    /// A recorder of the run's traffic into the MCAP file `out`.
    pub fn recorder(&self, zenoh: &ZenohArgs, out: &Path) -> anyhow::Result<RecorderRole> {
        RecorderRole::start(zenoh, out, Some(&self.cfg))
    }
}
