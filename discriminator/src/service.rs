//! [`DiscService`]: the discriminator loop. Feeds agent fragments and expert batches into a
//! [`Discriminator`], takes one training step per `samples_per_step` new agent transitions
//! (the run's `disc.steps_per_update` steps per PPO update) once expert data exists, at a
//! learning rate that may follow the policy's annealing, publishes snapshots and reports [`DiscMetrics`] on a schedule,
//! checkpoints.
//!
//! Transport-agnostic: all I/O goes through [`DiscIo`].
//!
//! ```text
//! Agent(fragment) ── dims check ─► add_agent ─► credit += transitions (capped)
//! Expert(batch)   ── task, dims, (sender, seq) dedup ─► add_expert
//! Rejected{..}    ── counted per source, logged once per source
//!
//! while expert data exists and credit >= samples_per_step:
//!     train_step; credit −= samples_per_step
//!     every publish_every steps: publish snapshot, report metrics
//!                                (every checkpoint_every publishes: checkpoint)
//! at the end: final snapshot (if newer than the last), metrics, checkpoint <dir>/latest
//! ```
//!
//! Input is drained between training steps (without waiting), so a stop request or new
//! fragments are seen after at most one step.

use std::collections::{BTreeMap, HashSet};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use serde::Serialize;
use crate::successes::SuccessEpisodes;
use trgail_proto::{DiscMetrics, DiscriminatorSnapshot, ExpertBatch, Header, RejectLog, RolloutFragment, SendError};

use crate::error::DiscError;
use crate::settings::DiscSettings;
use crate::trainer::{Discriminator, Metrics};

/// Training-step credit is capped at this many fragments' worth, so agent data that arrives
/// before any expert data (or a burst) cannot queue an unbounded backlog of steps.
pub const MAX_BACKLOG_FRAGMENTS: usize = 4;

/// Longest single wait for input.
const POLL: Duration = Duration::from_millis(50);

/// What arrives at the discriminator.
// An item moves once per arrival; boxing the large variants would add an allocation for nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
pub enum DiscIncoming {
    /// A decoded, validated rollout fragment (the agent stream).
    Agent(RolloutFragment),
    /// A decoded, validated expert batch (the expert stream).
    Expert(ExpertBatch),
    /// Bytes refused before reaching the discriminator (decode/validation).
    Rejected {
        /// Who sent them (key expression or sender name).
        source: String,
        /// Why.
        reason: String,
    },
}

/// The discriminator's transport.
pub trait DiscIo {
    /// The next incoming item, waiting at most `timeout` (`Duration::ZERO`: do not wait).
    fn recv(&mut self, timeout: Duration) -> Option<DiscIncoming>;
    /// A header for an outgoing message.
    fn header(&mut self) -> Header;
    /// Publishes a discriminator snapshot (also to late joiners).
    fn publish(&mut self, snap: DiscriminatorSnapshot) -> Result<(), SendError>;
    /// Receives every metrics report.
    fn report(&mut self, m: &DiscMetrics);
}

/// Settings of the loop: the schedule from the run's [`DiscSettings`] and the wiring
/// (checkpoint directory, timeouts) from the role that runs it.
#[derive(Debug, Clone)]
pub struct DiscServiceConfig {
    /// Task name; expert batches of another task are rejected (counted, logged once per
    /// source).
    pub task: String,
    /// One training step per this many new agent transitions (0 is taken as 1).
    pub samples_per_step: usize,
    /// Publish a snapshot and report metrics every this many training steps (0 is taken as 1).
    pub publish_every: u64,
    /// Checkpoint every this many publishes (0 = only at the end).
    pub checkpoint_every: u64,
    /// Checkpoints go to `<dir>/latest`; `None` = no checkpoints.
    pub checkpoint_dir: Option<PathBuf>,
    /// Stop when no input has arrived (and no step was taken) for this long.
    pub idle_timeout: Duration,
    /// Stop after this many training steps of this run (for tests; `None` = no limit).
    pub max_steps: Option<u64>,
    /// The learning rate: constant, or annealed with the policy's progress.
    pub lr: LrSchedule,
}

