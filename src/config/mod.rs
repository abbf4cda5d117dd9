//! `TrainConfig`: everything a training run needs, as one TOML file
//! (`D/config.toml` of every run, re-runnable with `--config`), with
//! command-line overrides applied on top, over the defaults of its task ([`task_defaults`]).

pub mod task_defaults;

use anyhow::Context;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use trgail_discriminator::DiscSettings;
use trgail_learner::{BcConfig, PpoConfig, RewardConfig, RewardKind, RewardSettings};

/// The algorithm to train: TRGAIL and the paper's baselines, from one runtime.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
pub enum Algo {
    /// PPO on `w_task·r_task + w_il·ψ(D)`: task reward plus GAIL's imitation reward.
    #[serde(rename = "trgail")]
    Trgail,
    /// GAIL: PPO on the imitation reward alone (`w_task` = 0).
    #[serde(rename = "gail")]
    Gail,
    /// PPO on the task reward alone (`w_il` = 0, no discriminator).
    #[serde(rename = "ppo")]
    Ppo,
    /// Behaviour cloning: supervised maximum likelihood on the demonstrations; the actors
    /// only evaluate.
    #[serde(rename = "bc")]
    Bc,
    /// BC pretraining, then PPO on the task reward.
    #[serde(rename = "bc+ppo")]
    #[value(name = "bc+ppo")]
    BcPpo,
    /// BC pretraining, then TRGAIL (task reward plus the imitation reward): not in the
    /// paper, whose TRGAIL starts from scratch.
    #[serde(rename = "trgail+bc")]
    #[value(name = "trgail+bc")]
    TrgailBc,
}

impl Algo {
    /// Every algorithm, in the order help texts and tables list them.
    pub const ALL: [Algo; 6] = [Algo::Trgail, Algo::Gail, Algo::Ppo, Algo::Bc, Algo::BcPpo, Algo::TrgailBc];

    /// The name used on the command line, in config files and in result tables.
    pub fn name(self) -> &'static str {
        match self {
            Algo::Trgail => "trgail",
            Algo::Gail => "gail",
            Algo::Ppo => "ppo",
            Algo::Bc => "bc",
            Algo::BcPpo => "bc+ppo",
            Algo::TrgailBc => "trgail+bc",
        }
    }

    /// Whether the run needs a discriminator (and so an expert stream).
    pub fn uses_discriminator(self) -> bool {
        matches!(self, Algo::Trgail | Algo::Gail | Algo::TrgailBc)
    }

    /// Whether the run needs demonstrations at all.
    pub fn uses_demos(self) -> bool {
        !matches!(self, Algo::Ppo)
    }

    /// Whether the learner behaviour-clones the demonstrations first.
    pub fn uses_bc(self) -> bool {
        matches!(self, Algo::Bc | Algo::BcPpo | Algo::TrgailBc)
    }

    /// Whether the run trains until `steps` env steps: every algorithm but bc, which runs
    /// its `bc.steps` in a fixed number of rounds, each evaluated by one update's worth
    /// of actor fragments.
    pub fn uses_step_budget(self) -> bool {
        !matches!(self, Algo::Bc)
    }
}

impl std::fmt::Display for Algo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Algo {
    type Err = String;
    fn from_str(s: &str) -> Result<Algo, String> {
        Algo::ALL
            .into_iter()
            .find(|a| a.name() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = Algo::ALL.iter().map(|a| a.name()).collect();
                format!("unknown algorithm {s:?}: expected one of {}", names.join(", "))
            })
    }
}

/// Which of the two shipped demonstration sets a run uses (when it names no `demos` file).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DemoSet {
    /// Actions sampled from the expert's Gaussian policy (the paper's τ_E ∼ π_E;
    /// `data/demos/<task>-sampled.mcap`, `trgail expert record --stochastic`).
    Sampled,
    /// The expert's mean action (`data/demos/<task>.mcap`).
    Mean,
}

impl DemoSet {
    /// The name in configs and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            DemoSet::Sampled => "sampled",
            DemoSet::Mean => "mean",
        }
    }
}

impl std::fmt::Display for DemoSet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for DemoSet {
    type Err = String;
    fn from_str(s: &str) -> Result<DemoSet, String> {
        [DemoSet::Sampled, DemoSet::Mean]
            .into_iter()
            .find(|d| d.name() == s)
            .ok_or_else(|| format!("unknown demonstration set {s:?}: expected sampled or mean"))
    }
}

