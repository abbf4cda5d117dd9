//! Arguments of the training roles: `train`, `learner`, `actor`, `eval`.

use super::{parse_task, TaskArgs};
use crate::config::{Algo, TrainConfig};
use crate::transport::ZenohArgs;
use clap::Args;
use std::path::PathBuf;
use trgail_actor::Task;
use trgail_learner::{IlSchedule, Psi, RewardKind};

/// Training settings that may come from `--config FILE` and be overridden here.
/// Unset flags keep the file's value (or the default).
#[derive(Debug, Clone, Args, Default)]
pub struct TrainOverrides {
    /// TOML config file (e.g. a previous run's D/config.toml); flags override it.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Task: pusher, striker or thrower [default: pusher].
    #[arg(long, value_parser = parse_task)]
    pub task: Option<Task>,
    /// Load this MJCF file instead of the embedded model.
    #[arg(long, value_name = "PATH")]
    pub model: Option<PathBuf>,
    /// Algorithm: trgail (task + imitation reward), gail (imitation only), ppo (task reward
    /// only), bc (behaviour cloning), bc+ppo (BC, then PPO) [default: trgail].
    #[arg(long, value_parser = parse_algo)]
    pub algo: Option<Algo>,
    /// The environment reward used as r_task: task (binary achievement, the paper's) or dense
    /// (shaped; for training experts with --algo ppo) [default: task].
    #[arg(long, value_parser = parse_reward)]
    pub reward: Option<RewardKind>,
    /// Demonstrations (MCAP of ExpertBatch, e.g. from `trgail expert record`) [default: the
    /// shipped demos of the task].
    #[arg(long, value_name = "FILE")]
    pub demos: Option<PathBuf>,
    /// Use the first K demonstration trajectories [default: 1].
    #[arg(long, value_name = "K")]
    pub trajectories: Option<usize>,
    /// Weight of the task reward [default: 1].
    #[arg(long)]
    pub w_task: Option<f64>,
    /// Weight of the imitation reward ψ(D) [default: 0.1; the paper's is 1].
    #[arg(long)]
    pub w_il: Option<f64>,
    /// How w_il changes: constant, linear:END (to END at the end of the run) or adaptive
    /// (w_il·(1 − task success rate)) [default: constant].
    #[arg(long, value_name = "SCHEDULE")]
    pub il_schedule: Option<IlSchedule>,
    /// ψ of D: log-d (the paper's log D), neg-log-1m-d (−log(1−D)) or logit [default: log-d].
    #[arg(long)]
    pub psi: Option<Psi>,
    /// Discriminator learning rate [default: 3e-4].
    #[arg(long)]
    pub disc_lr: Option<f64>,
    /// Discriminator gradient-penalty weight (0 = off) [default: 0].
    #[arg(long)]
    pub grad_penalty: Option<f64>,
    /// Discriminator entropy-bonus weight (0 = off) [default: 0].
    #[arg(long)]
    pub disc_entropy: Option<f64>,
    /// Behaviour-cloning gradient steps (bc, bc+ppo) [default: 2000].
    #[arg(long)]
    pub bc_steps: Option<usize>,
    /// Env steps to consume in total [default: 1000000].
    #[arg(long)]
    pub steps: Option<u64>,
    /// Steps per rollout fragment, per env [default: 256].
    #[arg(long)]
    pub fragment_steps: Option<usize>,
    /// Samples per PPO update; 0 = one fragment per actor [default: 0].
    #[arg(long)]
    pub steps_per_update: Option<usize>,
    /// Accept fragments at most this many versions old; 0 = synchronous [default: 1].
    #[arg(long)]
    pub max_policy_lag: Option<u64>,
    /// Checkpoint every this many updates; 0 = only at the end [default: 10].
    #[arg(long)]
    pub checkpoint_every: Option<u64>,
    /// Episodes of the final deterministic evaluation [default: 100].
    #[arg(long)]
    pub eval_episodes: Option<usize>,
    /// Base seed [default: 0].
    #[arg(long)]
    pub seed: Option<u64>,
    /// PPO learning rate [default: 3e-4].
    #[arg(long)]
    pub lr: Option<f64>,
    /// PPO entropy coefficient [default: 0].
    #[arg(long)]
    pub ent_coef: Option<f64>,
}

