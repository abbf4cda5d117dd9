//! [`Discriminator`]: the trainable GAIL discriminator and its data.

use candle_core::DType;
use candle_nn::VarMap;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};
use trgail_nets::{disc_layer_dims, disc_tensors, varmap_to_bytes, Adam, ObsNormalizer};
use trgail_proto::{DiscriminatorSnapshot, Header};

use crate::agent_noise::AgentNoise;
use crate::buffer::Transitions;
use crate::config::DiscConfig;
use crate::coverage::GoalCoverage;
use crate::error::DiscError;
use crate::host_step::{HostStep, LossTerms};
use crate::net::DiscriminatorNet;

/// Adam ε of the discriminator (torch's and candle's default).
pub const DISC_ADAM_EPS: f64 = 1e-8;

/// What one training step measured on its batch (before the update).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// The total loss (BCE − entropy bonus + gradient penalty).
    pub loss: f32,
    /// Fraction of expert rows with D > 0.5.
    pub acc_expert: f32,
    /// Fraction of agent rows with D < 0.5.
    pub acc_agent: f32,
    /// Mean D on expert rows.
    pub d_expert: f32,
    /// Mean D on agent rows.
    pub d_agent: f32,
}

/// The GAIL discriminator: net, normalizer, optimizer and data.
pub struct Discriminator {
    pub(crate) varmap: VarMap,
    net: DiscriminatorNet,
    pub(crate) obs_norm: ObsNormalizer,
    pub(crate) adam: Adam,
    /// The training step's passes, on `adam`'s host copy of the weights.
    host: HostStep,
    expert: Transitions,
    agent: Transitions,
    /// Rows of the agent's episodes that achieved the task (`success_share`).
    successes: Transitions,
    /// How much of the goal square `successes` covers (`success_cells`).
    coverage: GoalCoverage,
    /// The agent's sampling scale, for `expert_noise`.
    agent_noise: AgentNoise,
    /// Draws the training batches; checkpoints save its exact position.
    pub(crate) rng: ChaCha8Rng,
    pub(crate) version: u64,
    cfg: DiscConfig,
}

/// Which data set rows go to.
#[derive(Debug, Clone, Copy)]
enum Set {
    Expert,
    Agent,
    Success,
}

impl Discriminator {
    /// A freshly initialised discriminator (the config is checked with
    /// [`DiscConfig::validate`] as its net is built, [`DiscriminatorNet::new`]).
    pub fn new(cfg: DiscConfig) -> Result<Self, DiscError> {
        let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
        let mut varmap = VarMap::new();
        let net = DiscriminatorNet::init(&mut varmap, &cfg, &mut rng)?;
        let vars: Vec<_> = {
            let data = varmap.data().lock().unwrap_or_else(|e| e.into_inner());
            data.iter().map(|(k, v)| (k.clone(), v.clone())).collect()
        };
        let adam = Adam::new(vars, DISC_ADAM_EPS)?;
        let (act_dim, in_dim) = (net.act_dim(), net.in_dim());
        let host = HostStep::new(
            &disc_layer_dims(in_dim, &cfg.settings.hidden),
            &disc_tensors(in_dim, &cfg.settings.hidden),
            &adam,
        )?;
        Ok(Self {
            obs_norm: ObsNormalizer::new(cfg.obs_dim, cfg.settings.obs_clip),
            expert: Transitions::new(cfg.obs_dim, act_dim, None),
            agent: Transitions::new(cfg.obs_dim, act_dim, Some(cfg.settings.agent_replay)),
            successes: Transitions::new(cfg.obs_dim, act_dim, Some(cfg.settings.success_replay)),
            coverage: GoalCoverage::new(
                cfg.settings.success_cells,
                cfg.settings.success_goal,
                cfg.settings.success_replay,
            ),
            agent_noise: AgentNoise::default(),
            varmap,
            net,
            adam,
            host,
            rng,
            version: 0,
            cfg,
        })
    }

    /// Rows in `obs`/`act`, or an error if they are not `n` whole rows each.
    fn rows(&self, obs: &[f32], act: &[f32]) -> Result<usize, DiscError> {
        let (od, ad) = (self.net.obs_dim(), self.net.act_dim());
        let n = obs.len() / od;
        if obs.len() != n * od || act.len() != n * ad {
            return Err(DiscError::Shape {
                obs_len: obs.len(),
                act_len: act.len(),
                obs_dim: od,
                act_dim: ad,
            });
        }
        Ok(n)
    }

