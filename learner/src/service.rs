//! `LearnerService`: the learner loop. Accepts rollout fragments within the
//! policy-lag bound, runs a PPO update every `steps_per_update` samples,
//! publishes the new snapshot and reports metrics; checkpoints on a schedule.
//!
//! Transport-agnostic: all I/O goes through [`LearnerIo`].

use crate::reward_composer::{RewardComposer, RewardConfig, RewardStats};
use crate::{Bc, BcConfig, BcMetrics, LearnerError, Ppo, UpdateMetrics, UpdateTimes};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use trgail_proto::{DiscriminatorSnapshot, Header, PolicySnapshot, RejectLog, RolloutFragment, SendError};

/// What arrives at the learner.
// A fragment moves once per arrival; boxing it would add an allocation for nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
pub enum Incoming {
    /// A decoded, validated fragment.
    Fragment(RolloutFragment),
    /// Bytes that were refused before reaching the learner (decode/validation).
    Rejected {
        /// Who sent them (key expression or sender name).
        source: String,
        /// Why.
        reason: String,
    },
}

/// The learner's transport.
pub trait LearnerIo {
    /// The next incoming item, waiting at most `timeout`.
    fn recv(&mut self, timeout: Duration) -> Option<Incoming>;
    /// A header for an outgoing message.
    fn header(&mut self) -> Header;
    /// Publishes a policy snapshot (also to late joiners).
    fn publish_snapshot(&mut self, snapshot: PolicySnapshot) -> Result<(), SendError>;
    /// Receives the report of every update.
    fn report(&mut self, report: &UpdateReport);
    /// The newest discriminator snapshot that arrived since the last call, if any (for the
    /// imitation reward; transports without a discriminator return None).
    fn poll_disc(&mut self) -> Option<DiscriminatorSnapshot> {
        None
    }
}

/// Behaviour cloning before (or instead of) PPO.
#[derive(Debug, Clone)]
pub struct BcPlan {
    /// BC's settings.
    pub cfg: BcConfig,
    /// Demonstration observations, `[n, obs_dim]` row-major.
    pub obs: Vec<f32>,
    /// Demonstration actions, `[n, act_dim]`.
    pub act: Vec<f32>,
    /// `true`: BC only; the BC steps are split into `rounds`, each followed by one round of
    /// actor fragments that only evaluate the new policy. `false`: BC pretraining, then PPO.
    pub only: bool,
    /// Evaluation rounds of a BC-only run.
    pub rounds: usize,
}

/// Settings of the loop (PPO's own settings live in `PpoConfig`).
#[derive(Debug, Clone)]
pub struct ServiceConfig {
    /// Samples (transitions) per PPO update.
    pub steps_per_update: usize,
    /// Stop after consuming this many env steps.
    pub total_steps: u64,
    /// Accept fragments at most this many versions old (0 = synchronous).
    pub max_policy_lag: u64,
    /// Reward to optimize.
    pub reward: RewardConfig,
    /// Behaviour cloning, if any.
    pub bc: Option<BcPlan>,
    /// How long an update waits for the first discriminator snapshot before giving up.
    pub disc_wait: Duration,
    /// Checkpoint every this many updates (0 = only at the end).
    pub checkpoint_every: u64,
    /// Where checkpoints go (`<dir>/latest` and `<dir>/v<version>`); None = no checkpoints.
    pub checkpoint_dir: Option<PathBuf>,
    /// Stop if no fragment arrives for this long.
    pub idle_timeout: Duration,
}

/// Version lag of the fragments used in one update.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct LagStats {
    /// Smallest lag.
    pub min: u64,
    /// Mean lag.
    pub mean: f64,
    /// Largest lag.
    pub max: u64,
}

/// Everything known after one update (sent as JSON on `trgail/<run>/metrics/learner`).
#[derive(Debug, Clone, Default, Serialize)]
pub struct UpdateReport {
    /// Policy version after the update.
    pub version: u64,
    /// Env steps consumed so far.
    pub env_steps: u64,
    /// Seconds since the loop started.
    pub wall_s: f64,
    /// Env steps consumed per second since the start.
    pub env_steps_per_s: f64,
    /// PPO's numbers (None for a behaviour-cloning round).
    pub ppo: Option<UpdateMetrics>,
    /// Behaviour cloning's numbers (None for a PPO update).
    pub bc: Option<BcMetrics>,
    /// The two parts of the reward.
    pub reward: RewardStats,
    /// Version lag of the fragments used.
    pub lag: LagStats,
    /// Fragments dropped for being older than the lag bound, so far.
    pub stale_dropped: u64,
    /// Rejected inputs so far, per source.
    pub rejected: BTreeMap<String, u64>,
}

