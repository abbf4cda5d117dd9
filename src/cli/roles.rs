//! Arguments of the training roles: `train` (all roles in one process), `learner`,
//! `discriminator`, `expert-stream`, `actor`. The run-config flags are the groups of
//! [`settings`](super::settings); the flags every role shares (zenoh, run directory and
//! resume, timeouts) are declared once here or in [`ZenohArgs`] and flattened into each role.

use super::settings::{ActorSettings, DemoArgs, RunArgs, TrainOverrides};
use super::{parse_seconds, TaskArgs};
use crate::run::{IDLE_TIMEOUT_S, LEARNER_TIMEOUT_S};
use crate::transport::ZenohArgs;
use clap::Args;
use std::path::PathBuf;

/// Where a run writes, and what it continues from.
#[derive(Debug, Clone, Args, Default)]
pub struct RunDirArgs {
    /// Run directory D: config.toml, checkpoints/, disc/, metrics.csv, summary.json,
    /// curve.svg, log.mcap [default: runs/<task>-<algo>-<unix time>].
    #[arg(long, value_name = "DIR")]
    pub run_dir: Option<PathBuf>,
    /// Continue from a checkpoint directory with the same version numbering, optimizer and
    /// normalizer state: the learner's D/checkpoints/latest (`train` also resumes the
    /// discriminator from D/disc/latest beside it), or D/disc/latest for `discriminator`.
    /// `auto`: that directory of the run directory if it holds a checkpoint, else start fresh
    /// (what a restarted container wants).
    #[arg(long, value_name = "DIR|auto")]
    pub resume: Option<PathBuf>,
}

impl RunDirArgs {
    /// The checkpoint to resume from: `--resume DIR` as given; with `--resume auto`,
    /// `run_dir/<kind>/latest` when it holds a complete checkpoint (its `meta.json` is
    /// written last), else none.
    pub fn resume_dir(&self, run_dir: &std::path::Path, kind: CheckpointKind) -> Option<PathBuf> {
        let given = self.resume.as_ref()?;
        if given.as_os_str() != "auto" {
            return Some(given.clone());
        }
        let dir = run_dir.join(kind.subdir()).join("latest");
        if dir.join(trgail_nets::checkpoint::META_FILE).is_file() {
            tracing::info!("--resume auto: resuming from {}", dir.display());
            Some(dir)
        } else {
            tracing::info!("--resume auto: no checkpoint in {}, starting fresh", dir.display());
            None
        }
    }
}

/// Whose checkpoint `--resume auto` looks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CheckpointKind {
    /// The learner's, `D/checkpoints/latest`.
    Learner,
    /// The discriminator's, `D/disc/latest`.
    Discriminator,
}

impl CheckpointKind {
    fn subdir(self) -> &'static str {
        match self {
            CheckpointKind::Learner => "checkpoints",
            CheckpointKind::Discriminator => "disc",
        }
    }
}

/// How long a role waits for input before it stops.
#[derive(Debug, Clone, Copy, Args)]
pub struct IdleTimeoutArgs {
    /// Stop when no input arrived for this many seconds.
    #[arg(long, value_name = "SECONDS", default_value_t = IDLE_TIMEOUT_S, value_parser = parse_seconds)]
    pub idle_timeout: f64,
}

/// How long a role outlives the learner.
#[derive(Debug, Clone, Copy, Args)]
pub struct LearnerTimeoutArgs {
    /// Stop when no learner is alive for this many seconds (after having seen one).
    #[arg(long, value_name = "SECONDS", default_value_t = LEARNER_TIMEOUT_S, value_parser = parse_seconds)]
    pub learner_timeout: f64,
}

/// `trgail train`
#[derive(Debug, Args)]
pub struct TrainArgs {
    #[command(flatten)]
    pub settings: TrainOverrides,
    #[command(flatten)]
    pub dirs: RunDirArgs,
    /// No progress bar (log lines instead).
    #[arg(long)]
    pub no_progress: bool,
    /// Do not record the run's traffic to D/log.mcap (config record = false).
    #[arg(long)]
    pub no_record: bool,
}

/// `trgail learner`
#[derive(Debug, Args)]
pub struct LearnerArgs {
    #[command(flatten)]
    pub zenoh: ZenohArgs,
    #[command(flatten)]
    pub settings: TrainOverrides,
    #[command(flatten)]
    pub dirs: RunDirArgs,
    #[command(flatten)]
    pub idle: IdleTimeoutArgs,
}

/// `trgail discriminator`
#[derive(Debug, Args)]
pub struct DiscriminatorArgs {
    #[command(flatten)]
    pub zenoh: ZenohArgs,
    /// Training settings (the [disc] section and task of a config file, or flags).
    #[command(flatten)]
    pub settings: TrainOverrides,
    #[command(flatten)]
    pub dirs: RunDirArgs,
    #[command(flatten)]
    pub idle: IdleTimeoutArgs,
    #[command(flatten)]
    pub learner_timeout: LearnerTimeoutArgs,
}

/// `trgail expert-stream`
#[derive(Debug, Args)]
pub struct ExpertStreamArgs {
    #[command(flatten)]
    pub zenoh: ZenohArgs,
    /// The run's task (a demonstrations file of another task is refused), from a config
    /// file or flags.
    #[command(flatten)]
    pub run: RunArgs,
    #[command(flatten)]
    pub demos: DemoArgs,
    /// Stop after this many seconds (default: until the learner is gone, or killed).
    #[arg(long, value_parser = parse_seconds)]
    pub seconds: Option<f64>,
    #[command(flatten)]
    pub learner_timeout: LearnerTimeoutArgs,
}

/// `trgail actor`
#[derive(Debug, Args)]
pub struct ActorArgs {
    #[command(flatten)]
    pub zenoh: ZenohArgs,
    #[command(flatten)]
    pub run: RunArgs,
    #[command(flatten)]
    pub actor: ActorSettings,
    /// This actor's id (unique within the run): its key is trgail/<run>/rollout/<id>.
    #[arg(long, default_value = "actor-0")]
    pub id: String,
    /// Seed this actor's environments as the embedded run's K-th actor [default: derived
    /// from --id, so distinct ids get distinct environments].
    #[arg(long, value_name = "K")]
    pub index: Option<usize>,
    /// Backpressure: the fragments the learner takes from this actor per update. The actor
    /// then runs at most that × (max_policy_lag + 1) fragments ahead of the learner instead
    /// of producing fragments it would drop as too old. 0 = no backpressure (the learner
    /// drops what is too old).
    #[arg(long, default_value_t = 0)]
    pub fragments_per_version: u64,
    /// Stop after this many fragments (default: run until the learner goes away).
    #[arg(long)]
    pub max_fragments: Option<u64>,
    #[command(flatten)]
    pub learner_timeout: LearnerTimeoutArgs,
}

/// `trgail eval`
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// Policy file (.safetensors, e.g. data/experts/pusher.safetensors or
    /// D/checkpoints/final.safetensors) or a checkpoint directory.
    #[arg(long, value_name = "PATH")]
    pub policy: PathBuf,
    #[command(flatten)]
    pub task: TaskArgs,
    /// Episodes.
    #[arg(long, default_value_t = 100)]
    pub episodes: usize,
    /// Seed of the resets (and of sampling with --stochastic).
    #[arg(long, default_value_t = 1_000_000)]
    pub seed: u64,
    /// Sample actions instead of taking the mean.
    #[arg(long)]
    pub stochastic: bool,
    /// Environments side by side.
    #[arg(long, default_value_t = 10)]
    pub envs: usize,
    /// Threads.
    #[arg(long, default_value_t = 2)]
    pub threads: usize,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}
