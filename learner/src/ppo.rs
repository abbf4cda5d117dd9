//! [`Ppo`]: the learner's state (policy and value networks in their own `VarMap`s, Adam, the
//! observation normalizer, the reward scaler, version and step counters) and the update.
//!
//! One [`Ppo::update`]:
//!
//! 1. merge the fragments' observations into the observation normalizer;
//! 2. scale each fragment's rewards (per sender stream);
//! 3. V(s) and V(s') with the value network, on observations normalized by the updated
//!    normalizer (s' = the successor observation, the final one at an episode end);
//! 4. GAE per fragment, then one flat batch;
//! 5. `update_epochs` passes over a fresh shuffle, `num_minibatches` minibatches each, all on
//!    the host ([`HostNets`]): both networks' forward pass, the Gaussian log-probabilities and
//!    the loss ([`ppo_loss_direct`](crate::ppo_loss_direct), the recorded behaviour log-probs
//!    as the ratio's denominator) with their gradients, both networks' backward pass;
//!    global-norm clip, Adam on its host copy of the weights, which reaches the variables once
//!    per update. [`ppo_loss`](crate::ppo_loss) is the same loss through autograd, and the
//!    tests hold the two paths' gradients equal.
//!
//! The policy is trained on inputs normalized by the updated normalizer, the same one its
//! snapshot carries, so what is trained is what actors run.

use candle_nn::VarMap;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use trgail_nets::{varmap_to_bytes, Adam, NetError, ObsNormalizer, PolicyNet, ValueNet};
use trgail_proto::NetSpec;
use trgail_proto::{Header, PolicySnapshot, RolloutFragment};

use crate::clock::Lap;
use crate::batch::{check_fragments, gather_rows, minibatch_ranges, permutation, Batch, BatchPrep};
use crate::config::PpoConfig;
use crate::error::LearnerError;
use crate::host_nets::{HostNets, Targets};
use crate::loss::{normalize_advantages, LossCoefs};
use crate::reward_scale::RewardScaler;

/// An update's floor and ceiling on log σ, if any (see [`PpoConfig::log_std_bounds_at`]).
type LogStdBounds = (Option<f64>, Option<f64>);

/// What one update did; losses and diagnostics are means over its minibatches.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct UpdateMetrics {
    /// Clipped surrogate loss.
    pub policy_loss: f64,
    /// (Clipped) value loss, with the ½.
    pub value_loss: f64,
    /// Policy entropy.
    pub entropy: f64,
    /// Approximate KL(behaviour ‖ updated) estimate.
    pub approx_kl: f64,
    /// Fraction of samples whose ratio left the clip range.
    pub clipfrac: f64,
    /// Of the values before the update against the returns; NaN (JSON null) without variance.
    pub explained_variance: f64,
    /// The learning rate used.
    pub learning_rate: f64,
    /// Global gradient norm before clipping.
    pub grad_norm: f64,
    /// Transitions in the batch.
    pub samples: usize,
    /// Epochs run (fewer than configured when `target_kl` stopped the update).
    pub epochs: usize,
    /// Wall time of the update.
    pub update_seconds: f64,
    /// The learner thread's CPU seconds in the update.
    pub update_cpu_seconds: f64,
    /// Where that time went.
    pub times: UpdateTimes,
    /// The learner thread's CPU seconds in the same phases (the wall times less the time
    /// the scheduler gave its core to another thread): the prep's and each epoch's shuffle
    /// measured, each epoch's minibatch steps split between forward, backward and optimizer
    /// as their wall seconds are (the CPU clock is read twice per epoch).
    pub cpu_times: UpdateTimes,
}

/// Where one update's time went, in seconds by phase (one thread: the learner's; wall or
/// CPU seconds, as the field holding it says).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct UpdateTimes {
    /// The observation normalizer, the values of the batch, GAE and the batch's tensors.
    pub prep_s: f64,
    /// Each epoch's shuffle and the minibatches' advantage normalization.
    pub shuffle_s: f64,
    /// The forward passes of policy and value and the loss.
    pub forward_s: f64,
    /// Backpropagation of the loss.
    pub backward_s: f64,
    /// Gradient norm, clipping and the Adam step.
    pub optimizer_s: f64,
}