/// The discriminator's learning rate over a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LrSchedule {
    /// The same rate throughout.
    Constant(f64),
    /// `lr · (1 − progress)`, with progress `(v + 1) · samples_per_update / total_steps`
    /// (capped at 1) for the newest policy version `v` seen in the agent data: the rate the
    /// learner uses for the update that data goes into.
    Linear {
        /// The rate at the start.
        lr: f64,
        /// Agent samples per PPO update.
        samples_per_update: u64,
        /// The run's env-step budget.
        total_steps: u64,
    },
}

impl LrSchedule {
    /// The rate while the newest agent data is from policy version `version`.
    pub fn at(&self, version: u64) -> f64 {
        match *self {
            LrSchedule::Constant(lr) => lr,
            LrSchedule::Linear { lr, samples_per_update, total_steps } => {
                let done = (version + 1).saturating_mul(samples_per_update) as f64;
                lr * (1.0 - (done / total_steps.max(1) as f64).min(1.0))
            }
        }
    }
}

/// How a run paces the discriminator: the learner's update size and the run's budget.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunPace {
    /// Agent samples per PPO update.
    pub samples_per_update: usize,
    /// The run's env-step budget.
    pub total_steps: u64,
}

impl DiscServiceConfig {
    /// The loop for `task` on the schedule of `settings` (`steps_per_update` training steps
    /// per PPO update of `pace.samples_per_update` samples, `publish_every`, `lr` and
    /// `anneal_lr` over `pace.total_steps`), with no checkpoints and no step limit, stopping
    /// after `idle_timeout` without input.
    pub fn new(task: impl Into<String>, settings: &DiscSettings, pace: RunPace, idle_timeout: Duration) -> Self {
        let lr = if settings.anneal_lr {
            LrSchedule::Linear {
                lr: settings.lr,
                samples_per_update: pace.samples_per_update as u64,
                total_steps: pace.total_steps,
            }
        } else {
            LrSchedule::Constant(settings.lr)
        };
        Self {
            task: task.into(),
            samples_per_step: (pace.samples_per_update / settings.steps_per_update.max(1)).max(1),
            publish_every: settings.publish_every,
            checkpoint_every: 0,
            checkpoint_dir: None,
            idle_timeout,
            max_steps: None,
            lr,
        }
    }
}

/// How the loop ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DiscSummary {
    /// Final discriminator version (including steps before a resume).
    pub version: u64,
    /// Training steps taken by this run.
    pub train_steps: u64,
    /// Snapshots published by this run (the final one included).
    pub publishes: u64,
    /// Expert rows held at the end.
    pub expert_rows: u64,
    /// Agent transitions accepted by this run.
    pub agent_samples_seen: u64,
    /// Expert batches ignored because the same (sender, seq) had been added already.
    pub duplicate_expert_batches: u64,
    /// Agent episodes that achieved the task and joined the expert side (`success_share`;
    /// 0 while it is off).
    pub success_episodes: u64,
    /// Rejected inputs per source.
    pub rejected: BTreeMap<String, u64>,
    /// Wall time of the loop, seconds.
    pub wall_s: f64,
    /// Whether the loop stopped for lack of input.
    pub idle_stop: bool,
    /// Seconds in training steps (sampling, forward, backward, optimizer).
    pub train_s: f64,
    /// Seconds publishing snapshots (serializing the weights and sending them).
    pub publish_s: f64,
}

/// Sums of per-step [`Metrics`] since the last report.
#[derive(Debug, Default)]
struct Window {
    steps: u64,
    sums: [f64; 5],
}

impl Window {
    fn add(&mut self, m: &Metrics) {
        let values = [m.loss, m.acc_expert, m.acc_agent, m.d_expert, m.d_agent];
        for (s, v) in self.sums.iter_mut().zip(values) {
            *s += f64::from(v);
        }
        self.steps += 1;
    }

    /// The means, and an empty window.
    fn take(&mut self) -> [f64; 5] {
        let n = self.steps.max(1) as f64;
        let means = self.sums.map(|s| s / n);
        *self = Self::default();
        means
    }
}

/// The discriminator loop around one [`Discriminator`].
pub struct DiscService {
    disc: Discriminator,
    cfg: DiscServiceConfig,
    /// The discriminator came from a checkpoint: its normalizer already holds the expert obs,
    /// so re-sent demonstrations are added without merging them again.
    resumed: bool,
    reject_log: RejectLog,
    expert_seen: HashSet<(String, u64)>,
    duplicates: u64,
    /// New agent transitions not yet paid for by a training step.
    credit: usize,
    agent_samples_seen: u64,
    train_steps: u64,
    publishes: u64,
    last_published: Option<u64>,
    window: Window,
    warned_no_expert: bool,
    /// Newest policy version seen in the agent data (drives the learning-rate schedule).
    policy_version: u64,
    train_s: f64,
    publish_s: f64,
    /// The agent's successful episodes, assembled from its fragments while `success_share`
    /// is on.
    successes: Option<SuccessEpisodes>,
}

