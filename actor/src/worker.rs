//! `RolloutWorker`: the actor loop. Steps a `VecEnv` with the latest policy
//! snapshot and emits rollout fragments and episode summaries.
//!
//! The loop knows neither zenoh nor the learner: it holds a policy *source*
//! and a rollout *sink* (Acme's seams), so it is testable alone and the
//! transport is replaceable.

use crate::tasks::{StartPool, ACT_DIM, OBS_DIM};
use crate::{ActionNoise, EnvError, TaskModel, VecEnv};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use trgail_nets::InferencePolicy;
use trgail_proto::{EpisodeSummary, Header, PolicySnapshot, RejectLog, RolloutFragment, SendError};

/// Where policy snapshots come from.
pub trait PolicySource {
    /// The newest snapshot that arrived since the last call, if any (non-blocking).
    fn poll(&mut self) -> Option<PolicySnapshot>;

    /// Asks the publisher for its current snapshot again (the next polls hand it out if it
    /// is newer): after a credit timeout, snapshots may have been lost while a link was down.
    fn refresh(&mut self) {}
}

/// Where the worker's output goes.
pub trait RolloutSink {
    /// A header for the next outgoing message (run, sender, sequence, time).
    fn header(&mut self) -> Header;
    /// Delivers one fragment.
    fn fragment(&mut self, fragment: RolloutFragment) -> Result<(), SendError>;
    /// Delivers one episode summary.
    fn episode(&mut self, summary: EpisodeSummary) -> Result<(), SendError>;
}

/// Settings of one worker.
#[derive(Debug, Clone)]
pub struct WorkerConfig {
    /// Environments in the batch.
    pub n_envs: usize,
    /// Threads stepping them.
    pub threads: usize,
    /// Steps per fragment (each fragment holds `fragment_steps × n_envs` transitions).
    pub fragment_steps: usize,
    /// Seed of the envs and of action sampling.
    pub seed: u64,
    /// Backpressure as credits: the worker may have produced at most
    /// `per_version × (versions seen since its first) + lead` fragments, and
    /// otherwise waits for a newer snapshot — so it runs at most `lead`
    /// fragments ahead of what the learner consumed instead of making data the
    /// learner would drop as too old. `per_version` = fragments one update
    /// takes from this actor; `lead` = per_version × (max policy lag + 1).
    /// `Credits { per_version: 1, lead: 1 }` is synchronous. `None` = never wait.
    pub backpressure: Option<Credits>,
    /// Stop after this many fragments (None: until stopped).
    pub max_fragments: Option<u64>,
    /// With backpressure: after waiting this long for a newer snapshot, count the oldest
    /// unacknowledged fragment as lost (a router restart, a learner restarting) and send
    /// another, so lost messages cannot stall the run. `None`: wait forever (an in-process
    /// run, where nothing is lost and synchronous runs stay reproducible).
    pub credit_timeout: Option<Duration>,
    /// Start a fraction of the episodes from demonstrations' start draws (`None`: the
    /// task's own random starts only).
    pub starts: Option<Arc<StartPool>>,
    /// Step-to-step correlation ρ of the action noise ε, in `[0, 1)` ([`ActionNoise`]);
    /// 0 = white noise, the policy's own Gaussian draw at every step.
    pub noise_correlation: f64,
}

/// The credit rule of [`WorkerConfig::backpressure`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Credits {
    /// Fragments the learner takes from this actor per update (per version).
    pub per_version: u64,
    /// Fragments the actor may run ahead of the learner.
    pub lead: u64,
}

impl Credits {
    /// Whether `produced` fragments may be followed by another, given the
    /// first and the newest policy versions this worker has seen.
    pub fn allows(&self, produced: u64, first_version: u64, newest_version: u64) -> bool {
        let granted = self.per_version * newest_version.saturating_sub(first_version) + self.lead;
        produced < granted
    }
}