/// A training run's settings. Every field has a default; a TOML file may set any subset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainConfig {
    /// Task: pusher, striker or thrower.
    pub task: String,
    /// Start from the defaults of the task where they differ from the global ones (today
    /// Thrower's σ floor for trgail, gail and ppo: [`task_defaults`]); false = the global
    /// defaults for every task. Read when the config is loaded, not by the run.
    pub task_defaults: bool,
    /// Optional MJCF file to use instead of the embedded model.
    pub model: Option<PathBuf>,
    /// Algorithm.
    pub algo: Algo,
    /// The environment reward the learner uses as `r_task`: task (binary achievement, the
    /// paper's) or dense (shaped, for training experts).
    pub reward: RewardKind,
    /// Demonstrations file (MCAP of ExpertBatch); unset = the shipped demos of the task, of
    /// the set `demo_set` names.
    pub demos: Option<PathBuf>,
    /// Which shipped demonstrations a run without a `demos` file uses: `sampled` (the
    /// expert's actions sampled from its policy, the paper's τ_E ∼ π_E) or `mean` (its mean
    /// action).
    pub demo_set: DemoSet,
    /// Demonstration trajectories used (the first K of the file).
    pub trajectories: usize,
    /// Fraction (0..=1) of the actors' episodes that start from a demonstration's start
    /// draw (Pusher's object, Striker's and Thrower's goal position) instead of a fresh
    /// random one, so D cannot tell agent from expert by the start alone (algorithms with
    /// demonstrations; evaluation always uses random starts). 0 = off.
    pub demo_starts: f64,
    /// Env steps to consume in total.
    pub steps: u64,
    /// Actor processes (threads, in the embedded run).
    pub actors: usize,
    /// Environments per actor.
    pub envs_per_actor: usize,
    /// Threads stepping each actor's environments.
    pub threads_per_actor: usize,
    /// Steps per rollout fragment (per env).
    pub fragment_steps: usize,
    /// Samples per PPO update; 0 = one fragment from every actor
    /// (actors × envs_per_actor × fragment_steps).
    pub steps_per_update: usize,
    /// Accept fragments at most this many policy versions old (0 = synchronous).
    pub max_policy_lag: u64,
    /// Step-to-step correlation ρ in `[0, 1)` of the actors' action noise ε
    /// ([`trgail_actor::ActionNoise`]: each ε still N(0, 1), so the policy's log-densities
    /// are unchanged). 0 = white noise, a fresh draw every step.
    pub noise_correlation: f64,
    /// Checkpoint every this many updates (0 = only at the end).
    pub checkpoint_every: u64,
    /// Episodes of the deterministic evaluation of the final and best policies.
    pub eval_episodes: usize,
    /// Base seed (envs, actions, network init).
    pub seed: u64,
    /// Record all traffic of the run to `D/log.mcap` (for replay and re-scoring).
    pub record: bool,
    /// Reward composition (trgail, gail; ppo reads `w_task`), the learner's
    /// [`RewardSettings`].
    pub imitation: RewardSettings,
    /// Discriminator (trgail, gail): the discriminator service's [`DiscSettings`].
    pub disc: DiscSettings,
    /// Behaviour cloning (bc, bc+ppo).
    pub bc: BcConfig,
    /// PPO hyperparameters.
    pub ppo: PpoConfig,
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            task: "pusher".into(),
            task_defaults: true,
            model: None,
            algo: Algo::Trgail,
            reward: RewardKind::Task,
            demos: None,
            demo_set: DemoSet::Sampled,
            trajectories: 1,
            demo_starts: 0.0,
            steps: 1_000_000,
            actors: 2,
            envs_per_actor: 8,
            threads_per_actor: 1,
            fragment_steps: 256,
            steps_per_update: 0,
            max_policy_lag: 1,
            noise_correlation: 0.0,
            checkpoint_every: 10,
            eval_episodes: 100,
            seed: 0,
            record: true,
            imitation: RewardSettings::default(),
            disc: DiscSettings::default(),
            bc: BcConfig::default(),
            ppo: PpoConfig::default(),
        }
    }
}

impl TrainConfig {
    /// The compiled model of `task` (`model`'s MJCF file, else the embedded one): load it once
    /// per process and hand it to every role that needs it.
    pub fn task_model(&self) -> anyhow::Result<std::sync::Arc<trgail_actor::TaskModel>> {
        load_task_model(self.task.parse()?, self.model.as_deref())
    }

    /// Reads a TOML file; unknown keys are errors.
    pub fn from_file(path: &Path) -> anyhow::Result<TrainConfig> {
        let text = std::fs::read_to_string(path).with_context(|| format!("cannot read config {}", path.display()))?;
        TrainConfig::from_toml(&text, &path.display().to_string())
    }

    /// Parses TOML text (`origin` names it in errors); unknown keys are errors.
    pub fn from_toml(text: &str, origin: &str) -> anyhow::Result<TrainConfig> {
        toml::from_str(text).map_err(|e| {
            // toml's Display spans several lines; keep the error on one. A span may end
            // inside a multi-byte character: count lines on the bytes.
            let line = e.span().map(|s| text.as_bytes()[..s.start.min(text.len())].split(|&b| b == b'\n').count().max(1));
            let at = line.map(|l| format!(" line {l}:")).unwrap_or_default();
            anyhow::anyhow!("invalid config {origin}:{at} {}", e.message().trim())
        })
    }

