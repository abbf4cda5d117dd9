//! The run-config flags: every flag here overrides one key of a [`TrainConfig`] (the
//! `--config FILE` or the defaults), and its help names that key and shows the default that
//! actually runs, read from [`TrainConfig::default`] (never written by hand).
//!
//! The flags come in groups so each role takes only what it reads: [`RunArgs`] (config file,
//! task, model, seed: every role), [`ActorSettings`] (the actors' shape), [`DemoArgs`]
//! (demonstrations), [`AlgoArgs`] (algorithm, reward, budget, PPO, BC), [`DiscArgs`] (the
//! discriminator). [`TrainOverrides`] is all of them, for `train`, `learner` and
//! `discriminator`.

use super::parse_task;
use crate::config::task_defaults::task_default_notes;
use crate::config::{Algo, TrainConfig};
use crate::demos::DemoSet;
use clap::Args;
use std::path::PathBuf;
use std::sync::OnceLock;
use trgail_actor::Task;
use trgail_discriminator::DiscInputs;
use trgail_learner::{IlSchedule, Psi, RewardKind};

/// The default of the dotted config key `key` (`steps`, `imitation.w_il`) as the help shows
/// it: strings bare, everything else as TOML writes it; `None` for a key that is unset by
/// default (or unknown).
pub fn config_default(key: &str) -> Option<String> {
    static DEFAULTS: OnceLock<toml::Value> = OnceLock::new();
    let table = DEFAULTS.get_or_init(|| {
        toml::Value::try_from(TrainConfig::default()).expect("the default config serializes")
    });
    let value = key.split('.').try_fold(table, |v, k| v.get(k))?;
    Some(match value {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    })
}

/// `text` followed by `[config KEY; default: VALUE]` (or `default: unset, UNSET` when the key
/// has no default value): the help of a flag that overrides `key`.
/// Where a task's own default differs ([`task_default_notes`]), it follows:
/// `[config KEY; default: VALUE; thrower: VALUE (ALGOS)]`.
pub fn help_for(text: &str, key: &str, unset: &str) -> String {
    let notes: String = task_default_notes(key).iter().map(|n| format!("; {n}")).collect();
    match config_default(key) {
        Some(v) => format!("{text} [config {key}; default: {v}{notes}]"),
        None => format!("{text} [config {key}; default: unset, {unset}{notes}]"),
    }
}

/// `help_for` of a key that always has a default.
fn h(text: &str, key: &str) -> String {
    help_for(text, key, "")
}

/// Sets `slot` when the flag was given.
fn set<T: Clone>(slot: &mut T, v: &Option<T>) {
    if let Some(v) = v {
        *slot = v.clone();
    }
}

/// The config file and the settings every role reads.
#[derive(Debug, Clone, Args, Default)]
pub struct RunArgs {
    /// TOML config file (e.g. a previous run's D/config.toml); the flags below override it.
    /// Without it, the defaults shown in this help apply.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    #[arg(long, value_parser = parse_task, help = h("Task: pusher, striker or thrower.", "task"))]
    pub task: Option<Task>,
    #[arg(long, value_name = "PATH", help = help_for("An MJCF file to load instead of the embedded model (it must have the task's body and joint names).", "model", "the embedded model"))]
    pub model: Option<PathBuf>,
    #[arg(long, help = h("Base seed (envs, actions, network init).", "seed"))]
    pub seed: Option<u64>,
    #[arg(long, value_name = "BOOL", help = h("Start from the task's own defaults where they differ from the global ones (today Thrower's σ floor for trgail, gail and ppo; the help of each such flag names them); false = the global defaults for every task.", "task_defaults"))]
    pub task_defaults: Option<bool>,
}

impl RunArgs {
    /// The config file over the defaults of the run's task and algorithm (`algo` as the
    /// flags give it), with these flags applied ([`TrainConfig::layered`]). Not validated
    /// yet: the other groups apply first.
    pub fn load(&self, algo: Option<Algo>) -> anyhow::Result<TrainConfig> {
        let mut c = TrainConfig::layered(self.config.as_deref(), self.task, algo, self.task_defaults)?;
        if let Some(m) = &self.model {
            c.model = Some(m.clone());
        }
        set(&mut c.seed, &self.seed);
        Ok(c)
    }
}