impl DiscService {
    /// A loop over `disc` (new, or restored with [`Discriminator::load_checkpoint`]: one with
    /// `version() > 0` counts as resumed, see [`Self::run`]).
    pub fn new(disc: Discriminator, cfg: DiscServiceConfig) -> DiscService {
        let successes = (disc.config().settings.success_share > 0.0).then(SuccessEpisodes::default);
        DiscService {
            successes,
            resumed: disc.version() > 0,
            disc,
            cfg,
            reject_log: RejectLog::new("input"),
            expert_seen: HashSet::new(),
            duplicates: 0,
            credit: 0,
            agent_samples_seen: 0,
            train_steps: 0,
            publishes: 0,
            last_published: None,
            window: Window::default(),
            warned_no_expert: false,
            policy_version: 0,
            train_s: 0.0,
            publish_s: 0.0,
        }
    }

    /// The discriminator (for tests and final evaluation).
    pub fn discriminator(&self) -> &Discriminator {
        &self.disc
    }

    /// Runs until `stop` is set, `max_steps` are taken, or no input arrives for
    /// `idle_timeout`; then publishes a final snapshot (when newer than the last one),
    /// reports the remaining metrics and checkpoints.
    ///
    /// A resumed discriminator publishes its restored snapshot at once, and adds expert
    /// batches with [`Discriminator::add_expert_without_norm`] (the expert stream re-sends
    /// the demonstrations its normalizer already holds). Rejected inputs are counted per
    /// source and never stop the loop; a failed training step, publish or checkpoint does.
    pub fn run(
        &mut self,
        io: &mut dyn DiscIo,
        stop: &AtomicBool,
    ) -> Result<DiscSummary, DiscError> {
        let start = Instant::now();
        if self.resumed {
            self.publish(io)?;
        }
        let mut last_activity = Instant::now();
        let mut idle_stop = false;
        while !stop.load(Ordering::Relaxed) && !self.step_limit_reached() {
            if self.can_train() {
                self.train(io, start)?;
                last_activity = Instant::now();
                if let Some(item) = io.recv(Duration::ZERO) {
                    self.handle(item);
                }
                continue;
            }
            match io.recv(POLL.min(self.cfg.idle_timeout)) {
                Some(item) => {
                    self.handle(item);
                    last_activity = Instant::now();
                }
                None if last_activity.elapsed() >= self.cfg.idle_timeout => {
                    tracing::warn!(
                        "no input for {:?}: stopping the discriminator",
                        self.cfg.idle_timeout
                    );
                    idle_stop = true;
                    break;
                }
                None => {}
            }
        }
        if self.disc.version() > 0 && self.last_published != Some(self.disc.version()) {
            self.publish(io)?;
            if self.window.steps > 0 {
                io.report(&self.metrics(start));
            }
        }
        self.checkpoint()?;
        self.reject_log.flush();
        Ok(DiscSummary {
            version: self.disc.version(),
            train_steps: self.train_steps,
            publishes: self.publishes,
            expert_rows: self.disc.expert_len() as u64,
            agent_samples_seen: self.agent_samples_seen,
            duplicate_expert_batches: self.duplicates,
            success_episodes: self.successes.as_ref().map_or(0, |s| s.achieved),
            rejected: self.reject_log.counts().clone(),
            wall_s: start.elapsed().as_secs_f64(),
            idle_stop,
            train_s: self.train_s,
            publish_s: self.publish_s,
        })
    }

    fn step_limit_reached(&self) -> bool {
        self.cfg.max_steps.is_some_and(|m| self.train_steps >= m)
    }

    fn samples_per_step(&self) -> usize {
        self.cfg.samples_per_step.max(1)
    }

    /// Enough new agent data for a step, and data of both kinds. The very first step needs
    /// only some agent data: the learner waits for a first snapshot, and actors held back by
    /// backpressure may not produce a whole step's worth before it.
    fn can_train(&self) -> bool {
        let first = self.train_steps == 0 && self.credit > 0;
        (first || self.credit >= self.samples_per_step())
            && self.disc.expert_len() > 0
            && self.disc.agent_len() > 0
    }