/// Errors that stop the worker.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum WorkerError {
    /// The environments failed.
    #[error(transparent)]
    Env(#[from] EnvError),
    /// Policy inference failed on a loaded snapshot.
    #[error("policy inference failed: {0}")]
    Policy(String),
    /// The sink refused output.
    #[error("cannot deliver rollout output: {0}")]
    Sink(#[from] SendError),
}

/// What a finished worker did.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct WorkerStats {
    /// Fragments delivered.
    pub fragments: u64,
    /// Env steps taken (all envs).
    pub env_steps: u64,
    /// Episodes finished.
    pub episodes: u64,
    /// Snapshots that could not be loaded (wrong architecture, bad weights).
    pub bad_snapshots: u64,
    /// Seconds in policy inference.
    pub infer_s: f64,
    /// Seconds stepping the environments.
    pub step_s: f64,
    /// Seconds handing output to the sink (encode + publish).
    pub send_s: f64,
    /// Seconds waiting for a (newer) policy snapshot.
    pub wait_s: f64,
    /// Times the wait for a newer snapshot ran past the credit timeout (fragments taken as
    /// lost and replaced).
    pub credit_timeouts: u64,
}

/// The actor loop over one batch of environments.
pub struct RolloutWorker {
    cfg: WorkerConfig,
    venv: VecEnv,
    obs: Vec<f32>,
    rng: ChaCha8Rng,
    /// Correlated action noise (`None`: white, drawn inside the policy).
    noise: Option<ActionNoise>,
    stats: WorkerStats,
    bad: RejectLog,
}

impl RolloutWorker {
    /// A worker over `cfg.n_envs` envs of `tm`.
    pub fn new(tm: Arc<TaskModel>, cfg: WorkerConfig) -> Result<RolloutWorker, WorkerError> {
        if cfg.fragment_steps == 0 {
            return Err(EnvError::BadConfig("fragment steps must be at least 1".into()).into());
        }
        let mut venv = VecEnv::with_starts(tm, cfg.n_envs, cfg.threads, cfg.seed, cfg.starts.clone())?;
        let obs = venv.reset()?.to_vec();
        // ρ = 0 keeps the policy's own draws (bit-exact with runs made before the option).
        let noise = match cfg.noise_correlation {
            0.0 => None,
            rho => Some(ActionNoise::new(cfg.n_envs, ACT_DIM, rho)?),
        };
        Ok(RolloutWorker {
            noise,
            rng: ChaCha8Rng::seed_from_u64(cfg.seed ^ 0x5EED_AC70),
            cfg,
            venv,
            obs,
            stats: WorkerStats::default(),
            bad: RejectLog::new("policy snapshot (does not load)"),
        })
    }

    /// Runs until `stop` is set or `max_fragments` are delivered. Waits for
    /// the first snapshot before acting.
    pub fn run(
        &mut self,
        source: &mut dyn PolicySource,
        sink: &mut dyn RolloutSink,
        stop: &AtomicBool,
    ) -> Result<WorkerStats, WorkerError> {
        let t = Instant::now();
        let Some(mut policy) = self.wait_policy(source, stop, None, None) else {
            return Ok(self.stats.clone());
        };
        self.stats.wait_s += t.elapsed().as_secs_f64();
        let first_version = policy.version();
        while !stop.load(Ordering::Relaxed) {
            let fragment = self.collect(&policy, sink)?;
            let t = Instant::now();
            sink.fragment(fragment)?;
            self.stats.send_s += t.elapsed().as_secs_f64();
            self.stats.fragments += 1;
            if self.cfg.max_fragments.is_some_and(|m| self.stats.fragments >= m) {
                break;
            }
            let t = Instant::now();
            if let Some(p) = self.poll_policy(source) {
                policy = p;
            }
            if let Some(c) = self.cfg.backpressure {
                while !c.allows(self.stats.fragments - self.stats.credit_timeouts, first_version, policy.version()) {
                    match self.wait_policy(source, stop, Some(policy.version()), self.cfg.credit_timeout) {
                        Some(p) => policy = p,
                        None if stop.load(Ordering::Relaxed) => break,
                        None => {
                            if self.stats.credit_timeouts == 0 {
                                tracing::warn!(
                                    version = policy.version(),
                                    "no newer policy {:?} after sending: taking the last fragment as lost (learner or router restarting?) and sending another (further timeouts are counted in credit_timeouts)",
                                    self.cfg.credit_timeout.unwrap_or_default()
                                );
                            }
                            self.stats.credit_timeouts += 1;
                            source.refresh();
                        }
                    }
                }
            }
            self.stats.wait_s += t.elapsed().as_secs_f64();
        }
        Ok(self.stats.clone())
    }