    /// The TOML text of this config.
    pub fn to_toml(&self) -> anyhow::Result<String> {
        toml::to_string_pretty(self).context("serialize config")
    }

    /// Samples per update, with the 0 default resolved.
    pub fn samples_per_update(&self) -> usize {
        if self.steps_per_update > 0 {
            self.steps_per_update
        } else {
            self.actors * self.envs_per_actor * self.fragment_steps
        }
    }

    /// The actors' backpressure: each update takes `per_version` fragments
    /// from every actor, and an actor may run `per_version × (max_policy_lag
    /// + 1)` fragments ahead; more would arrive too old and be dropped.
    pub fn credits(&self) -> trgail_actor::Credits {
        let per_round = (self.actors * self.envs_per_actor * self.fragment_steps).max(1);
        let k = (self.samples_per_update().div_ceil(per_round) as u64).max(1);
        trgail_actor::Credits { per_version: k, lead: k * (self.max_policy_lag + 1) }
    }

    /// Checks ranges that the types do not.
    pub fn validate(&self) -> anyhow::Result<()> {
        let task: trgail_actor::Task = self.task.parse()?;
        let _ = task;
        let positive = [
            ("actors", self.actors),
            ("envs_per_actor", self.envs_per_actor),
            ("threads_per_actor", self.threads_per_actor),
            ("fragment_steps", self.fragment_steps),
        ];
        for (name, v) in positive {
            if v == 0 {
                anyhow::bail!("{name} must be at least 1");
            }
        }
        if self.actors > 64 || self.envs_per_actor > 4096 || self.fragment_steps > 4096 {
            anyhow::bail!("actors ≤ 64, envs_per_actor ≤ 4096 and fragment_steps ≤ 4096");
        }
        if self.steps == 0 {
            anyhow::bail!("steps must be at least 1");
        }
        if self.algo.uses_demos() && self.trajectories == 0 {
            anyhow::bail!("trajectories must be at least 1 for {}", self.algo);
        }
        if !(0.0..1.0).contains(&self.noise_correlation) {
            anyhow::bail!(
                "noise_correlation must be in [0, 1) (0 = white noise; 0.9 keeps ε for about 10 steps), got {}",
                self.noise_correlation
            );
        }
        if !(0.0..=1.0).contains(&self.demo_starts) {
            anyhow::bail!("demo_starts must be a fraction in 0..=1, got {}", self.demo_starts);
        }
        if self.demo_starts > 0.0 && !self.algo.uses_demos() {
            anyhow::bail!("demo_starts needs demonstrations: {} uses none (set it to 0)", self.algo);
        }
        if self.disc.success_share > 0.0 && self.weights().0 == 0.0 {
            anyhow::bail!(
                "disc.success_share needs a task reward to tell which episodes succeeded: {} has none (set it to 0)",
                self.algo
            );
        }
        self.imitation.validate()?;
        self.disc.validate()?;
        self.ppo.validate()?;
        Ok(())
    }

    /// `(w_task, w_il)` as the algorithm applies them: gail drops the task reward, ppo and
    /// bc+ppo drop the imitation reward, bc uses neither.
    pub fn weights(&self) -> (f64, f64) {
        let im = &self.imitation;
        match self.algo {
            Algo::Trgail | Algo::TrgailBc => (im.w_task, im.w_il),
            Algo::Gail => (0.0, im.w_il),
            Algo::Ppo | Algo::BcPpo => (im.w_task, 0.0),
            Algo::Bc => (0.0, 0.0),
        }
    }

    /// The learner's reward for this run's algorithm: `reward` as `r_task`, the
    /// [`Self::weights`] and the `[imitation]` section's ψ, clip and schedule.
    pub fn reward_config(&self) -> RewardConfig {
        let (w_task, w_il) = self.weights();
        RewardConfig::new(self.reward, &self.imitation, w_task, w_il)
    }
}

/// Loads `task`'s model (the embedded one, or the MJCF file `model`), with the path in the
/// error: the one loader behind [`TrainConfig::task_model`] and the commands' `--task`/`--model`.
pub fn load_task_model(
    task: trgail_actor::Task,
    model: Option<&Path>,
) -> anyhow::Result<std::sync::Arc<trgail_actor::TaskModel>> {
    let what = match model {
        Some(p) => format!("cannot use {} as the {task} model", p.display()),
        None => format!("cannot load the embedded {task} model"),
    };
    trgail_actor::TaskModel::load(task, model).context(what)
}