/// The actors' shape: how many, how wide, how far ahead of the learner.
#[derive(Debug, Clone, Args, Default)]
pub struct ActorSettings {
    #[arg(long, help = h("Actors in the run (threads of `train`; processes otherwise). With --steps-per-update 0 the learner takes one fragment from each per update.", "actors"))]
    pub actors: Option<usize>,
    #[arg(long, visible_alias = "envs", help = h("Environments per actor.", "envs_per_actor"))]
    pub envs_per_actor: Option<usize>,
    #[arg(long, visible_alias = "threads", help = h("Threads stepping each actor's environments.", "threads_per_actor"))]
    pub threads_per_actor: Option<usize>,
    #[arg(long, help = h("Steps per rollout fragment, per env.", "fragment_steps"))]
    pub fragment_steps: Option<usize>,
    #[arg(long, help = h("Accept fragments at most this many policy versions old; 0 = synchronous.", "max_policy_lag"))]
    pub max_policy_lag: Option<u64>,
    #[arg(long, value_name = "RHO", help = h("Step-to-step correlation of the actors' action noise, in [0, 1): ε_t = ρ·ε_(t−1) + √(1−ρ²)·ξ_t, restarted each episode; 0 = white noise.", "noise_correlation"))]
    pub noise_correlation: Option<f64>,
}

impl ActorSettings {
    /// Applies the given flags to `c`.
    pub fn apply(&self, c: &mut TrainConfig) {
        set(&mut c.actors, &self.actors);
        set(&mut c.envs_per_actor, &self.envs_per_actor);
        set(&mut c.threads_per_actor, &self.threads_per_actor);
        set(&mut c.fragment_steps, &self.fragment_steps);
        set(&mut c.max_policy_lag, &self.max_policy_lag);
        set(&mut c.noise_correlation, &self.noise_correlation);
    }
}

/// Which demonstrations.
#[derive(Debug, Clone, Args, Default)]
pub struct DemoArgs {
    #[arg(long, value_name = "FILE", help = help_for("Demonstrations (MCAP of ExpertBatch, e.g. from `trgail expert record`).", "demos", "the shipped demos of the task"))]
    pub demos: Option<PathBuf>,
    #[arg(long, value_name = "SET", value_parser = |s: &str| s.parse::<DemoSet>(), help = h("Shipped demonstrations used without --demos: sampled (the expert's actions sampled from its policy, as the paper's) or mean (its mean action).", "demo_set"))]
    pub demo_set: Option<DemoSet>,
    #[arg(long, value_name = "K", help = h("Use the first K demonstration trajectories.", "trajectories"))]
    pub trajectories: Option<usize>,
    #[arg(long, value_name = "FRACTION", help = h("Fraction of the actors' episodes started from a demonstration's start draw (object or goal position) instead of a random one, so D cannot tell agent from expert by the start alone; evaluation keeps random starts.", "demo_starts"))]
    pub demo_starts: Option<f64>,
}

impl DemoArgs {
    /// Applies the given flags to `c`.
    pub fn apply(&self, c: &mut TrainConfig) {
        if let Some(d) = &self.demos {
            c.demos = Some(d.clone());
        }
        set(&mut c.demo_set, &self.demo_set);
        set(&mut c.trajectories, &self.trajectories);
        set(&mut c.demo_starts, &self.demo_starts);
    }
}