    /// Loads the newest snapshot from `source`, if one arrived and loads.
    fn poll_policy(&mut self, source: &mut dyn PolicySource) -> Option<InferencePolicy> {
        let snap = source.poll()?;
        match InferencePolicy::from_snapshot(&snap) {
            Ok(p) => Some(p),
            Err(e) => {
                self.stats.bad_snapshots += 1;
                self.bad.reject(&snap.header.sender, &format_args!("version {}: {e}", snap.version));
                None
            }
        }
    }

    /// Blocks until a loadable snapshot newer than `after` arrives; `None` on stop or after
    /// `timeout`.
    fn wait_policy(
        &mut self,
        source: &mut dyn PolicySource,
        stop: &AtomicBool,
        after: Option<u64>,
        timeout: Option<Duration>,
    ) -> Option<InferencePolicy> {
        let start = Instant::now();
        let mut warned = 0u64;
        while !stop.load(Ordering::Relaxed) && timeout.is_none_or(|t| start.elapsed() < t) {
            if let Some(p) = self.poll_policy(source) {
                if after.is_none_or(|v| p.version() > v) {
                    return Some(p);
                }
            }
            let waited = start.elapsed().as_secs();
            if after.is_none() && waited / 10 > warned {
                warned = waited / 10;
                tracing::warn!("no policy snapshot from the learner after {waited} s: is it running, on this run id and endpoint?");
            }
            std::thread::sleep(Duration::from_micros(200));
        }
        None
    }