/// How the loop ended.
#[derive(Debug, Clone, Serialize)]
pub struct ServiceSummary {
    /// Final policy version.
    pub version: u64,
    /// Env steps consumed (including those of a resumed checkpoint).
    pub env_steps: u64,
    /// Env steps consumed by this run (excluding those before a resume).
    pub run_env_steps: u64,
    /// Updates run by this process.
    pub updates: u64,
    /// Wall time.
    pub wall_s: f64,
    /// Rejected inputs per source.
    pub rejected: BTreeMap<String, u64>,
    /// Stale fragments dropped.
    pub stale_dropped: u64,
    /// Fragments used in updates, per actor (the sender in their headers).
    pub fragments_by_actor: BTreeMap<String, u64>,
    /// Versions skipped to number the policy above snapshots an earlier incarnation of this
    /// learner had published (see [`LearnerService`]); 0 unless resumed from an older
    /// checkpoint while actors held newer snapshots.
    pub versions_skipped: u64,
    /// Whether the run stopped for lack of input.
    pub idle_stop: bool,
    /// Where the learner's wall time went.
    pub profile: LearnerProfile,
}

/// Where a learner's wall time went, in seconds: what `trgail bench train` reports to show
/// what bounds the run.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct LearnerProfile {
    /// Waiting for rollout fragments (and taking them off the transport).
    pub wait_s: f64,
    /// Composing the rewards of update batches: scoring them with the discriminator.
    pub reward_s: f64,
    /// PPO updates, in all.
    pub update_s: f64,
    /// The updates' wall time by phase.
    pub update: UpdateTimes,
    /// The learner thread's CPU seconds in the updates.
    pub update_cpu_s: f64,
    /// Those CPU seconds by phase.
    pub update_cpu: UpdateTimes,
    /// Samples × epochs the updates went through (their throughput's numerator).
    pub sample_epochs: u64,
    /// Publishing snapshots (serializing the policy and sending it).
    pub publish_s: f64,
    /// Reporting metrics and writing checkpoints.
    pub report_s: f64,
}

/// The file in the checkpoint directory holding the last published policy version.
pub const PUBLISHED_FILE: &str = "published";

/// A fragment may claim a policy version at most this far above the learner's before it is
/// rejected as one no incarnation of this run's learner can have published.
pub const MAX_VERSION_JUMP: u64 = 1 << 20;

/// The learner loop around one [`Ppo`].
///
/// Versions never go backwards on the wire. A learner resumed from a checkpoint older than
/// the last snapshot it published before it died meets fragments of versions above its own
/// (the actors keep the newest snapshot they saw): it then numbers its policy one above the
/// highest such version and publishes it at once, so those actors adopt it, and drops the
/// fragments (they count as stale).
pub struct LearnerService {
    ppo: Ppo,
    cfg: ServiceConfig,
    composer: RewardComposer,
    reject_log: RejectLog,
    stale: u64,
    versions_skipped: u64,
    used: BTreeMap<String, u64>,
    /// The version was advanced and the policy must be published again.
    republish: bool,
}

/// Per-run counters of [`LearnerService::run`].
struct RunState {
    start: Instant,
    steps_at_start: u64,
    updates: u64,
    last_input: Instant,
    idle_stop: bool,
    profile: LearnerProfile,
}

impl LearnerService {
    /// A loop over `ppo` (new or resumed from a checkpoint).
    pub fn new(ppo: Ppo, cfg: ServiceConfig) -> LearnerService {
        LearnerService {
            composer: RewardComposer::new(cfg.reward.clone()),
            ppo,
            cfg,
            reject_log: RejectLog::new("input"),
            stale: 0,
            versions_skipped: 0,
            used: BTreeMap::new(),
            republish: false,
        }
    }

    /// The PPO state (for tests and final evaluation).
    pub fn ppo(&self) -> &Ppo {
        &self.ppo
    }

