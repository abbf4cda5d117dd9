//! Command-line definitions (clap derive). Every flag has help text a
//! newcomer can follow; defaults equal the well-known values.

mod experiment;
mod roles;
pub mod settings;

pub use roles::{
    ActorArgs, CheckpointKind, DiscriminatorArgs, EvalArgs, ExpertStreamArgs, IdleTimeoutArgs, LearnerArgs,
    LearnerTimeoutArgs, RunDirArgs, TrainArgs,
};
pub use settings::TrainOverrides;
pub use experiment::{ExperimentCommand, PaperArgs};

use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;
use trgail_actor::Task;

/// trgail — train robot-arm policies with TRGAIL (GAIL + task-achievement
/// rewards) on MuJoCo Pusher, Striker and Thrower.
#[derive(Debug, Parser)]
#[command(name = "trgail", version, about, long_about = None)]
pub struct Cli {
    /// More log output on stderr (-v info, -vv debug, -vvv trace). RUST_LOG overrides.
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    pub verbose: u8,
    #[command(subcommand)]
    pub command: Command,
}

/// Top-level subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Train a policy (TRGAIL by default; --algo for the baselines): learner,
    /// discriminator, expert stream and actors in one process, each with its own
    /// zenoh session on loopback (no router needed).
    Train(TrainArgs),
    /// Run the learner role alone (actors connect to it over zenoh).
    Learner(LearnerArgs),
    /// Run one actor role: environments + policy inference, publishing rollouts.
    Actor(ActorArgs),
    /// Run the discriminator role: trains D(s, a) on the agent and expert streams and
    /// publishes versioned snapshots for the learner's imitation reward.
    Discriminator(DiscriminatorArgs),
    /// Publish demonstration trajectories on the expert stream (late joiners get all).
    ExpertStream(ExpertStreamArgs),
    /// Evaluate a saved policy on a task (deterministic by default).
    Eval(EvalArgs),
    /// A zenoh router (for multi-host runs and docker compose): routes until killed.
    Router(RouterArgs),
    /// Make a CA and one certificate per role for mutual TLS (`--tls DIR` on every role) and
    /// the router's access control (`trgail router --acl`).
    Certs(CertsArgs),
    /// Expert demonstrations: record a policy's trajectories to MCAP.
    #[command(subcommand)]
    Expert(ExpertCommand),
    /// Inspect and run the simulated tasks.
    #[command(subcommand)]
    Env(EnvCommand),
    /// Measure performance against a baseline taken in the same run.
    #[command(subcommand)]
    Bench(BenchCommand),
    /// Record every message of a run to an MCAP log until SIGINT/SIGTERM.
    Record(RecordArgs),
    /// Re-score every policy snapshot in an MCAP log (deterministic, fixed seeds).
    Rescore(RescoreArgs),
    /// Re-publish an MCAP log onto zenoh with its original timing (scaled).
    Replay(ReplayArgs),
    /// Export the transitions of an MCAP log as JSON lines or numpy .npz.
    Export(ExportArgs),
    /// Inspect MCAP logs.
    #[command(subcommand)]
    Log(LogCommand),
    /// Run the paper's experiment grid and write its table.
    #[command(subcommand)]
    Experiment(ExperimentCommand),
}

impl Command {
    /// Whether the command holds network sockets (zenoh sessions, a router): for those a
    /// peer that closes its end makes a write fail with `EPIPE`, which must stay an error
    /// the transport handles, never a `SIGPIPE` that kills the process (`main` keeps
    /// SIGPIPE ignored for them and restores its default only for the offline commands,
    /// whose job is printing to stdout, e.g. `trgail log info ... | head`).
    pub fn uses_network(&self) -> bool {
        match self {
            Command::Train(_)
            | Command::Learner(_)
            | Command::Actor(_)
            | Command::Discriminator(_)
            | Command::ExpertStream(_)
            | Command::Router(_)
            | Command::Record(_)
            | Command::Replay(_)
            | Command::Experiment(_)
            | Command::Bench(BenchCommand::Train(_)) => true,
            Command::Eval(_)
            | Command::Certs(_)
            | Command::Expert(_)
            | Command::Env(_)
            | Command::Rescore(_)
            | Command::Export(_)
            | Command::Log(_)
            | Command::Bench(BenchCommand::Env(_) | BenchCommand::Record(_)) => false,
        }
    }
}