    /// Checks `obs`/`act` (whole rows, finite obs; actions may hold anything, they are
    /// clipped), then adds them to `set`, merging the obs into the normalizer if `merge`.
    fn add(&mut self, set: Set, obs: &[f32], act: &[f32], merge: bool) -> Result<(), DiscError> {
        let rows = self.rows(obs, act)?;
        if let Some((index, &value)) = obs.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(DiscError::NonFinite { index, value });
        }
        if merge {
            self.obs_norm.update(obs);
        }
        match set {
            Set::Expert => self.expert.push(obs, act),
            Set::Agent => {
                self.coverage.observe(obs, self.cfg.obs_dim);
                self.agent.push(obs, act);
            }
            Set::Success => {
                self.coverage.add_episode(obs.get(..self.cfg.obs_dim).unwrap_or_default(), rows);
                self.successes.push(obs, act);
            }
        }
        Ok(())
    }

    /// Adds expert rows (kept for good) and merges their obs into the normalizer. Refused
    /// (nothing added) unless both are whole rows and every obs is finite.
    pub fn add_expert(&mut self, obs: &[f32], act: &[f32]) -> Result<(), DiscError> {
        self.add(Set::Expert, obs, act, true)
    }

    /// Adds agent rows (only the last `agent_replay` are kept) and merges their obs into the
    /// normalizer. Refused like [`Self::add_expert`].
    pub fn add_agent(&mut self, obs: &[f32], act: &[f32]) -> Result<(), DiscError> {
        self.add(Set::Agent, obs, act, true)
    }

    /// Adds the rows of one agent episode that achieved the task (in order: its first row's
    /// goal places it for `success_cells`) to the set that
    /// `success_share` draws from (only the last `success_replay` rows are kept), without
    /// touching the normalizer: they are agent rows, already merged by [`Self::add_agent`].
    /// Refused like [`Self::add_expert`].
    pub fn add_success(&mut self, obs: &[f32], act: &[f32]) -> Result<(), DiscError> {
        self.add(Set::Success, obs, act, false)
    }

    /// Rows of successful agent episodes held.
    pub fn success_len(&self) -> usize {
        self.successes.len()
    }

    /// Share of the goal square the held successful episodes cover (1 while `success_cells`
    /// is 0); `success_share` is scaled by it.
    pub fn success_coverage(&self) -> f64 {
        self.coverage.fraction()
    }

    /// How many of the expert half's `half` rows come from the successful agent episodes: the
    /// episodes join the demonstrations, so their share is their part of the two sets' rows,
    /// capped at `success_share` times their coverage of the goal square; rounded, and never
    /// all of them.
    fn success_rows_of(&self, half: usize) -> usize {
        let (own, demos) = (self.successes.len() as f64, self.expert.len() as f64);
        if own == 0.0 {
            return 0;
        }
        let cap = self.cfg.settings.success_share * self.coverage.fraction();
        let share = (own / (own + demos)).min(cap);
        ((half as f64 * share).round() as usize).min(half.saturating_sub(1))
    }

    /// Folds the log-probabilities of agent actions (a fragment's `logp`) into the estimate
    /// of the agent's sampling σ that `expert_noise` scales ([`Self::agent_sigma`]).
    pub fn observe_agent_log_prob(&mut self, logp: &[f32]) {
        self.agent_noise.observe(logp, self.net.act_dim());
    }

    /// The agent policy's geometric-mean action σ as estimated from the log-probabilities
    /// seen so far (`None` before any).
    pub fn agent_sigma(&self) -> Option<f64> {
        self.agent_noise.sigma()
    }

    /// [`Self::add_expert`] without touching the normalizer: for rows whose obs the
    /// normalizer already holds, such as demonstrations re-sent to a discriminator restored
    /// from a checkpoint.
    pub fn add_expert_without_norm(&mut self, obs: &[f32], act: &[f32]) -> Result<(), DiscError> {
        self.add(Set::Expert, obs, act, false)
    }

    /// [`Self::add_agent`] without touching the normalizer (see
    /// [`Self::add_expert_without_norm`]).
    pub fn add_agent_without_norm(&mut self, obs: &[f32], act: &[f32]) -> Result<(), DiscError> {
        self.add(Set::Agent, obs, act, false)
    }

    /// [`Self::train_step_at`] the settings' `lr`.
    pub fn train_step(&mut self) -> Result<Metrics, DiscError> {
        self.train_step_at(self.cfg.settings.lr)
    }

    /// One Adam step at learning rate `lr` (gradient norm clipped to `max_grad_norm`) on a
    /// balanced batch (half expert, label `1 − label_smoothing`, drawn from the demonstrations
    /// and the agent's successful episodes as one set, the latter's share capped at
    /// `success_share`; half agent, label 0) of
    /// BCE on logits, minus the entropy bonus, plus the gradient penalty. With `expert_noise` > 0
    /// and an agent σ estimate, the expert rows' actions first get fresh Gaussian noise of
    /// `expert_noise · σ̄` per value. Bumps
    /// [`Self::version`]. A non-finite gradient is refused ([`DiscError::Net`]) with the
    /// weights and moments unchanged.
    pub fn train_step_at(&mut self, lr: f64) -> Result<Metrics, DiscError> {
        if self.expert.is_empty() {
            return Err(DiscError::Empty("expert"));
        }
        if self.agent.is_empty() {
            return Err(DiscError::Empty("agent"));
        }
        let half = self.cfg.settings.batch / 2;
        let (mut obs, mut act) = (Vec::new(), Vec::new());
        let own = self.success_rows_of(half);
        self.expert
            .sample_into(half - own, &mut self.rng, &mut obs, &mut act);
        self.successes
            .sample_into(own, &mut self.rng, &mut obs, &mut act);
        self.perturb_expert_actions(&mut act);
        self.agent
            .sample_into(half, &mut self.rng, &mut obs, &mut act);
        let n = 2 * half;
        let x = self.net.input_rows(&self.obs_norm.normalized(&obs), &act, n);
        let s = &self.cfg.settings;
        let terms = LossTerms {
            rows: n,
            half,
            expert_label: (1.0 - s.label_smoothing) as f32,
            entropy_bonus: s.entropy_bonus,
            grad_penalty: s.grad_penalty,
        };
        let (loss, l) = self.host.loss(&self.adam, &x, &terms);
        self.adam.step_host(self.host.grads(), lr, s.max_grad_norm)?;
        self.adam.write_vars()?;
        self.version += 1;

        let (le, la) = l.split_at(half);
        let sig = |v: f32| 1.0 / (1.0 + (-v).exp());
        let frac = |xs: &[f32], f: &dyn Fn(f32) -> bool| {
            xs.iter().filter(|&&v| f(v)).count() as f32 / xs.len().max(1) as f32
        };
        let mean_d = |xs: &[f32]| xs.iter().map(|&v| sig(v)).sum::<f32>() / xs.len().max(1) as f32;
        let m = Metrics {
            loss,
            acc_expert: frac(le, &|v| v > 0.0),
            acc_agent: frac(la, &|v| v < 0.0),
            d_expert: mean_d(le),
            d_agent: mean_d(la),
        };
        tracing::debug!(?m, version = self.version, "discriminator step");
        Ok(m)
    }

    /// Adds `expert_noise · σ̄` Gaussian noise to every value of `act` (the expert half of a
    /// batch), drawn from the batch sampler's rng; nothing while off or before any agent σ
    /// estimate.
    fn perturb_expert_actions(&mut self, act: &mut [f32]) {
        let scale = self.cfg.settings.expert_noise;
        let Some(sigma) = self.agent_noise.sigma().filter(|_| scale > 0.0) else {
            return;
        };
        let std = (scale * sigma) as f32;
        for a in act.iter_mut() {
            *a += std * self.rng.sample::<f32, _>(StandardNormal);
        }
    }

    /// Logits of D for raw `obs` [n, obs_dim] and `act` [n, act_dim] (actions clipped).
    pub fn logits(&self, obs: &[f32], act: &[f32]) -> Result<Vec<f32>, DiscError> {
        let n = self.rows(obs, act)?;
        if n == 0 {
            return Ok(Vec::new());
        }
        let x = self.net.input(&self.obs_norm.normalized(obs), act, n)?;
        Ok(self.net.forward(&x)?.to_dtype(DType::F32)?.to_vec1()?)
    }

    /// D(s, a) = σ(logit) for a batch.
    pub fn prob(&self, obs: &[f32], act: &[f32]) -> Result<Vec<f32>, DiscError> {
        Ok(self
            .logits(obs, act)?
            .into_iter()
            .map(|l| 1.0 / (1.0 + (-l).exp()))
            .collect())
    }

    /// The current network as a [`DiscriminatorSnapshot`] stamped with `header`: version,
    /// widths, safetensors bytes of every `disc.*` variable, the normalizer state and the action
    /// range. Load it with [`DiscScorer::from_snapshot`](trgail_nets::DiscScorer).
    pub fn snapshot(&self, header: Header) -> Result<DiscriminatorSnapshot, DiscError> {
        let narrow = |what: &str, v: usize| {
            u32::try_from(v).map_err(|_| DiscError::Config(format!("{what} {v} exceeds u32")))
        };
        Ok(DiscriminatorSnapshot {
            header,
            version: self.version,
            obs_dim: narrow("obs_dim", self.net.obs_dim())?,
            act_dim: narrow("act_dim", self.net.act_dim())?,
            hidden: self
                .cfg
                .settings
                .hidden
                .iter()
                .map(|&h| narrow("hidden width", h))
                .collect::<Result<_, _>>()?,
            weights: varmap_to_bytes(&self.varmap)?,
            obs_norm: self.obs_norm.state().clone(),
            act_low: self.cfg.act_low.clone(),
            act_high: self.cfg.act_high.clone(),
        })
    }

    /// Training steps taken so far.
    pub fn version(&self) -> u64 {
        self.version
    }

    /// The configuration.
    pub fn config(&self) -> &DiscConfig {
        &self.cfg
    }

    /// The observation normalizer (fed by expert and agent obs).
    pub fn obs_norm(&self) -> &ObsNormalizer {
        &self.obs_norm
    }

    /// The variables (`disc.*`), e.g. for `varmap_to_bytes`.
    pub fn varmap(&self) -> &VarMap {
        &self.varmap
    }

    /// The optimizer (its step count equals [`Self::version`]).
    pub fn optimizer(&self) -> &Adam {
        &self.adam
    }

    /// The network.
    pub fn net(&self) -> &DiscriminatorNet {
        &self.net
    }

    /// Expert rows held.
    pub fn expert_len(&self) -> usize {
        self.expert.len()
    }

    /// Agent rows held (at most `agent_replay`).
    pub fn agent_len(&self) -> usize {
        self.agent.len()
    }
}