    fn handle(&mut self, item: DiscIncoming) {
        match item {
            DiscIncoming::Agent(f) => self.on_fragment(&f),
            DiscIncoming::Expert(b) => self.on_expert(&b),
            DiscIncoming::Rejected { source, reason } => self.reject_log.reject(&source, &reason),
        }
    }

    /// Checks `obs_dim`/`act_dim` and the array lengths against the discriminator.
    fn check_dims(
        &self,
        obs_dim: u32,
        act_dim: u32,
        rows: usize,
        obs: usize,
        act: usize,
    ) -> Result<(), String> {
        let (od, ad) = (self.disc.net().obs_dim(), self.disc.net().act_dim());
        if obs_dim as usize != od || act_dim as usize != ad {
            return Err(format!(
                "dims obs {obs_dim} act {act_dim} do not match the discriminator's obs {od} act {ad}"
            ));
        }
        if obs != rows * od || act != rows * ad {
            return Err(format!("{rows} rows but {obs} obs and {act} action values"));
        }
        Ok(())
    }

    fn on_fragment(&mut self, f: &RolloutFragment) {
        let n = f.transitions();
        let checked = self
            .check_dims(f.obs_dim, f.act_dim, n, f.obs.len(), f.action.len())
            .and_then(|()| {
                self.disc
                    .add_agent(&f.obs, &f.action)
                    .map_err(|e| e.to_string())
            });
        if let Err(reason) = checked {
            self.reject_log.reject(&f.header.sender, &format!("rollout fragment: {reason}"));
            return;
        }
        self.disc.observe_agent_log_prob(&f.logp);
        self.add_successes(f);
        self.agent_samples_seen += n as u64;
        self.policy_version = self.policy_version.max(f.policy_version);
        let cap = MAX_BACKLOG_FRAGMENTS * n.max(self.samples_per_step());
        self.credit = (self.credit + n).min(cap);
        if self.disc.expert_len() == 0 && !self.warned_no_expert {
            self.warned_no_expert = true;
            tracing::info!("agent data but no expert data yet: waiting for the expert stream");
        }
    }

    /// Moves the episodes of `f` that achieved the task into D's success set (while
    /// `success_share` is on).
    fn add_successes(&mut self, f: &RolloutFragment) {
        let Some(assembler) = self.successes.as_mut() else { return };
        let first = assembler.achieved == 0;
        for ep in assembler.feed(f) {
            if let Err(e) = self.disc.add_success(&ep.obs, &ep.act) {
                self.reject_log.reject(&f.header.sender, &format!("successful episode: {e}"));
            }
        }
        if first && assembler.achieved > 0 {
            tracing::info!(
                finished = assembler.finished,
                "the agent achieved the task: its successful episodes now join the expert side"
            );
        }
    }

    fn on_expert(&mut self, b: &ExpertBatch) {
        let sender = &b.header.sender;
        if b.task != self.cfg.task {
            let reason = format!(
                "expert batch of task {:?}, this discriminator trains {:?}",
                b.task, self.cfg.task
            );
            self.reject_log.reject(sender, &reason);
            return;
        }
        let id = (sender.clone(), b.header.seq);
        if self.expert_seen.contains(&id) {
            self.duplicates += 1;
            tracing::debug!(%sender, seq = b.header.seq, "duplicate expert batch ignored");
            return;
        }
        let n = b.steps as usize;
        let checked = self
            .check_dims(b.obs_dim, b.act_dim, n, b.obs.len(), b.action.len())
            .and_then(|()| {
                let added = if self.resumed {
                    self.disc.add_expert_without_norm(&b.obs, &b.action)
                } else {
                    self.disc.add_expert(&b.obs, &b.action)
                };
                added.map_err(|e| e.to_string())
            });
        match checked {
            Ok(()) => {
                self.expert_seen.insert(id);
            }
            Err(reason) => self.reject_log.reject(sender, &format!("expert batch: {reason}")),
        }
    }