    /// Steps every env `fragment_steps` times with `policy`.
    fn collect(&mut self, policy: &InferencePolicy, sink: &mut dyn RolloutSink) -> Result<RolloutFragment, WorkerError> {
        let (n, t_max) = (self.cfg.n_envs, self.cfg.fragment_steps);
        let mut f = RolloutFragment {
            header: sink.header(),
            policy_version: policy.version(),
            n_envs: n as u32,
            steps: t_max as u32,
            obs_dim: OBS_DIM as u32,
            act_dim: ACT_DIM as u32,
            obs: Vec::with_capacity(t_max * n * OBS_DIM),
            action: vec![0.0; t_max * n * ACT_DIM],
            logp: vec![0.0; t_max * n],
            task_reward: Vec::with_capacity(t_max * n),
            dense_reward: Vec::with_capacity(t_max * n),
            terminated: Vec::with_capacity(t_max * n),
            truncated: Vec::with_capacity(t_max * n),
            final_obs_index: Vec::new(),
            final_obs: Vec::new(),
            next_obs: Vec::new(),
        };
        for t in 0..t_max {
            f.obs.extend_from_slice(&self.obs);
            let actions = &mut f.action[t * n * ACT_DIM..(t + 1) * n * ACT_DIM];
            let logp = &mut f.logp[t * n..(t + 1) * n];
            let t0 = Instant::now();
            match &mut self.noise {
                None => policy.act(&self.obs, false, &mut self.rng, actions, logp),
                Some(noise) => policy.act_with_noise(&self.obs, noise.draw(&mut self.rng), actions, logp),
            }
            .map_err(|e| WorkerError::Policy(e.to_string()))?;
            let t1 = Instant::now();
            self.stats.infer_s += (t1 - t0).as_secs_f64();
            let step = self.venv.step(actions)?;
            self.stats.step_s += t1.elapsed().as_secs_f64();
            f.task_reward.extend_from_slice(step.task_reward);
            f.dense_reward.extend_from_slice(step.dense_reward);
            f.terminated.extend_from_slice(step.terminated);
            f.truncated.extend_from_slice(step.truncated);
            for e in 0..n {
                if step.terminated[e] || step.truncated[e] {
                    if let Some(noise) = &mut self.noise {
                        noise.restart(e);
                    }
                    f.final_obs_index.push((t * n + e) as u32);
                    f.final_obs.extend_from_slice(&step.final_obs[e * OBS_DIM..(e + 1) * OBS_DIM]);
                }
            }
            self.obs.copy_from_slice(step.obs);
            let episodes: Vec<_> = step.episodes.to_vec();
            for ep in episodes {
                self.stats.episodes += 1;
                let summary = EpisodeSummary {
                    header: sink.header(),
                    policy_version: policy.version(),
                    env: ep.env as u32,
                    score: ep.score,
                    ret: ep.ret as f32,
                    task_return: ep.score as f32,
                    length: ep.length,
                    success: ep.score > 0,
                };
                sink.episode(summary)?;
            }
        }
        f.next_obs = self.obs.clone();
        self.stats.env_steps += (t_max * n) as u64;
        Ok(f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Task;
    use trgail_nets::random_policy_weights;
    use trgail_proto::{NetSpec, ObsNormState};

    fn snapshot(version: u64) -> PolicySnapshot {
        let spec = NetSpec { obs_dim: OBS_DIM as u32, act_dim: ACT_DIM as u32, ..NetSpec::default() };
        let mut rng = ChaCha8Rng::seed_from_u64(version);
        PolicySnapshot {
            header: Header::new("t", "learner", version),
            version,
            weights: random_policy_weights(&spec, &mut rng),
            obs_norm: ObsNormState::new(OBS_DIM, 10.0),
            spec,
            env_steps: 0,
        }
    }

    /// Hands out the queued snapshots, one per poll.
    struct Queue {
        snaps: Vec<PolicySnapshot>,
        released: usize,
    }

    impl PolicySource for Queue {
        fn poll(&mut self) -> Option<PolicySnapshot> {
            (self.released < self.snaps.len()).then(|| {
                self.released += 1;
                self.snaps[self.released - 1].clone()
            })
        }
    }

    #[derive(Default)]
    struct Collect {
        fragments: Vec<RolloutFragment>,
        episodes: Vec<EpisodeSummary>,
        seq: u64,
    }

    impl RolloutSink for Collect {
        fn header(&mut self) -> Header {
            self.seq += 1;
            Header::new("t", "actor-0", self.seq)
        }
        fn fragment(&mut self, f: RolloutFragment) -> Result<(), SendError> {
            trgail_proto::encode(&f)?;
            self.fragments.push(f);
            Ok(())
        }
        fn episode(&mut self, e: EpisodeSummary) -> Result<(), SendError> {
            self.episodes.push(e);
            Ok(())
        }
    }

    fn worker(backpressure: Option<Credits>, max: u64) -> RolloutWorker {
        let tm = TaskModel::load(Task::Pusher, None).unwrap();
        let cfg = WorkerConfig {
            n_envs: 3,
            threads: 1,
            fragment_steps: 50,
            seed: 4,
            backpressure,
            max_fragments: Some(max),
            credit_timeout: None,
            starts: None,
            noise_correlation: 0.0,
        };
        RolloutWorker::new(tm, cfg).unwrap()
    }

    #[test]
    fn credits_bound_the_lead() {
        let c = Credits { per_version: 2, lead: 4 };
        assert!(c.allows(3, 5, 5));
        assert!(!c.allows(4, 5, 5));
        assert!(c.allows(5, 5, 6)); // one new version: 2 more credits
        assert!(!c.allows(6, 5, 6));
        let sync = Credits { per_version: 1, lead: 1 };
        assert!(sync.allows(0, 0, 0) && !sync.allows(1, 0, 0) && sync.allows(1, 0, 1));
    }

    #[test]
    fn worker_emits_valid_fragments_and_episodes() {
        let mut w = worker(None, 4);
        let mut src = Queue { snaps: vec![snapshot(0)], released: 0 };
        let mut sink = Collect::default();
        let stats = w.run(&mut src, &mut sink, &AtomicBool::new(false)).unwrap();
        assert_eq!(stats.fragments, 4);
        assert_eq!(stats.env_steps, 4 * 50 * 3);
        // 200 steps per env: two whole episodes each, every one with its final observation.
        assert_eq!(sink.episodes.len(), 6);
        let done: usize = sink.fragments.iter().map(|f| f.final_obs_index.len()).sum();
        assert_eq!(done, 6);
        assert!(sink.fragments.iter().all(|f| f.policy_version == 0 && f.transitions() == 150));
        // Fragments chain: the next fragment starts where the last one's next_obs left off.
        assert_eq!(sink.fragments[0].next_obs, sink.fragments[1].obs[..3 * OBS_DIM].to_vec());
    }

    #[test]
    fn synchronous_worker_waits_for_each_new_version() {
        let mut w = worker(Some(Credits { per_version: 1, lead: 1 }), 3);
        let mut src = Queue { snaps: (0..3).map(snapshot).collect(), released: 0 };
        let mut sink = Collect::default();
        w.run(&mut src, &mut sink, &AtomicBool::new(false)).unwrap();
        let versions: Vec<u64> = sink.fragments.iter().map(|f| f.policy_version).collect();
        assert_eq!(versions, vec![0, 1, 2]);
        // Without a newer snapshot a synchronous worker produces nothing more: it stops when told.
        let mut w = worker(Some(Credits { per_version: 1, lead: 1 }), 5);
        let mut src = Queue { snaps: vec![snapshot(0)], released: 0 };
        let stop = std::sync::Arc::new(AtomicBool::new(false));
        let s2 = stop.clone();
        let t = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(300));
            s2.store(true, Ordering::Relaxed);
        });
        let mut sink = Collect::default();
        let stats = w.run(&mut src, &mut sink, &stop).unwrap();
        t.join().unwrap();
        assert_eq!(stats.fragments, 1);
    }

    /// Lag-1 correlation of the noise `action − mean` between consecutive steps of one
    /// episode in the fragments `w` makes, pooled over envs and dimensions.
    fn noise_lag1(mut w: RolloutWorker) -> f64 {
        let snap = snapshot(0);
        let mut src = Queue { snaps: vec![snap.clone()], released: 0 };
        let mut sink = Collect::default();
        w.run(&mut src, &mut sink, &AtomicBool::new(false)).unwrap();
        let policy = InferencePolicy::from_snapshot(&snap).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let mut noise: Vec<Vec<f64>> = Vec::new(); // [step][env × dim], over all fragments
        for f in &sink.fragments {
            let n = f.n_envs as usize;
            for t in 0..f.steps as usize {
                let obs = &f.obs[t * n * OBS_DIM..(t + 1) * n * OBS_DIM];
                let (mut mean, mut lp) = (vec![0.0; n * ACT_DIM], vec![0.0; n]);
                policy.act(obs, true, &mut rng, &mut mean, &mut lp).unwrap();
                let act = &f.action[t * n * ACT_DIM..(t + 1) * n * ACT_DIM];
                noise.push(act.iter().zip(&mean).map(|(a, m)| f64::from(a - m)).collect());
            }
        }
        // Pairs (t, t+1) within an episode: 100-step episodes, so skip t = 99, 199, ...
        let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
        for t in (0..noise.len() - 1).filter(|t| (t + 1) % crate::EPISODE_STEPS as usize != 0) {
            for (x, y) in noise[t].iter().zip(&noise[t + 1]) {
                sxy += x * y;
                sxx += x * x;
                syy += y * y;
            }
        }
        sxy / (sxx * syy).sqrt()
    }

    #[test]
    fn correlated_noise_carries_over_from_step_to_step_within_an_episode() {
        let white = noise_lag1(worker(None, 4));
        let mut w = worker(None, 4);
        w.noise = Some(ActionNoise::new(3, ACT_DIM, 0.9).unwrap());
        let red = noise_lag1(w);
        assert!(white.abs() < 0.1, "white noise: lag-1 correlation {white}");
        assert!((red - 0.9).abs() < 0.05, "ρ 0.9: lag-1 correlation {red}");
        // A correlation of 1 or more is refused when the worker is built.
        let tm = TaskModel::load(Task::Pusher, None).unwrap();
        let cfg = WorkerConfig { noise_correlation: 1.0, ..worker(None, 1).cfg };
        let err = RolloutWorker::new(tm, cfg).err().unwrap().to_string();
        assert!(err.contains("[0, 1)"), "{err}");
    }

    #[test]
    fn a_credit_timeout_replaces_fragments_the_learner_never_answered() {
        // No newer snapshot ever comes (the learner lost the fragment): with a timeout the
        // worker sends another every 50 ms instead of waiting forever.
        let mut w = worker(Some(Credits { per_version: 1, lead: 1 }), 4);
        w.cfg.credit_timeout = Some(Duration::from_millis(50));
        let mut src = Queue { snaps: vec![snapshot(0)], released: 0 };
        let mut sink = Collect::default();
        let stats = w.run(&mut src, &mut sink, &AtomicBool::new(false)).unwrap();
        assert_eq!(stats.fragments, 4);
        assert_eq!(stats.credit_timeouts, 3);
        assert!(stats.wait_s >= 0.15, "{}", stats.wait_s);
        assert!(sink.fragments.iter().all(|f| f.policy_version == 0));
    }
}