    /// Runs until `total_steps` are consumed, `stop` is set, or input stops. With a
    /// [`BcPlan`], behaviour cloning comes first (and, for a BC-only plan, is all there is).
    pub fn run(&mut self, io: &mut dyn LearnerIo, stop: &AtomicBool) -> Result<ServiceSummary, LearnerError> {
        let mut st = RunState {
            start: Instant::now(),
            steps_at_start: self.ppo.env_steps(),
            updates: 0,
            last_input: Instant::now(),
            idle_stop: false,
            profile: LearnerProfile::default(),
        };
        let bc_only = match self.cfg.bc.take() {
            Some(plan) => {
                let only = plan.only;
                self.behaviour_clone(plan, io, stop, &mut st)?;
                only
            }
            None => false,
        };
        if !bc_only {
            self.ppo_loop(io, stop, &mut st)?;
        }
        self.checkpoint()?;
        self.reject_log.flush();
        Ok(ServiceSummary {
            version: self.ppo.version(),
            env_steps: self.ppo.env_steps(),
            run_env_steps: self.ppo.env_steps() - st.steps_at_start,
            updates: st.updates,
            wall_s: st.start.elapsed().as_secs_f64(),
            rejected: self.reject_log.counts().clone(),
            stale_dropped: self.stale,
            versions_skipped: self.versions_skipped,
            fragments_by_actor: self.used.clone(),
            idle_stop: st.idle_stop,
            profile: st.profile,
        })
    }

    /// PPO updates until the step budget is used.
    fn ppo_loop(&mut self, io: &mut dyn LearnerIo, stop: &AtomicBool, st: &mut RunState) -> Result<(), LearnerError> {
        self.publish(io)?;
        let mut pending: Vec<RolloutFragment> = Vec::new();
        let mut samples = 0usize;
        while self.ppo.env_steps() < self.cfg.total_steps && !stop.load(Ordering::Relaxed) {
            let t = Instant::now();
            let next = self.next_fragment(io, st);
            st.profile.wait_s += t.elapsed().as_secs_f64();
            if std::mem::take(&mut self.republish) {
                self.publish(io)?;
            }
            let Some(f) = next else {
                if st.idle_stop {
                    break;
                }
                continue;
            };
            samples += f.transitions();
            pending.push(f);
            if samples >= self.cfg.steps_per_update {
                self.await_discriminator(io, stop)?;
                let report = self.update(&pending, st)?;
                pending.clear();
                samples = 0;
                self.after_update(io, &report, st)?;
            }
        }
        Ok(())
    }

    /// Publishes, reports and checkpoints after an update.
    fn after_update(&mut self, io: &mut dyn LearnerIo, report: &UpdateReport, st: &mut RunState) -> Result<(), LearnerError> {
        st.updates += 1;
        let t = Instant::now();
        self.publish(io)?;
        let published = Instant::now();
        st.profile.publish_s += published.duration_since(t).as_secs_f64();
        io.report(report);
        if self.cfg.checkpoint_every > 0 && st.updates.is_multiple_of(self.cfg.checkpoint_every) {
            self.checkpoint()?;
        }
        st.profile.report_s += published.elapsed().as_secs_f64();
        Ok(())
    }

    /// The next acceptable fragment, or None after 50 ms without one (setting
    /// `st.idle_stop` once input has been missing for the idle timeout). Rejected and stale
    /// input is counted here.
    fn next_fragment(&mut self, io: &mut dyn LearnerIo, st: &mut RunState) -> Option<RolloutFragment> {
        self.take_disc(io);
        let Some(item) = io.recv(Duration::from_millis(50)) else {
            if st.last_input.elapsed() > self.cfg.idle_timeout {
                tracing::warn!("no rollout fragment for {:?}: stopping", self.cfg.idle_timeout);
                st.idle_stop = true;
            }
            return None;
        };
        st.last_input = Instant::now();
        let f = match item {
            Incoming::Rejected { source, reason } => {
                self.reject_log.reject(&source, &reason);
                return None;
            }
            Incoming::Fragment(f) => f,
        };
        if let Err(reason) = self.check(&f) {
            self.reject_log.reject(&f.header.sender, &reason);
            return None;
        }
        if f.policy_version > self.ppo.version() {
            self.overtaken(f.policy_version);
            self.stale += 1;
            return None;
        }
        if self.ppo.version() - f.policy_version > self.cfg.max_policy_lag {
            self.stale += 1;
            return None;
        }
        Some(f)
    }