    /// One training step, and the publish / report / checkpoint it may be due for.
    fn train(&mut self, io: &mut dyn DiscIo, start: Instant) -> Result<(), DiscError> {
        let t = Instant::now();
        let m = self.disc.train_step_at(self.lr())?;
        self.train_s += t.elapsed().as_secs_f64();
        self.credit = self.credit.saturating_sub(self.samples_per_step());
        self.train_steps += 1;
        self.window.add(&m);
        // The first step is published at once: a learner waiting for its first snapshot
        // must not wait for a whole publish period of agent data.
        if self.train_steps == 1
            || self
                .train_steps
                .is_multiple_of(self.cfg.publish_every.max(1))
        {
            self.publish(io)?;
            io.report(&self.metrics(start));
            if self.cfg.checkpoint_every > 0
                && self.publishes.is_multiple_of(self.cfg.checkpoint_every)
            {
                self.checkpoint()?;
            }
        }
        Ok(())
    }

    /// The learning rate of the next step.
    fn lr(&self) -> f64 {
        self.cfg.lr.at(self.policy_version)
    }

    fn publish(&mut self, io: &mut dyn DiscIo) -> Result<(), DiscError> {
        let t = Instant::now();
        let snap = self.disc.snapshot(io.header())?;
        io.publish(snap)?;
        self.publish_s += t.elapsed().as_secs_f64();
        self.publishes += 1;
        self.last_published = Some(self.disc.version());
        Ok(())
    }

    /// The report of the steps since the last one (emptying the window).
    fn metrics(&mut self, start: Instant) -> DiscMetrics {
        let [loss, acc_expert, acc_agent, d_expert, d_agent] = self.window.take();
        let wall_s = start.elapsed().as_secs_f64();
        DiscMetrics {
            version: self.disc.version(),
            train_steps: self.train_steps,
            loss,
            acc_expert,
            acc_agent,
            d_expert,
            d_agent,
            expert_rows: self.disc.expert_len() as u64,
            agent_rows: self.disc.agent_len() as u64,
            success_rows: self.disc.success_len() as u64,
            success_coverage: self.disc.success_coverage(),
            agent_samples_seen: self.agent_samples_seen,
            rejected: self.reject_log.total(),
            wall_s,
            steps_per_s: self.train_steps as f64 / wall_s.max(1e-9),
            lr: self.lr(),
        }
    }