impl UpdateTimes {
    /// Adds `other`'s seconds to these.
    pub fn add(&mut self, other: &UpdateTimes) {
        self.add_scaled(other, 1.0);
    }

    /// Adds `other`'s seconds times `k` to these.
    fn add_scaled(&mut self, other: &UpdateTimes, k: f64) {
        self.prep_s += other.prep_s * k;
        self.shuffle_s += other.shuffle_s * k;
        self.forward_s += other.forward_s * k;
        self.backward_s += other.backward_s * k;
        self.optimizer_s += other.optimizer_s * k;
    }

    /// All phases' seconds together.
    fn total(&self) -> f64 {
        self.prep_s + self.shuffle_s + self.forward_s + self.backward_s + self.optimizer_s
    }
}

/// The PPO learner.
pub struct Ppo {
    pub(crate) cfg: PpoConfig,
    pub(crate) spec: NetSpec,
    pub(crate) policy_vars: VarMap,
    pub(crate) value_vars: VarMap,
    pub(crate) policy: PolicyNet,
    /// The minibatch step's passes over both networks, on `adam`'s host copy of the weights.
    pub(crate) nets: HostNets,
    pub(crate) adam: Adam,
    pub(crate) obs_norm: ObsNormalizer,
    pub(crate) reward_scaler: RewardScaler,
    pub(crate) version: u64,
    pub(crate) env_steps: u64,
}

impl std::fmt::Debug for Ppo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Ppo")
            .field("version", &self.version)
            .field("env_steps", &self.env_steps)
            .field("spec", &self.spec)
            .field("adam_steps", &self.adam.step_count())
            .finish_non_exhaustive()
    }
}