    /// Takes the newest discriminator snapshot from the transport, if any.
    fn take_disc(&mut self, io: &mut dyn LearnerIo) {
        if !self.cfg.reward.uses_discriminator() {
            return;
        }
        while let Some(snap) = io.poll_disc() {
            let spec = self.ppo.spec();
            let (od, ad) = (spec.obs_dim, spec.act_dim);
            if let Err(e) = self.composer.offer(&snap, od, ad) {
                self.reject_log.reject(&snap.header.sender, &e);
            }
        }
    }

    /// Waits until the reward can be composed (the first discriminator snapshot).
    fn await_discriminator(&mut self, io: &mut dyn LearnerIo, stop: &AtomicBool) -> Result<(), LearnerError> {
        let t = Instant::now();
        let mut warned = false;
        while !self.composer.ready() {
            if stop.load(Ordering::Relaxed) {
                return Ok(());
            }
            if t.elapsed() > self.cfg.disc_wait {
                return Err(LearnerError::NoDiscriminator);
            }
            if !warned && t.elapsed() > Duration::from_secs(5) {
                tracing::warn!("waiting for the first discriminator snapshot (is the discriminator service running?)");
                warned = true;
            }
            std::thread::sleep(Duration::from_millis(5));
            self.take_disc(io);
        }
        Ok(())
    }

    /// Behaviour cloning: all steps at once before PPO, or (BC only) in rounds, each
    /// followed by one round of fragments from the new policy as its evaluation.
    fn behaviour_clone(&mut self, plan: BcPlan, io: &mut dyn LearnerIo, stop: &AtomicBool, st: &mut RunState) -> Result<(), LearnerError> {
        let mut bc = Bc::new(plan.cfg, &mut self.ppo, &plan.obs, &plan.act)?;
        if !plan.only {
            let m = bc.train(&mut self.ppo, bc.total())?;
            tracing::info!(nll = m.nll, mse = m.mse, "behaviour cloning done: {} steps in {:.1} s", m.steps, m.seconds);
            return Ok(());
        }
        let per_round = bc.total().div_ceil(plan.rounds.max(1)).max(1);
        while !bc.finished() && !stop.load(Ordering::Relaxed) {
            let m = bc.train(&mut self.ppo, per_round)?;
            self.publish(io)?;
            // Evaluation: one round of fragments of this version.
            let (mut samples, version) = (0usize, self.ppo.version());
            while samples < self.cfg.steps_per_update && !stop.load(Ordering::Relaxed) {
                match self.next_fragment(io, st) {
                    Some(f) if f.policy_version == version => samples += f.transitions(),
                    Some(_) => {}
                    None if st.idle_stop => return Ok(()),
                    None => {}
                }
            }
            self.ppo.add_env_steps(samples as u64);
            let report = self.report(None, Some(m), RewardStats::default(), LagStats::default(), st);
            st.updates += 1;
            io.report(&report);
        }
        Ok(())
    }

    /// Publishes the current policy. With a checkpoint directory, its version is written to
    /// [`PUBLISHED_FILE`] there first, so a learner resumed from an older checkpoint knows
    /// which versions are taken ([`Self::continue_numbering`]).
    fn publish(&mut self, io: &mut dyn LearnerIo) -> Result<(), LearnerError> {
        if let Some(dir) = &self.cfg.checkpoint_dir {
            trgail_nets::checkpoint::create_dir(dir)?;
            trgail_nets::checkpoint::write_atomic(&dir.join(PUBLISHED_FILE), self.ppo.version().to_string().as_bytes())?;
        }
        let snap = self.ppo.snapshot(io.header())?;
        Ok(io.publish_snapshot(snap)?)
    }

    /// For a learner resumed from a checkpoint: if its previous incarnation published
    /// versions past the checkpoint (its [`PUBLISHED_FILE`] says so), numbers the policy one
    /// above the last of them, so the actors that hold it adopt the next snapshot and no
    /// version number names two different policies. Returns the versions skipped.
    pub fn continue_numbering(&mut self) -> u64 {
        let Some(dir) = &self.cfg.checkpoint_dir else { return 0 };
        let path = dir.join(PUBLISHED_FILE);
        let Ok(text) = std::fs::read_to_string(&path) else { return 0 };
        let own = self.ppo.version();
        match text.trim().parse::<u64>() {
            Ok(v) if v > own && v - own <= MAX_VERSION_JUMP => {
                tracing::info!(checkpoint = own, published = v, "the previous learner published past its checkpoint: numbering the policy from {}", v + 1);
                self.ppo.advance_version(v + 1);
                self.versions_skipped += v + 1 - own;
                v + 1 - own
            }
            Ok(_) => 0,
            Err(_) => {
                tracing::warn!("{} does not hold a version: ignored", path.display());
                0
            }
        }
    }