/// The algorithm, its reward and budget, and the learner's hyper-parameters.
#[derive(Debug, Clone, Args, Default)]
pub struct AlgoArgs {
    #[arg(long, value_parser = |s: &str| s.parse::<Algo>(), help = h("Algorithm: trgail (task + imitation reward), gail (imitation only), ppo (task reward only), bc (behaviour cloning), bc+ppo (BC, then PPO), trgail+bc (BC, then TRGAIL).", "algo"))]
    pub algo: Option<Algo>,
    #[arg(long, value_parser = |s: &str| s.parse::<RewardKind>(), help = h("The environment reward used as r_task: task (binary achievement, the paper's) or dense (shaped; for training experts with --algo ppo).", "reward"))]
    pub reward: Option<RewardKind>,
    #[arg(long, help = h("Weight of the task reward.", "imitation.w_task"))]
    pub w_task: Option<f64>,
    #[arg(long, help = h("Weight of the imitation reward ψ(D) (the paper's is 1).", "imitation.w_il"))]
    pub w_il: Option<f64>,
    #[arg(long, value_name = "SCHEDULE", help = h("How w_il changes: constant, linear:END (to END at the end of the run) or adaptive (w_il·(1 − task success rate)).", "imitation.schedule"))]
    pub il_schedule: Option<IlSchedule>,
    #[arg(long, help = h("ψ of D: log-d (the paper's log D), neg-log-1m-d (−log(1−D)) or logit.", "imitation.psi"))]
    pub psi: Option<Psi>,
    #[arg(long, help = h("Behaviour-cloning gradient steps (bc, bc+ppo, trgail+bc).", "bc.steps"))]
    pub bc_steps: Option<usize>,
    #[arg(long, help = h("Env steps to consume in total.", "steps"))]
    pub steps: Option<u64>,
    #[arg(long, help = h("Samples per PPO update; 0 = one fragment per actor.", "steps_per_update"))]
    pub steps_per_update: Option<usize>,
    #[arg(long, help = h("Checkpoint every this many updates; 0 = only at the end.", "checkpoint_every"))]
    pub checkpoint_every: Option<u64>,
    #[arg(long, help = h("Episodes of the final deterministic evaluation.", "eval_episodes"))]
    pub eval_episodes: Option<usize>,
    #[arg(long, help = h("PPO learning rate (annealed linearly to 0 unless --anneal-lr false).", "ppo.learning_rate"))]
    pub lr: Option<f64>,
    #[arg(long, value_name = "BOOL", help = h("Anneal the PPO learning rate linearly to 0 over the run (true/false).", "ppo.anneal_lr"))]
    pub anneal_lr: Option<bool>,
    #[arg(long, help = h("PPO entropy coefficient.", "ppo.ent_coef"))]
    pub ent_coef: Option<f64>,
    #[arg(long, allow_hyphen_values = true, help = h("The policy's initial log σ per action dimension (-1: σ ≈ 0.37, as the TRGAIL authors' code).", "ppo.init_log_std"))]
    pub init_log_std: Option<f64>,
    #[arg(long, allow_hyphen_values = true, value_name = "LOG_STD", help = help_for("A floor on the policy's log σ (0.5: σ never below 1.65); held through the run unless --min-log-std-release.", "ppo.min_log_std", "no floor"))]
    pub min_log_std: Option<f64>,
    #[arg(long, value_name = "FRACTION", help = help_for("Release the σ floor: hold it for this fraction of the run, then lower it linearly to --min-log-std-end.", "ppo.min_log_std_release", "held through the run"))]
    pub min_log_std_release: Option<f64>,
    #[arg(long, allow_hyphen_values = true, value_name = "LOG_STD", help = h("The σ floor's value at the end of the run when it is released.", "ppo.min_log_std_end"))]
    pub min_log_std_end: Option<f64>,
    #[arg(long, value_name = "BOOL", help = h("Pin log σ to the released floor: once it falls it is a ceiling too, so σ follows it down (true/false).", "ppo.pin_log_std"))]
    pub pin_log_std: Option<bool>,
}

impl AlgoArgs {
    /// Applies the given flags to `c`.
    pub fn apply(&self, c: &mut TrainConfig) {
        set(&mut c.algo, &self.algo);
        set(&mut c.reward, &self.reward);
        set(&mut c.imitation.w_task, &self.w_task);
        set(&mut c.imitation.w_il, &self.w_il);
        set(&mut c.imitation.schedule, &self.il_schedule);
        set(&mut c.imitation.psi, &self.psi);
        set(&mut c.bc.steps, &self.bc_steps);
        set(&mut c.steps, &self.steps);
        set(&mut c.steps_per_update, &self.steps_per_update);
        set(&mut c.checkpoint_every, &self.checkpoint_every);
        set(&mut c.eval_episodes, &self.eval_episodes);
        set(&mut c.ppo.learning_rate, &self.lr);
        set(&mut c.ppo.anneal_lr, &self.anneal_lr);
        set(&mut c.ppo.ent_coef, &self.ent_coef);
        set(&mut c.ppo.init_log_std, &self.init_log_std);
        set(&mut c.ppo.min_log_std, &self.min_log_std.map(Some));
        set(&mut c.ppo.min_log_std_release, &self.min_log_std_release.map(Some));
        set(&mut c.ppo.min_log_std_end, &self.min_log_std_end);
        set(&mut c.ppo.pin_log_std, &self.pin_log_std);
    }
}