impl TrainOverrides {
    /// The config file (or defaults) with these flags applied, validated.
    pub fn resolve(&self) -> anyhow::Result<TrainConfig> {
        let mut c = match &self.config {
            Some(p) => TrainConfig::from_file(p)?,
            None => TrainConfig::default(),
        };
        if let Some(t) = self.task {
            c.task = t.name().to_string();
        }
        if let Some(m) = &self.model {
            c.model = Some(m.clone());
        }
        set(&mut c.algo, self.algo);
        set(&mut c.reward, self.reward);
        if let Some(d) = &self.demos {
            c.demos = Some(d.clone());
        }
        set(&mut c.trajectories, self.trajectories);
        set(&mut c.imitation.w_task, self.w_task);
        set(&mut c.imitation.w_il, self.w_il);
        set(&mut c.imitation.schedule, self.il_schedule);
        set(&mut c.imitation.psi, self.psi);
        set(&mut c.disc.lr, self.disc_lr);
        set(&mut c.disc.grad_penalty, self.grad_penalty);
        set(&mut c.disc.entropy_bonus, self.disc_entropy);
        set(&mut c.bc.steps, self.bc_steps);
        set(&mut c.steps, self.steps);
        set(&mut c.fragment_steps, self.fragment_steps);
        set(&mut c.steps_per_update, self.steps_per_update);
        set(&mut c.max_policy_lag, self.max_policy_lag);
        set(&mut c.checkpoint_every, self.checkpoint_every);
        set(&mut c.eval_episodes, self.eval_episodes);
        set(&mut c.seed, self.seed);
        set(&mut c.ppo.learning_rate, self.lr);
        set(&mut c.ppo.ent_coef, self.ent_coef);
        Ok(c)
    }
}

fn set<T>(slot: &mut T, v: Option<T>) {
    if let Some(v) = v {
        *slot = v;
    }
}

fn parse_algo(s: &str) -> Result<Algo, String> {
    s.parse()
}

fn parse_reward(s: &str) -> Result<RewardKind, String> {
    s.parse()
}

/// `trgail train`
#[derive(Debug, Args)]
pub struct TrainArgs {
    #[command(flatten)]
    pub settings: TrainOverrides,
    /// Actors [default: 2].
    #[arg(long)]
    pub actors: Option<usize>,
    /// Environments per actor [default: 8].
    #[arg(long)]
    pub envs_per_actor: Option<usize>,
    /// Threads stepping each actor's environments [default: 1].
    #[arg(long)]
    pub threads_per_actor: Option<usize>,
    /// Run directory: config.toml, checkpoints/, metrics.csv, summary.json,
    /// curve.svg [default: runs/<task>-<algo>-<unix time>].
    #[arg(long, value_name = "DIR")]
    pub run_dir: Option<PathBuf>,
    /// Continue from a checkpoint directory (e.g. D/checkpoints/latest): same
    /// version numbering, optimizer and normalizer state.
    #[arg(long, value_name = "DIR")]
    pub resume: Option<PathBuf>,
    /// No progress bar (log lines instead).
    #[arg(long)]
    pub no_progress: bool,
    /// Do not record the run's traffic to D/log.mcap.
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
    /// Run directory (checkpoints/, metrics.csv, summary.json, curve.svg).
    #[arg(long, value_name = "DIR")]
    pub run_dir: Option<PathBuf>,
    /// Continue from a checkpoint directory.
    #[arg(long, value_name = "DIR")]
    pub resume: Option<PathBuf>,
    /// Stop when no fragment arrived for this many seconds.
    #[arg(long, default_value_t = 120.0, value_parser = super::parse_seconds)]
    pub idle_timeout: f64,
}