/// `trgail record`
#[derive(Debug, Args)]
pub struct RecordArgs {
    /// Output MCAP file.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    #[command(flatten)]
    pub zenoh: crate::transport::ZenohArgs,
    /// Stop after this many seconds (default: until SIGINT/SIGTERM).
    #[arg(long, value_parser = parse_seconds)]
    pub seconds: Option<f64>,
    /// Also stop when the run's learner finishes (exit 0), or once it has been gone this many
    /// seconds without finishing (exit 1, so a restart policy brings the recorder back). An
    /// existing --out file is never overwritten: the log goes to <stem>-<n>.mcap beside it.
    #[arg(long, value_name = "SECONDS", value_parser = parse_seconds)]
    pub learner_timeout: Option<f64>,
}

/// `trgail log ...`
#[derive(Debug, Subcommand)]
pub enum LogCommand {
    /// Channels, message counts, time span, protocol and policy versions of a log.
    Info(LogInfoArgs),
}

/// `trgail log info`
#[derive(Debug, Args)]
pub struct LogInfoArgs {
    /// The MCAP file.
    pub file: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// `trgail bench record`
#[derive(Debug, Args)]
pub struct BenchRecordArgs {
    /// Seconds of writing through the log writer.
    #[arg(long, default_value_t = 3.0, value_parser = parse_seconds)]
    pub seconds: f64,
    /// Also write a log of at least this many MB and measure the peak memory (RSS) of
    /// `log info` and `rescore` reading it.
    #[arg(long, value_name = "MB", value_parser = clap::value_parser!(u64).range(1..=100_000))]
    pub read_mb: Option<u64>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// `trgail env ...`
#[derive(Debug, Subcommand)]
pub enum EnvCommand {
    /// Print a task's dimensions, timing, control and joint ranges.
    Info(EnvInfoArgs),
    /// Run episodes with a scripted policy and print each episode's score and return.
    Rollout(RolloutArgs),
}

/// `trgail router`
#[derive(Debug, Args)]
pub struct RouterArgs {
    #[command(flatten)]
    pub zenoh: crate::transport::ZenohArgs,
    /// Stop after this many seconds (default: run until killed, or SIGINT/SIGTERM).
    #[arg(long, value_parser = parse_seconds)]
    pub seconds: Option<f64>,
    /// Stop once the learner of --run has finished its training and left, so `docker compose
    /// up` returns when the run is over.
    #[arg(long)]
    pub until_run_ends: bool,
    /// Enforce this zenoh access-control policy (a JSON5 file holding the `access_control`
    /// object, e.g. deploy/secure/acl.json5): subjects are certificate common names, so it
    /// needs --tls.
    #[arg(long, value_name = "FILE", env = "TRGAIL_ACL")]
    pub acl: Option<PathBuf>,
}

/// `trgail certs`
#[derive(Debug, Args)]
pub struct CertsArgs {
    /// Directory to write ca.pem, ca.key and <role>.pem/<role>.key into (created if needed).
    /// A complete set already there is kept.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Another name (host name or IP address) the certificates answer to, e.g. the learner
    /// machine's address that actors connect to (repeatable). localhost, 127.0.0.1, ::1 and the
    /// role's own name (`router` for compose) are always included.
    #[arg(long, value_name = "NAME")]
    pub san: Vec<String>,
    /// Days the certificates are valid.
    #[arg(long, default_value_t = 365, value_parser = clap::value_parser!(u32).range(1..=36_500))]
    pub days: u32,
    /// Replace whatever certificate files are there.
    #[arg(long)]
    pub force: bool,
}

/// `trgail rescore`
#[derive(Debug, Args)]
pub struct RescoreArgs {
    /// The MCAP log (e.g. D/log.mcap of a training run).
    pub file: PathBuf,
    /// Task [default: the log's own run metadata, else config.toml beside the log].
    #[arg(long, value_parser = parse_task)]
    pub task: Option<Task>,
    /// The MJCF model the run trained on [default: the one the log's metadata names, else the
    /// embedded model].
    #[arg(long, value_name = "PATH")]
    pub model: Option<PathBuf>,
    /// Episodes per snapshot.
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub episodes: u32,
    /// Evaluate every N-th snapshot (the last one always).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub every: u32,
    /// Seed of the evaluation resets (the same for every snapshot).
    #[arg(long, default_value_t = 1_000_000)]
    pub seed: u64,
    /// Write the score-against-env-steps curve here (SVG).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// `trgail replay`
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// The MCAP log.
    pub file: PathBuf,
    #[command(flatten)]
    pub zenoh: crate::transport::ZenohArgs,
    /// Time scale: 1 = original timing, 2 = twice as fast, 0 = as fast as possible.
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
    /// Only topics matching this zenoh key expression (`*` one segment, `**` any number,
    /// `$*` within a segment), e.g. 'trgail/*/rollout/**'.
    #[arg(long, default_value = "**")]
    pub topics: String,
    /// Publish under this run id instead of the recorded one (keys trgail/<run>/...).
    #[arg(long = "as-run", value_name = "ID")]
    pub as_run: Option<String>,
    /// Publish even onto a run whose learner is alive. Its actors would adopt a replayed policy
    /// snapshot with a higher version than the learner's, so replay refuses that by default.
    #[arg(long)]
    pub force: bool,
}

/// Output formats of `trgail export`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ExportFormat {
    /// One JSON object per transition.
    Jsonl,
    /// A numpy .npz archive of arrays.
    Npz,
}

/// `trgail export`
#[derive(Debug, Args)]
pub struct ExportArgs {
    /// The MCAP log (a training log or a demonstrations file).
    pub file: PathBuf,
    /// Output format.
    #[arg(long, value_enum)]
    pub format: ExportFormat,
    /// Only topics matching this zenoh key expression (`*` one segment, `**` any number,
    /// `$*` within a segment), e.g. 'trgail/*/rollout/**' or 'trgail/*/expert'.
    #[arg(long, default_value = "**")]
    pub topics: String,
    /// Output file.
    #[arg(long, value_name = "PATH")]
    pub out: PathBuf,
}

/// `trgail expert ...`
#[derive(Debug, Subcommand)]
pub enum ExpertCommand {
    /// Run a policy (its mean action, or sampled with --stochastic) and write its trajectories
    /// as ExpertBatch messages (MCAP).
    Record(ExpertRecordArgs),
}

/// `trgail expert record`
#[derive(Debug, Args)]
pub struct ExpertRecordArgs {
    /// Policy file (.safetensors) or checkpoint directory.
    #[arg(long, value_name = "PATH")]
    pub policy: PathBuf,
    #[command(flatten)]
    pub task: TaskArgs,
    /// Trajectories to record (100 steps each).
    #[arg(long, default_value_t = 15)]
    pub episodes: usize,
    /// Sample the expert's actions from its Gaussian policy (the paper's τ_E ∼ π_E) instead
    /// of taking its mean action: demonstrations whose action noise matches a sampling agent's.
    #[arg(long)]
    pub stochastic: bool,
    /// With --stochastic: multiply the expert's action std by this factor (its mean action
    /// unchanged), e.g. 0.5 for demonstrations half as noisy as the policy file's own noise.
    #[arg(long, value_name = "F", default_value_t = 1.0, requires = "stochastic")]
    pub std_scale: f32,
    /// Keep only episodes that achieve the task at least once (score > 0), drawing more
    /// until --episodes are kept (at most 20 × --episodes episodes): a demonstration set
    /// without failed attempts, as the paper's (its Thrower demonstrations score 87 in every
    /// column). How many were discarded is printed.
    #[arg(long)]
    pub successes_only: bool,
    /// Seed of the resets (and of the action noise with --stochastic).
    #[arg(long, default_value_t = 2_000_000)]
    pub seed: u64,
    /// Output MCAP file.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

/// `trgail bench ...`
#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// Environment steps/s against a bare mj_step loop on the same model and threads.
    Env(BenchEnvArgs),
    /// End-to-end PPO steps/s over zenoh against the same envs + inference without learning.
    Train(BenchTrainArgs),
    /// MCAP log writer MB/s on rollout fragments against a raw sequential write of the same bytes.
    Record(BenchRecordArgs),
}

/// `trgail bench train`
#[derive(Debug, Args)]
pub struct BenchTrainArgs {
    /// Task: pusher, striker or thrower.
    #[arg(long, value_parser = parse_task, default_value = "pusher")]
    pub task: Task,
    /// Algorithm; anything but ppo is also compared with a PPO run of the same length
    /// (`ratio_vs_ppo`).
    #[arg(long, default_value = "ppo", value_parser = |s: &str| s.parse::<crate::config::Algo>())]
    pub algo: crate::config::Algo,
    /// Seconds of training (and again of the no-learning baseline, and of the PPO baseline),
    /// each split into --windows windows interleaved A B, B A, A B, … against drift.
    #[arg(long, default_value_t = 20.0, value_parser = parse_seconds)]
    pub seconds: f64,
    /// Windows per side (at least 2): more, shorter windows average out a shared VM's
    /// speed swings (each end-to-end window also pays ~0.3 s of start-up, not counted).
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(2..=64))]
    pub windows: u32,
    /// The actors' shape, as in `train`.
    #[command(flatten)]
    pub actor: settings::ActorSettings,
    /// Run directory for the training part (the windows in `1`, `2`, …, `ppo-1`, `ppo-2`, …)
    /// [default: a temporary directory].
    #[arg(long)]
    pub run_dir: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Which task, and optionally which model file.