impl Ppo {
    /// A fresh learner: orthogonally initialised networks (seeded by `cfg.seed`), version 0.
    /// `spec.hidden` must equal `cfg.hidden` (see [`PpoConfig::net_spec`]).
    pub fn new(cfg: PpoConfig, spec: NetSpec) -> Result<Self, LearnerError> {
        cfg.validate()?;
        spec.validate()
            .map_err(|e| LearnerError::Net(trgail_nets::NetError::Spec(e)))?;
        if spec.hidden != cfg.hidden {
            return Err(LearnerError::Config {
                field: "hidden",
                reason: format!("is {:?} but the spec has {:?}", cfg.hidden, spec.hidden),
            });
        }
        let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
        let mut policy_vars = VarMap::new();
        let mut value_vars = VarMap::new();
        let policy = PolicyNet::init(&mut policy_vars, &spec, &mut rng)?;
        if cfg.init_log_std != 0.0 {
            let act = spec.act_dim as usize;
            let log_std = candle_core::Tensor::full(cfg.init_log_std as f32, act, &candle_core::Device::Cpu)
                .map_err(NetError::candle("building the initial log σ"))?;
            policy_vars.set_one("policy.log_std", log_std).map_err(NetError::candle("setting the initial log σ"))?;
        }
        // The value network's variables; the learner runs it through `HostNets`.
        ValueNet::init(&mut value_vars, &spec, &mut rng)?;
        let vars = [&policy_vars, &value_vars].into_iter().flat_map(|vm| {
            let data = vm.data().lock().unwrap_or_else(|e| e.into_inner());
            data.iter()
                .map(|(k, v)| (k.clone(), v.clone()))
                .collect::<Vec<_>>()
        });
        let adam = Adam::new(vars, cfg.adam_eps)?;
        let nets = HostNets::new(&spec, &adam)?;
        Ok(Self {
            obs_norm: ObsNormalizer::new(spec.obs_dim as usize, cfg.obs_clip),
            reward_scaler: RewardScaler::new(cfg.gamma, cfg.reward_clip),
            cfg,
            spec,
            policy_vars,
            value_vars,
            policy,
            nets,
            adam,
            version: 0,
            env_steps: 0,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &PpoConfig {
        &self.cfg
    }

    /// The architecture.
    pub fn spec(&self) -> &NetSpec {
        &self.spec
    }

    /// Policy version: 0 before the first update, +1 per update.
    pub fn version(&self) -> u64 {
        self.version
    }

    /// Moves the version up to `version` (never down) without an update: a learner resumed
    /// from a checkpoint older than the last snapshot its previous incarnation published
    /// numbers its next snapshots above that one, so actors holding it adopt them.
    pub fn advance_version(&mut self, version: u64) {
        self.version = self.version.max(version);
    }

    /// Environment steps counted so far (see [`Self::add_env_steps`]).
    pub fn env_steps(&self) -> u64 {
        self.env_steps
    }

    /// Counts `n` more environment steps (the caller decides what counts, e.g. every received
    /// transition, used or dropped).
    pub fn add_env_steps(&mut self, n: u64) {
        self.env_steps = self.env_steps.saturating_add(n);
    }

    /// The observation normalizer.
    pub fn obs_normalizer(&self) -> &ObsNormalizer {
        &self.obs_norm
    }

    /// The reward scaler and its state.
    pub fn reward_scaler(&self) -> &RewardScaler {
        &self.reward_scaler
    }

    /// The current policy as a snapshot message under `header`.
    pub fn snapshot(&self, header: Header) -> Result<PolicySnapshot, LearnerError> {
        Ok(PolicySnapshot {
            header,
            version: self.version,
            spec: self.spec.clone(),
            weights: varmap_to_bytes(&self.policy_vars)?,
            obs_norm: self.obs_norm.state().clone(),
            env_steps: self.env_steps,
        })
    }

    /// One PPO update on `fragments` (see the module doc); `rewards[i]` is fragment i's
    /// composed reward, [steps * n_envs]; `progress` (0..=1) of the run sets the annealed
    /// learning rate. Bumps the version. On a shape error nothing changes.
    pub fn update(
        &mut self,
        fragments: &[RolloutFragment],
        rewards: &[Vec<f32>],
        progress: f64,
    ) -> Result<UpdateMetrics, LearnerError> {
        // One start for the whole update and, as a copy, for its prep phase.
        let mut whole = Lap::start();
        let mut clock = whole;
        let n = check_fragments(fragments, rewards, &self.spec)?;
        let mut obs_norm = self.obs_norm.clone();
        for f in fragments {
            obs_norm.update(&f.obs);
        }
        let mut scaler = self.reward_scaler.clone();
        let mut prep = BatchPrep {
            nets: &mut self.nets,
            adam: &self.adam,
            spec: &self.spec,
            cfg: &self.cfg,
            obs_norm: &obs_norm,
        };
        let batch = prep.build(fragments, rewards, n, &mut scaler)?;
        let (prep_s, prep_cpu_s) = clock.lap();
        let lr = self.cfg.learning_rate_at(progress);
        let bounds = self.cfg.log_std_bounds_at(progress);
        let mut metrics = self.optimize(&batch, lr, bounds)?;
        metrics.times.prep_s = prep_s;
        metrics.cpu_times.prep_s = prep_cpu_s;
        metrics.explained_variance = batch.explained_variance;
        self.obs_norm = obs_norm;
        self.reward_scaler = scaler;
        self.version += 1;
        (metrics.update_seconds, metrics.update_cpu_seconds) = whole.lap();
        Ok(metrics)
    }

    /// Step 5: the epochs of minibatch updates, on the optimizer's host copy of the weights,
    /// which reaches the variables once at the end (also when a step was refused); `bounds`
    /// are this update's floor and ceiling on log σ, if any.
    fn optimize(&mut self, b: &Batch, lr: f64, bounds: LogStdBounds) -> Result<UpdateMetrics, LearnerError> {
        let totals = self.epochs(b, lr, bounds);
        self.adam.write_vars()?;
        let EpochTotals { sums, steps, epochs, times, cpu_times, .. } = totals?;
        let mean = |s: f64| s / steps.max(1) as f64;
        Ok(UpdateMetrics {
            policy_loss: mean(sums[0]),
            value_loss: mean(sums[1]),
            entropy: mean(sums[2]),
            approx_kl: mean(sums[3]),
            clipfrac: mean(sums[4]),
            explained_variance: f64::NAN,
            learning_rate: lr,
            grad_norm: mean(sums[5]),
            samples: b.advantages.len(),
            epochs,
            update_seconds: 0.0,
            update_cpu_seconds: 0.0,
            times,
            cpu_times,
        })
    }

    /// The epochs' minibatch steps (see [`Self::optimize`]).
    fn epochs(&mut self, b: &Batch, lr: f64, bounds: LogStdBounds) -> Result<EpochTotals, LearnerError> {
        let nets = &mut self.nets;
        let n = b.advantages.len();
        let coefs = LossCoefs::from(&self.cfg);
        let ranges = minibatch_ranges(n, self.cfg.num_minibatches);
        // One shuffle stream per version: a resumed run shuffles as an uninterrupted one.
        let mut rng = ChaCha8Rng::seed_from_u64(self.cfg.seed);
        rng.set_stream(self.version);
        let mut tot = EpochTotals::default();
        let ad = self.spec.act_dim as usize;
        let (floor, ceiling) = (bounds.0.map(|f| f as f32), bounds.1.map(|c| c as f32));
        // Each epoch's laps start where the last one's ended (its CPU clock read once).
        let mut t = Lap::start();
        for epoch in 0..self.cfg.update_epochs {
            let perm = permutation(n, &mut rng);
            let mut adv = gather_rows(&b.advantages, 1, &perm);
            if self.cfg.norm_adv {
                for r in &ranges {
                    normalize_advantages(&mut adv[r.clone()]);
                }
            }
            let (act, logp) = (gather_rows(&b.actions, ad, &perm), gather_rows(&b.logp, 1, &perm));
            let (values, returns) = (gather_rows(&b.values, 1, &perm), gather_rows(&b.returns, 1, &perm));
            let mut epoch_kl = 0.0f64;
            tot.close_shuffle(&mut t);
            for (mb, r) in ranges.iter().enumerate() {
                // Both networks' forward pass on the host, then the Gaussian and the loss with
                // their gradients, then both backward passes.
                nets.load_rows(&b.obs, &perm[r.clone()]);
                let targets = Targets {
                    actions: &act[r.start * ad..r.end * ad],
                    old_logp: &logp[r.clone()],
                    advantages: &adv[r.clone()],
                    old_values: &values[r.clone()],
                    returns: &returns[r.clone()],
                };
                let parts = nets.loss(&self.adam, &targets, &coefs);
                tot.add(&mut t, |p| &mut p.forward_s);
                let nonfinite = |what| LearnerError::NonFinite {
                    what,
                    epoch,
                    minibatch: mb,
                };
                if !(parts.pg.is_finite() && parts.v.is_finite()) {
                    return Err(nonfinite("loss"));
                }
                let grads = nets.loss_backward(&self.adam, &targets, &parts, coefs.ent_coef);
                tot.add(&mut t, |p| &mut p.backward_s);
                let norm = match self.adam.step_host(grads, lr, self.cfg.max_grad_norm) {
                    Err(NetError::NonFiniteGradNorm { .. }) => {
                        return Err(nonfinite("gradient norm"))
                    }
                    other => other?,
                };
                nets.bound_log_std(&mut self.adam, floor, ceiling);
                tot.add(&mut t, |p| &mut p.optimizer_s);
                for (s, x) in tot.sums.iter_mut().zip([
                    parts.pg,
                    parts.v,
                    parts.entropy,
                    parts.approx_kl,
                    parts.clipfrac,
                ]) {
                    *s += f64::from(x);
                }
                tot.sums[5] += norm;
                epoch_kl += f64::from(parts.approx_kl);
                tot.steps += 1;
            }
            tot.end_epoch(&mut t);
            tot.epochs += 1;
            let kl = epoch_kl / ranges.len().max(1) as f64;
            if self.cfg.target_kl.is_some_and(|target| kl > target) {
                break;
            }
        }
        Ok(tot)
    }
}

/// What the epochs of one update add up: sums of the losses, entropy, KL, clip fraction and
/// gradient norm over the minibatch steps, the steps, the epochs run and the time spent.
#[derive(Debug, Default)]
struct EpochTotals {
    sums: [f64; 6],
    steps: usize,
    epochs: usize,
    times: UpdateTimes,
    cpu_times: UpdateTimes,
    /// The running epoch's wall seconds by phase.
    epoch: UpdateTimes,
}

impl EpochTotals {
    /// Adds the wall seconds of the lap `t` ends to the running epoch's phase `field` picks.
    fn add(&mut self, t: &mut Lap, field: impl Fn(&mut UpdateTimes) -> &mut f64) {
        *field(&mut self.epoch) += t.wall_lap();
    }

    /// Closes the running epoch's shuffle: its wall seconds (through the CPU clock's read,
    /// which [`Lap::lap`] takes first) into `times`, and the thread's CPU seconds since the
    /// previous epoch ended (or `t` started) into `cpu_times`, measured rather than split. A
    /// CPU clock read is a system call, where the scheduler likes to hand the core to a
    /// waiting actor; so a split by wall time would charge the short shuffle with those turns
    /// (a `perf` profile puts the shuffle at ~2 % of the learner; the split said ~20 %).
    fn close_shuffle(&mut self, t: &mut Lap) {
        let (wall, cpu) = t.lap();
        self.times.shuffle_s += wall;
        self.cpu_times.shuffle_s += cpu;
    }

    /// Closes the running epoch's minibatch steps: their wall seconds into `times`, and the
    /// thread's CPU seconds since the shuffle closed into `cpu_times`, split between the
    /// forward, backward and optimizer phases as their wall seconds are (the CPU clock is too
    /// dear to read per phase of every minibatch).
    fn end_epoch(&mut self, t: &mut Lap) {
        let (epoch, cpu) = (std::mem::take(&mut self.epoch), t.cpu_lap());
        self.times.add(&epoch);
        self.cpu_times.add_scaled(&epoch, cpu / epoch.total().max(1e-12));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `init_log_std` sets the policy's σ in the variables, the optimizer's copy and the
    /// published snapshot; out of range it is refused with the field's name.
    #[test]
    fn the_initial_log_std_reaches_the_published_policy() {
        let cfg = PpoConfig { init_log_std: -1.0, ..PpoConfig::default() };
        let spec = cfg.net_spec(23, 7);
        let ppo = Ppo::new(cfg, spec).unwrap();
        assert_eq!(ppo.nets.log_std(&ppo.adam), [-1.0f32; 7]);
        let snap = ppo.snapshot(Header::new("test", "learner", 0)).unwrap();
        let policy = trgail_nets::InferencePolicy::from_snapshot(&snap).unwrap();
        let log_std: Vec<f32> = policy.net().log_std().to_vec1().unwrap();
        assert_eq!(log_std, [-1.0f32; 7]);
        let bad = PpoConfig { init_log_std: 3.0, ..PpoConfig::default() };
        let spec = bad.net_spec(23, 7);
        let err = Ppo::new(bad, spec).unwrap_err().to_string();
        assert!(err.contains("init_log_std"), "{err}");
    }

    /// A shuffle that waits off the CPU (as the learner does when the scheduler hands its core
    /// to an actor at the CPU clock's system call) keeps its wall seconds but is charged no CPU
    /// seconds; the minibatch phases get the CPU they used.
    #[test]
    fn the_shuffle_is_charged_its_own_cpu_seconds_not_a_share_of_the_epochs() {
        let mut tot = EpochTotals::default();
        let mut t = Lap::start();
        std::thread::sleep(std::time::Duration::from_millis(40));
        tot.close_shuffle(&mut t);
        crate::clock::busy_for_cpu_s(0.02);
        tot.add(&mut t, |p| &mut p.forward_s);
        tot.end_epoch(&mut t);
        let (wall, cpu) = (tot.times, tot.cpu_times);
        assert!(wall.shuffle_s >= 0.04, "{wall:?}");
        assert!(cpu.shuffle_s < 0.01, "{cpu:?}");
        assert!(cpu.forward_s >= 0.02 && cpu.forward_s <= wall.forward_s + 1e-3, "{cpu:?} {wall:?}");
    }
}