/// `trgail discriminator`
#[derive(Debug, Args)]
pub struct DiscriminatorArgs {
    #[command(flatten)]
    pub zenoh: ZenohArgs,
    /// Training settings (the [disc] section and task of a config file, or flags).
    #[command(flatten)]
    pub settings: TrainOverrides,
    /// Run directory: checkpoints go to D/disc/latest.
    #[arg(long, value_name = "DIR")]
    pub run_dir: Option<PathBuf>,
    /// Continue from a discriminator checkpoint (e.g. D/disc/latest).
    #[arg(long, value_name = "DIR")]
    pub resume: Option<PathBuf>,
    /// Publish a snapshot every this many training steps [default: 8].
    #[arg(long)]
    pub publish_every: Option<u64>,
    /// Stop when no input arrived for this many seconds.
    #[arg(long, default_value_t = 120.0, value_parser = super::parse_seconds)]
    pub idle_timeout: f64,
    /// Stop when no learner is alive for this many seconds (after having seen one).
    #[arg(long, default_value_t = 10.0, value_parser = super::parse_seconds)]
    pub learner_timeout: f64,
}

/// `trgail expert-stream`
#[derive(Debug, Args)]
pub struct ExpertStreamArgs {
    #[command(flatten)]
    pub zenoh: ZenohArgs,
    /// The run's task: a demonstrations file of another task is refused.
    #[arg(long, value_parser = parse_task, default_value = "pusher")]
    pub task: Task,
    /// Demonstrations file (MCAP of ExpertBatch) [default: the shipped demos of --task].
    #[arg(long, value_name = "FILE")]
    pub demos: Option<PathBuf>,
    /// Publish the first K trajectories.
    #[arg(long, value_name = "K", default_value_t = 1)]
    pub trajectories: usize,
    /// Stop after this many seconds (default: until the learner is gone, or killed).
    #[arg(long, value_parser = super::parse_seconds)]
    pub seconds: Option<f64>,
    /// Stop when no learner is alive for this many seconds (after having seen one).
    #[arg(long, default_value_t = 10.0, value_parser = super::parse_seconds)]
    pub learner_timeout: f64,
}

/// `trgail actor`
#[derive(Debug, Args)]
pub struct ActorArgs {
    #[command(flatten)]
    pub zenoh: ZenohArgs,
    #[command(flatten)]
    pub task: TaskArgs,
    /// This actor's id (unique within the run): its key is trgail/<run>/rollout/<id>.
    #[arg(long, default_value = "actor-0")]
    pub id: String,
    /// Environments.
    #[arg(long, default_value_t = 8)]
    pub envs: usize,
    /// Threads stepping them.
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Steps per fragment, per env.
    #[arg(long, default_value_t = 128)]
    pub fragment_steps: usize,
    /// Seed of the environments and of action sampling.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Backpressure: the fragments the learner takes from this actor per
    /// update. The actor then runs at most that × (--max-policy-lag + 1)
    /// fragments ahead of the learner instead of producing fragments it would
    /// drop as too old. 0 = no backpressure (the learner drops what is too old).
    #[arg(long, default_value_t = 0)]
    pub fragments_per_version: u64,
    /// The learner's --max-policy-lag, for the backpressure above (0 = synchronous).
    #[arg(long, default_value_t = 1)]
    pub max_policy_lag: u64,
    /// Stop after this many fragments (default: run until the learner goes away).
    #[arg(long)]
    pub max_fragments: Option<u64>,
    /// Stop when no learner is alive for this many seconds (after having seen one).
    #[arg(long, default_value_t = 10.0, value_parser = super::parse_seconds)]
    pub learner_timeout: f64,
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