    fn checkpoint(&self) -> Result<(), DiscError> {
        match &self.cfg.checkpoint_dir {
            Some(dir) => self.disc.save_checkpoint(&dir.join("latest")),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::DiscConfig;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use std::collections::VecDeque;
    use trgail_proto::FragmentDims;

    const OBS: u32 = 3;
    const ACT: u32 = 2;

    /// An in-memory transport: a queue of incoming items; published snapshots and reports are
    /// collected.
    #[derive(Default)]
    struct MemIo {
        queue: VecDeque<DiscIncoming>,
        published: Vec<DiscriminatorSnapshot>,
        reports: Vec<DiscMetrics>,
        seq: u64,
    }

    impl DiscIo for MemIo {
        fn recv(&mut self, timeout: Duration) -> Option<DiscIncoming> {
            let item = self.queue.pop_front();
            if item.is_none() {
                std::thread::sleep(timeout.min(Duration::from_millis(1)));
            }
            item
        }

        fn header(&mut self) -> Header {
            self.seq += 1;
            Header::new("run", "disc", self.seq)
        }

        fn publish(&mut self, snap: DiscriminatorSnapshot) -> Result<(), SendError> {
            self.published.push(snap);
            Ok(())
        }

        fn report(&mut self, m: &DiscMetrics) {
            self.reports.push(m.clone());
        }
    }

    fn disc() -> Discriminator {
        disc_sharing(0.0)
    }

    /// [`disc`] with `success_share` set.
    fn disc_sharing(success_share: f64) -> Discriminator {
        Discriminator::new(DiscConfig {
            obs_dim: OBS as usize,
            act_low: vec![-1.0; ACT as usize],
            act_high: vec![1.0; ACT as usize],
            seed: 1,
            settings: DiscSettings { batch: 16, hidden: vec![8], success_share, ..DiscSettings::default() },
        })
        .unwrap()
    }

    fn config() -> DiscServiceConfig {
        DiscServiceConfig {
            samples_per_step: 16,
            publish_every: 2,
            checkpoint_every: 10,
            ..DiscServiceConfig::new(
                "pusher",
                &DiscSettings::default(),
                RunPace { samples_per_update: 128, total_steps: 1 << 20 },
                Duration::from_millis(20),
            )
        }
    }

    /// A fragment of 4 envs × 8 steps (32 transitions: 2 steps' worth at 16 per step).
    fn fragment(rng: &mut ChaCha8Rng) -> DiscIncoming {
        let dims = FragmentDims {
            n_envs: 4,
            steps: 8,
            obs_dim: OBS,
            act_dim: ACT,
        };
        DiscIncoming::Agent(RolloutFragment::random(rng, dims))
    }

    fn expert(task: &str, sender: &str, seq: u64, steps: u32, rng: &mut ChaCha8Rng) -> ExpertBatch {
        let n = steps as usize;
        ExpertBatch {
            header: Header::new("run", sender, seq),
            task: task.into(),
            obs_dim: OBS,
            act_dim: ACT,
            steps,
            obs: (0..n * OBS as usize)
                .map(|_| rng.random_range(-1.0..1.0))
                .collect(),
            action: (0..n * ACT as usize)
                .map(|_| rng.random_range(-1.0..1.0))
                .collect(),
            task_reward: vec![0.0; n],
            dense_reward: vec![0.0; n],
            episode_starts: vec![0],
            episode_scores: vec![0],
            expert_score: 0.0,
        }
    }

    fn run(service: &mut DiscService, io: &mut MemIo) -> DiscSummary {
        service.run(io, &AtomicBool::new(false)).unwrap()
    }

    #[test]
    fn publishes_and_reports_at_the_cadence_then_a_final_snapshot() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let mut io = MemIo::default();
        io.queue.push_back(DiscIncoming::Expert(expert(
            "pusher", "expert", 0, 40, &mut rng,
        )));
        for _ in 0..3 {
            io.queue.push_back(fragment(&mut rng));
        }
        let dir = std::env::temp_dir().join(format!("trgail-disc-svc-{}", std::process::id()));
        let mut s = DiscService::new(
            disc(),
            DiscServiceConfig {
                max_steps: Some(5),
                checkpoint_dir: Some(dir.clone()),
                ..config()
            },
        );
        let summary = run(&mut s, &mut io);
        assert_eq!(summary.train_steps, 5);
        assert!(!summary.idle_stop);
        // The first step, every 2 steps, then the final one at 5.
        let versions: Vec<u64> = io.published.iter().map(|p| p.version).collect();
        assert_eq!(versions, [1, 2, 4, 5]);
        assert_eq!(summary.publishes, 4);
        let reported: Vec<u64> = io.reports.iter().map(|m| m.train_steps).collect();
        assert_eq!(reported, [1, 2, 4, 5]);
        let last = io.reports.last().unwrap();
        assert_eq!((last.expert_rows, last.agent_samples_seen), (40, 96));
        assert!(last.loss.is_finite() && (0.0..=1.0).contains(&last.d_expert));
        // The final checkpoint holds the final version.
        let back = Discriminator::load_checkpoint(&dir.join("latest")).unwrap();
        assert_eq!(back.version(), 5);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn the_agents_successful_episodes_join_the_expert_side_only_when_asked() {
        let rows = |share: f64| {
            let mut rng = ChaCha8Rng::seed_from_u64(4);
            let mut io = MemIo::default();
            io.queue.push_back(DiscIncoming::Expert(expert("pusher", "expert", 0, 40, &mut rng)));
            for _ in 0..3 {
                io.queue.push_back(fragment(&mut rng));
            }
            let mut s = DiscService::new(disc_sharing(share), DiscServiceConfig { max_steps: Some(5), ..config() });
            let summary = run(&mut s, &mut io);
            let report = io.reports.last().unwrap();
            // Coverage is off (`success_cells` 0): every success counts, reported as 1.
            assert_eq!(report.success_coverage, 1.0);
            (summary.success_episodes, report.success_rows, s.disc.success_len())
        };
        assert_eq!(rows(0.0), (0, 0, 0));
        // Random fragments end an episode at a tenth of their steps and carry a task reward
        // at 0.3 of them, so most episodes they close count as successes.
        let (episodes, reported, held) = rows(0.5);
        assert!(episodes > 0, "{episodes}");
        assert!(held > 0 && reported > 0 && reported as usize <= held, "{reported} of {held}");
    }

    #[test]
    fn waits_for_expert_data_and_caps_the_backlog() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut io = MemIo::default();
        for _ in 0..10 {
            io.queue.push_back(fragment(&mut rng));
        }
        let mut s = DiscService::new(disc(), config());
        let summary = run(&mut s, &mut io);
        assert!(summary.idle_stop);
        assert_eq!((summary.train_steps, summary.version), (0, 0));
        assert!(io.published.is_empty() && io.reports.is_empty());
        assert_eq!(summary.agent_samples_seen, 320);

        // Expert data arrives: the capped credit (4 fragments × 32 = 128 samples, 8 steps) is
        // trained off, not the 20 steps of all 320 samples.
        io.queue.push_back(DiscIncoming::Expert(expert(
            "pusher", "expert", 0, 40, &mut rng,
        )));
        let summary = run(&mut s, &mut io);
        assert_eq!(summary.train_steps, 8);
        assert_eq!(s.discriminator().version(), 8);
    }

    #[test]
    fn wrong_task_bad_dims_and_rejected_bytes_are_counted_and_never_lose_data() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let mut io = MemIo::default();
        io.queue.push_back(DiscIncoming::Expert(expert(
            "pusher", "good", 0, 30, &mut rng,
        )));
        for seq in 0..2 {
            io.queue.push_back(DiscIncoming::Expert(expert(
                "striker", "other", seq, 30, &mut rng,
            )));
        }
        let mut wide = expert("pusher", "wide", 0, 30, &mut rng);
        wide.obs_dim = OBS + 1;
        wide.obs = vec![0.0; 30 * (OBS as usize + 1)];
        io.queue.push_back(DiscIncoming::Expert(wide));
        let bad_dims = FragmentDims {
            n_envs: 2,
            steps: 4,
            obs_dim: OBS + 2,
            act_dim: ACT,
        };
        let mut bad = RolloutFragment::random(&mut rng, bad_dims);
        bad.header.sender = "actor-bad".into();
        io.queue.push_back(DiscIncoming::Agent(bad));
        let mut nan = match fragment(&mut rng) {
            DiscIncoming::Agent(f) => f,
            _ => unreachable!("fragment() builds agent items"),
        };
        nan.header.sender = "actor-nan".into();
        nan.obs[5] = f32::NAN;
        io.queue.push_back(DiscIncoming::Agent(nan));
        io.queue.push_back(DiscIncoming::Rejected {
            source: "trgail/run/rollout/x".into(),
            reason: "bad magic".into(),
        });
        io.queue.push_back(fragment(&mut rng));

        let mut s = DiscService::new(disc(), config());
        let summary = run(&mut s, &mut io);
        let want: BTreeMap<String, u64> = [
            ("other", 2),
            ("wide", 1),
            ("actor-bad", 1),
            ("actor-nan", 1),
            ("trgail/run/rollout/x", 1),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect();
        assert_eq!(summary.rejected, want);
        // Only the good data went in, and it trained: 32 samples → 2 steps.
        assert_eq!(summary.expert_rows, 30);
        assert_eq!(summary.agent_samples_seen, 32);
        assert_eq!(s.discriminator().agent_len(), 32);
        assert_eq!(summary.train_steps, 2);
        assert_eq!(io.reports.last().unwrap().rejected, 6);
    }

    #[test]
    fn a_duplicate_expert_batch_is_added_once() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut io = MemIo::default();
        let b = expert("pusher", "expert", 7, 25, &mut rng);
        io.queue.push_back(DiscIncoming::Expert(b.clone()));
        io.queue.push_back(DiscIncoming::Expert(b.clone()));
        // The same sender with another seq is new data.
        let mut next = b;
        next.header.seq = 8;
        io.queue.push_back(DiscIncoming::Expert(next));
        let mut s = DiscService::new(disc(), config());
        let summary = run(&mut s, &mut io);
        assert_eq!(summary.expert_rows, 50);
        assert_eq!(summary.duplicate_expert_batches, 1);
        assert!(summary.rejected.is_empty());
        // No agent data: nothing trained, nothing published.
        assert_eq!(summary.train_steps, 0);
        assert!(io.published.is_empty());
    }

