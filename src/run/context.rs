//! [`RunContext`]: what every role of a run is built from (its methods that start each role
//! are in `start.rs`, beside the roles).

use super::{IDLE_TIMEOUT_S, LEARNER_TIMEOUT_S};
use crate::config::TrainConfig;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;
use trgail_actor::tasks::StartPool;
use trgail_actor::TaskModel;
use trgail_proto::ExpertBatch;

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
    /// Validates `cfg` and loads its task model ([`TrainConfig::task_model`]). The run has
    /// one seed: `ppo.seed` (network init, minibatch shuffles) becomes `cfg.seed`, so every
    /// role, `config.toml` and the log's metadata hold the same config.
    pub fn new(cfg: TrainConfig, run_dir: &Path, timeouts: Timeouts) -> anyhow::Result<RunContext> {
        let tm = cfg.task_model()?;
        RunContext::with_model(cfg, tm, run_dir, timeouts)
    }

    /// [`Self::new`] with a task model the caller already loaded; it must be `cfg.task`'s.
    /// The seed is made one, as [`Self::new`] says.
    pub fn with_model(
        cfg: TrainConfig,
        tm: Arc<TaskModel>,
        run_dir: &Path,
        timeouts: Timeouts,
    ) -> anyhow::Result<RunContext> {
        cfg.validate()?;
        let cfg = TrainConfig { ppo: trgail_learner::PpoConfig { seed: cfg.seed, ..cfg.ppo.clone() }, ..cfg };
        if tm.task.name() != cfg.task {
            anyhow::bail!("the {} model was given for a {} run", tm.task, cfg.task);
        }
        Ok(RunContext { cfg, tm, run_dir: run_dir.to_path_buf(), timeouts })
    }

    /// The run's demonstrations: the first `trajectories` of its `demos` file or of the
    /// shipped set, refused when of another task or too few.
    pub fn demos(&self) -> anyhow::Result<Vec<ExpertBatch>> {
        crate::demos::load(self.cfg.demos.as_deref(), self.cfg.demo_set, self.tm.task, self.cfg.trajectories)
    }

    /// The actors' start pool: with `demo_starts` > 0 (and demonstrations), that fraction
    /// of every actor's episodes starts from one of the demonstrations' start draws.
    pub fn start_pool(&self) -> anyhow::Result<Option<Arc<StartPool>>> {
        if self.cfg.demo_starts == 0.0 || !self.cfg.algo.uses_demos() {
            return Ok(None);
        }
        let demos = self.demos()?;
        let firsts = demos.iter().map(|b| &b.obs[..b.obs.len().min(b.obs_dim as usize)]);
        let pool = StartPool::from_first_observations(&self.tm, firsts, self.cfg.demo_starts)?;
        Ok(Some(Arc::new(pool)))
    }
}