/// The discriminator's settings (trgail, gail).
#[derive(Debug, Clone, Args, Default)]
pub struct DiscArgs {
    #[arg(long, help = h("Discriminator learning rate.", "disc.lr"))]
    pub disc_lr: Option<f64>,
    #[arg(long, help = h("Discriminator rows per training step (half expert, half agent).", "disc.batch"))]
    pub disc_batch: Option<usize>,
    #[arg(long, help = h("Discriminator training steps per PPO update.", "disc.steps_per_update"))]
    pub disc_steps_per_update: Option<usize>,
    #[arg(long, value_name = "BOOL", help = h("Anneal the discriminator's learning rate to 0 with the policy's (true/false).", "disc.anneal_lr"))]
    pub disc_anneal_lr: Option<bool>,
    #[arg(long, help = h("One-sided label smoothing: expert rows' target is 1 minus this (0 = off).", "disc.label_smoothing"))]
    pub disc_label_smoothing: Option<f64>,
    #[arg(long, value_name = "X", help = h("Noise on the expert's actions as D trains, as a multiple of the agent's current action σ (1 = matched; 0 = off).", "disc.expert_noise"))]
    pub disc_expert_noise: Option<f64>,
    #[arg(long, value_name = "F", help = h("The agent's own episodes that achieved the task join D's demonstrations, up to this share of its expert rows (trgail only; 0 = off, < 1).", "disc.success_share"))]
    pub disc_success_share: Option<f64>,
    #[arg(long, value_name = "ROWS", help = h("Most rows of the agent's successful episodes kept for --disc-success-share.", "disc.success_replay"))]
    pub disc_success_replay: Option<usize>,
    #[arg(long, value_name = "N", help = h("Scale --disc-success-share by how much of the goal square (N x N cells) the successful episodes cover (0 = off).", "disc.success_cells"))]
    pub disc_success_cells: Option<usize>,
    #[arg(long, value_name = "COL,COL", value_delimiter = ',', help = h("Observation columns the discriminator does not read, comma-separated (e.g. 20,21,22, the goal's): it judges the motion whatever the goal.", "disc.ignore_obs"))]
    pub disc_ignore_obs: Option<Vec<usize>>,
    #[arg(long, help = h("Most recent agent transitions the discriminator trains on.", "disc.agent_replay"))]
    pub disc_agent_replay: Option<usize>,
    #[arg(long, help = h("Discriminator gradient-penalty weight (0 = off).", "disc.grad_penalty"))]
    pub grad_penalty: Option<f64>,
    #[arg(long, help = h("Discriminator entropy-bonus weight (0 = off).", "disc.entropy_bonus"))]
    pub disc_entropy: Option<f64>,
    #[arg(long, visible_alias = "publish-every", help = h("Publish a discriminator snapshot every this many training steps.", "disc.publish_every"))]
    pub disc_publish_every: Option<u64>,
    #[arg(long, value_name = "INPUTS", help = h("What the discriminator reads: obs-action (D(s, a), GAIL's) or obs (D(s), the observation alone).", "disc.inputs"))]
    pub disc_inputs: Option<DiscInputs>,
    #[arg(long, value_name = "W,W", value_delimiter = ',', help = h("Discriminator hidden-layer widths, comma-separated (e.g. 128,128).", "disc.hidden"))]
    pub disc_hidden: Option<Vec<usize>>,
}

impl DiscArgs {
    /// Applies the given flags to `c`.
    pub fn apply(&self, c: &mut TrainConfig) {
        let d = &mut c.disc;
        set(&mut d.lr, &self.disc_lr);
        set(&mut d.batch, &self.disc_batch);
        set(&mut d.steps_per_update, &self.disc_steps_per_update);
        set(&mut d.anneal_lr, &self.disc_anneal_lr);
        set(&mut d.label_smoothing, &self.disc_label_smoothing);
        set(&mut d.expert_noise, &self.disc_expert_noise);
        set(&mut d.success_share, &self.disc_success_share);
        set(&mut d.success_replay, &self.disc_success_replay);
        set(&mut d.success_cells, &self.disc_success_cells);
        set(&mut d.ignore_obs, &self.disc_ignore_obs);
        set(&mut d.agent_replay, &self.disc_agent_replay);
        set(&mut d.grad_penalty, &self.grad_penalty);
        set(&mut d.entropy_bonus, &self.disc_entropy);
        set(&mut d.publish_every, &self.disc_publish_every);
        set(&mut d.inputs, &self.disc_inputs);
        set(&mut d.hidden, &self.disc_hidden);
    }
}