    /// Shape and version checks beyond the codec's own validation.
    fn check(&self, f: &RolloutFragment) -> Result<(), String> {
        let spec = self.ppo.spec();
        if f.obs_dim != spec.obs_dim || f.act_dim != spec.act_dim {
            return Err(format!(
                "fragment dims obs {} act {} do not match the policy's obs {} act {}",
                f.obs_dim, f.act_dim, spec.obs_dim, spec.act_dim
            ));
        }
        if f.policy_version > self.ppo.version().saturating_add(MAX_VERSION_JUMP) {
            return Err(format!(
                "fragment from policy version {} but the learner is at {}: more than {MAX_VERSION_JUMP} \
                 versions ahead, not a snapshot any learner of this run published",
                f.policy_version,
                self.ppo.version()
            ));
        }
        Ok(())
    }

    /// A fragment of `version`, above the learner's own: made with a snapshot that an earlier
    /// incarnation of this learner published after the checkpoint this one resumed from.
    /// Numbers the policy above it (published by the loop before the next fragment).
    fn overtaken(&mut self, version: u64) {
        let own = self.ppo.version();
        tracing::warn!(
            from = own,
            to = version + 1,
            "fragments of policy version {version}, above this learner's: an earlier incarnation \
             published past the checkpoint this one resumed from; numbering the policy above them"
        );
        self.ppo.advance_version(version + 1);
        self.versions_skipped += version + 1 - own;
        self.republish = true;
    }

    fn update(&mut self, batch: &[RolloutFragment], st: &mut RunState) -> Result<UpdateReport, LearnerError> {
        let version = self.ppo.version();
        let lags: Vec<u64> = batch.iter().map(|f| version - f.policy_version).collect();
        let lag = LagStats {
            min: lags.iter().copied().min().unwrap_or(0),
            mean: lags.iter().sum::<u64>() as f64 / lags.len().max(1) as f64,
            max: lags.iter().copied().max().unwrap_or(0),
        };
        let n: usize = batch.iter().map(|f| f.transitions()).sum();
        for f in batch {
            *self.used.entry(f.header.sender.clone()).or_insert(0) += 1;
        }
        let progress = ((self.ppo.env_steps() + n as u64) as f64 / self.cfg.total_steps.max(1) as f64).min(1.0);
        let t = Instant::now();
        let (rewards, stats) = self.composer.rewards(batch, progress)?;
        st.profile.reward_s += t.elapsed().as_secs_f64();
        self.ppo.add_env_steps(n as u64);
        let ppo = self.ppo.update(batch, &rewards, progress)?;
        st.profile.update_s += ppo.update_seconds;
        st.profile.update.add(&ppo.times);
        st.profile.update_cpu_s += ppo.update_cpu_seconds;
        st.profile.update_cpu.add(&ppo.cpu_times);
        st.profile.sample_epochs += (ppo.samples * ppo.epochs) as u64;
        Ok(self.report(Some(ppo), None, stats, lag, st))
    }

    fn report(&self, ppo: Option<UpdateMetrics>, bc: Option<BcMetrics>, reward: RewardStats, lag: LagStats, st: &RunState) -> UpdateReport {
        let wall_s = st.start.elapsed().as_secs_f64();
        UpdateReport {
            version: self.ppo.version(),
            env_steps: self.ppo.env_steps(),
            wall_s,
            env_steps_per_s: (self.ppo.env_steps() - st.steps_at_start) as f64 / wall_s.max(1e-9),
            ppo,
            bc,
            reward,
            lag,
            stale_dropped: self.stale,
            rejected: self.reject_log.counts().clone(),
        }
    }

    fn checkpoint(&self) -> Result<(), LearnerError> {
        let Some(dir) = &self.cfg.checkpoint_dir else { return Ok(()) };
        let r = &self.cfg.reward;
        let meta = serde_json::json!({
            "reward": r.base, "w_task": r.w_task, "w_il": r.w_il, "psi": r.psi, "schedule": r.schedule,
            "max_policy_lag": self.cfg.max_policy_lag,
        });
        self.ppo.save_checkpoint(&dir.join("latest"), meta)
    }
}