#[derive(Debug, Args)]
pub struct TaskArgs {
    /// Task: pusher, striker or thrower.
    #[arg(long, value_parser = parse_task)]
    pub task: Task,
    /// Load this MJCF file instead of the embedded model. It must have the
    /// task's body and joint names (e.g. Gymnasium's pusher.xml for pusher).
    #[arg(long, value_name = "PATH")]
    pub model: Option<PathBuf>,
}

/// `trgail env info`
#[derive(Debug, Args)]
pub struct EnvInfoArgs {
    #[command(flatten)]
    pub task: TaskArgs,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// A policy that needs no training.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ScriptedKind {
    /// Uniform random torques over the control range.
    Random,
    /// Zero torques.
    Zero,
}

/// `trgail env rollout`
#[derive(Debug, Args)]
pub struct RolloutArgs {
    #[command(flatten)]
    pub task: TaskArgs,
    /// Policy to run.
    #[arg(long, value_enum, default_value_t = ScriptedKind::Random)]
    pub policy: ScriptedKind,
    /// Number of episodes (100 steps each).
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub episodes: u32,
    /// Seed of the resets and of the random policy; the same seed gives the same episodes.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Environments run side by side (each seeded from --seed and its index,
    /// so the episodes depend on this number too).
    #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u32).range(1..=65_536))]
    pub envs: u32,
    /// Threads stepping the environments (results do not depend on it).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=256))]
    pub threads: u32,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// `trgail bench env`
#[derive(Debug, Args)]
pub struct BenchEnvArgs {
    #[command(flatten)]
    pub task: TaskArgs,
    /// Environments in the batch.
    #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u32).range(1..=65_536))]
    pub envs: u32,
    /// Threads stepping the batch (and running the raw mj_step baseline).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=256))]
    pub threads: u32,
    /// Seconds to measure each of the two loops.
    #[arg(long, default_value_t = 3.0, value_parser = parse_seconds)]
    pub seconds: f64,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

pub(crate) fn parse_task(s: &str) -> Result<Task, String> {
    s.parse::<Task>().map_err(|e| e.to_string())
}

pub(crate) use crate::transport::parse_seconds;