/// Every run-config flag: what `train`, `learner` and `discriminator` take.
#[derive(Debug, Clone, Args, Default)]
pub struct TrainOverrides {
    #[command(flatten)]
    pub run: RunArgs,
    #[command(flatten)]
    pub actor: ActorSettings,
    #[command(flatten)]
    pub demos: DemoArgs,
    #[command(flatten)]
    pub algo: AlgoArgs,
    #[command(flatten)]
    pub disc: DiscArgs,
}

impl TrainOverrides {
    /// The config file (or defaults) with every given flag applied. Not validated here: the
    /// [`RunContext`](crate::run::RunContext) every role starts from validates it.
    pub fn resolve(&self) -> anyhow::Result<TrainConfig> {
        let mut c = self.run.load(self.algo.algo)?;
        self.actor.apply(&mut c);
        self.demos.apply(&mut c);
        self.algo.apply(&mut c);
        self.disc.apply(&mut c);
        Ok(c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_come_from_the_config() {
        assert_eq!(config_default("steps").as_deref(), Some("1000000"));
        assert_eq!(config_default("algo").as_deref(), Some("trgail"));
        assert_eq!(config_default("imitation.w_il").as_deref(), Some("0.1"));
        assert_eq!(config_default("disc.publish_every").as_deref(), Some("2"));
        assert_eq!(config_default("demos"), None);
        assert_eq!(config_default("no.such.key"), None);
        assert_eq!(h("Env steps.", "steps"), "Env steps. [config steps; default: 1000000]");
        assert_eq!(config_default("ppo.anneal_lr").as_deref(), Some("true"));
        assert_eq!(config_default("disc.inputs").as_deref(), Some("obs-action"));
        assert_eq!(
            help_for("Floor.", "ppo.min_log_std", "no floor"),
            "Floor. [config ppo.min_log_std; default: unset, no floor; thrower: 0.0 (trgail, gail, ppo)]"
        );
    }

    #[test]
    fn the_flags_task_and_algorithm_pick_the_task_defaults() {
        use clap::Parser;
        #[derive(Parser)]
        struct Cli {
            #[command(flatten)]
            settings: TrainOverrides,
        }
        let resolve = |args: &[&str]| Cli::try_parse_from(args).unwrap().settings.resolve().unwrap();
        assert_eq!(resolve(&["t", "--task", "thrower"]).ppo.min_log_std, Some(0.0));
        assert_eq!(resolve(&["t", "--task", "thrower", "--algo", "bc+ppo"]).ppo.min_log_std, None);
        assert_eq!(resolve(&["t", "--task", "thrower", "--task-defaults", "false"]).ppo.min_log_std, None);
        assert_eq!(resolve(&["t", "--task", "thrower", "--min-log-std", "-0.5"]).ppo.min_log_std, Some(-0.5));
        assert_eq!(resolve(&["t", "--task", "striker"]).ppo, TrainConfig::default().ppo);
    }

    #[test]
    fn the_learning_rate_schedule_and_the_discriminator_inputs_and_widths_are_flags() {
        use clap::Parser;
        #[derive(Parser)]
        struct Cli {
            #[command(flatten)]
            algo: AlgoArgs,
            #[command(flatten)]
            disc: DiscArgs,
        }
        let cli = Cli::try_parse_from(["t", "--anneal-lr", "false", "--disc-inputs", "obs", "--disc-hidden", "128,96"]).unwrap();
        let mut c = TrainConfig::default();
        cli.algo.apply(&mut c);
        cli.disc.apply(&mut c);
        assert!(!c.ppo.anneal_lr);
        assert_eq!(c.disc.inputs, DiscInputs::Obs);
        assert_eq!(c.disc.hidden, [128, 96]);
        assert!(Cli::try_parse_from(["t", "--disc-inputs", "action"]).is_err());
        assert!(Cli::try_parse_from(["t", "--disc-hidden", "64,x"]).is_err());
    }
}