    #[test]
    fn a_resumed_discriminator_publishes_at_once_and_keeps_its_normalizer() {
        let mut rng = ChaCha8Rng::seed_from_u64(6);
        let demos = expert("pusher", "expert", 0, 40, &mut rng);
        let mut io = MemIo::default();
        io.queue.push_back(DiscIncoming::Expert(demos.clone()));
        io.queue.push_back(fragment(&mut rng));
        let mut s = DiscService::new(
            disc(),
            DiscServiceConfig {
                max_steps: Some(2),
                ..config()
            },
        );
        run(&mut s, &mut io);
        let dir = std::env::temp_dir().join(format!("trgail-disc-resume-{}", std::process::id()));
        s.discriminator().save_checkpoint(&dir).unwrap();
        let norm = s.discriminator().obs_norm().state().clone();

        let mut io = MemIo::default();
        io.queue.push_back(DiscIncoming::Expert(demos));
        let mut resumed = DiscService::new(Discriminator::load_checkpoint(&dir).unwrap(), config());
        let summary = run(&mut resumed, &mut io);
        assert_eq!(io.published.len(), 1);
        assert_eq!(io.published[0].version, 2);
        assert_eq!(summary.expert_rows, 40);
        assert_eq!(resumed.discriminator().obs_norm().state(), &norm);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn steps_per_update_and_the_learning_rate_follow_the_policy() {
        let pace = RunPace { samples_per_update: 4096, total_steps: 40_960 };
        let settings = DiscSettings { steps_per_update: 8, ..DiscSettings::default() };
        let cfg = DiscServiceConfig::new("pusher", &settings, pace, Duration::from_secs(1));
        assert_eq!(cfg.samples_per_step, 512);
        assert_eq!(cfg.lr, LrSchedule::Constant(settings.lr));
        // More steps than samples: one step per sample, never 0.
        let many = DiscSettings { steps_per_update: 10_000, ..DiscSettings::default() };
        assert_eq!(DiscServiceConfig::new("pusher", &many, pace, Duration::ZERO).samples_per_step, 1);
        // Annealed: the learner's rate for the update the data goes into (10 updates in all).
        let annealed = DiscSettings { anneal_lr: true, lr: 1e-3, ..DiscSettings::default() };
        let lr = DiscServiceConfig::new("pusher", &annealed, pace, Duration::ZERO).lr;
        for (version, want) in [(0, 9e-4), (4, 5e-4), (8, 1e-4), (9, 0.0), (50, 0.0)] {
            assert!((lr.at(version) - want).abs() < 1e-12, "v{version}: {}", lr.at(version));
        }
    }

    #[test]
    fn reports_carry_the_annealed_rate_of_the_newest_policy_version() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut io = MemIo::default();
        io.queue.push_back(DiscIncoming::Expert(expert("pusher", "expert", 0, 40, &mut rng)));
        for version in [0, 5] {
            let DiscIncoming::Agent(mut f) = fragment(&mut rng) else { unreachable!() };
            f.policy_version = version;
            io.queue.push_back(DiscIncoming::Agent(f));
        }
        let schedule = LrSchedule::Linear { lr: 1e-3, samples_per_update: 32, total_steps: 320 };
        let mut s = DiscService::new(disc(), DiscServiceConfig { lr: schedule, publish_every: 1, ..config() });
        run(&mut s, &mut io);
        let rates: Vec<f64> = io.reports.iter().map(|m| m.lr).collect();
        assert!((rates[0] - 9e-4).abs() < 1e-12, "{rates:?}");
        assert!((rates.last().copied().unwrap() - 4e-4).abs() < 1e-12, "{rates:?}");
    }

    #[test]
    fn stop_ends_the_loop_with_a_final_snapshot() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut io = MemIo::default();
        io.queue.push_back(DiscIncoming::Expert(expert(
            "pusher", "expert", 0, 40, &mut rng,
        )));
        io.queue.push_back(fragment(&mut rng));
        let mut s = DiscService::new(
            disc(),
            DiscServiceConfig {
                publish_every: 100,
                ..config()
            },
        );
        let summary = s.run(&mut io, &AtomicBool::new(true)).unwrap();
        // Stopped before anything was read: nothing to publish.
        assert_eq!((summary.train_steps, summary.publishes), (0, 0));
        let summary = run(&mut s, &mut io);
        // 2 steps: the first step's snapshot, no cadence publish (every 100), then the final
        // snapshot, each with its metrics.
        assert_eq!((summary.train_steps, summary.publishes), (2, 2));
        let reported: Vec<u64> = io.reports.iter().map(|m| m.train_steps).collect();
        assert_eq!(reported, [1, 2]);
    }
}
