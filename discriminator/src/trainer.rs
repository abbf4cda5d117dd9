//! [`Discriminator`]: the trainable GAIL discriminator and its data.

use candle_core::{DType, Device, Tensor};
use candle_nn::{AdamW, Optimizer, ParamsAdamW, VarMap};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use trgail_proto::nets::{ObsNormalizer, DEFAULT_OBS_CLIP};

use crate::buffer::Transitions;
use crate::error::DiscError;
use crate::net::DiscriminatorNet;

/// Hyper-parameters of the discriminator.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DiscConfig {
    /// Observation width (23 for the arm task).
    pub obs_dim: usize,
    /// Lower action bound per dimension (actions are clipped to it); its length is the action
    /// width (7 for the arm task).
    pub act_low: Vec<f32>,
    /// Upper action bound per dimension.
    pub act_high: Vec<f32>,
    /// AdamW learning rate (no weight decay).
    pub lr: f64,
    /// Rows per training step: half expert, half agent.
    pub batch: usize,
    /// Hidden widths.
    pub hidden: Vec<usize>,
    /// Weight of the zero-centred gradient penalty `E‖∂logit/∂x‖²` on expert rows (0 = off).
    pub grad_penalty: f64,
    /// Weight of the Bernoulli entropy of D, subtracted from the loss (0 = off).
    pub entropy_bonus: f64,
    /// Most recent agent transitions kept.
    pub agent_replay: usize,
    /// Observation clip after normalization.
    pub obs_clip: f32,
    /// Seed of initialisation and batch sampling.
    pub seed: u64,
}

impl Default for DiscConfig {
    fn default() -> Self {
        Self {
            obs_dim: 23,
            act_low: vec![-1.0; 7],
            act_high: vec![1.0; 7],
            lr: 3e-4,
            batch: 256,
            hidden: vec![64, 64],
            grad_penalty: 0.0,
            entropy_bonus: 0.0,
            agent_replay: 100_000,
            obs_clip: DEFAULT_OBS_CLIP,
            seed: 0,
        }
    }
}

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
    varmap: VarMap,
    net: DiscriminatorNet,
    obs_norm: ObsNormalizer,
    opt: AdamW,
    expert: Transitions,
    agent: Transitions,
    rng: ChaCha8Rng,
    version: u64,
    cfg: DiscConfig,
}

/// `softplus(x) = log(1 + eˣ)`, stably: `relu(x) + log(1 + e^{−|x|})`.
fn softplus(x: &Tensor) -> candle_core::Result<Tensor> {
    x.relu()? + (x.abs()?.neg()?.exp()? + 1.0)?.log()?
}

impl Discriminator {
    /// A freshly initialised discriminator.
    pub fn new(cfg: DiscConfig) -> Result<Self, DiscError> {
        if cfg.batch < 2 || cfg.lr.is_nan() || cfg.lr <= 0.0 || cfg.grad_penalty < 0.0 || cfg.entropy_bonus < 0.0 {
            return Err(DiscError::Config(format!(
                "batch {} (≥ 2), lr {}, grad_penalty {}, entropy_bonus {} (≥ 0)",
                cfg.batch, cfg.lr, cfg.grad_penalty, cfg.entropy_bonus
            )));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
        let mut varmap = VarMap::new();
        let net = DiscriminatorNet::init(
            &mut varmap,
            cfg.obs_dim,
            cfg.act_low.clone(),
            cfg.act_high.clone(),
            &cfg.hidden,
            &mut rng,
        )?;
        let opt = AdamW::new(
            varmap.all_vars(),
            ParamsAdamW {
                lr: cfg.lr,
                weight_decay: 0.0,
                ..Default::default()
            },
        )?;
        let act_dim = net.act_dim();
        Ok(Self {
            obs_norm: ObsNormalizer::new(cfg.obs_dim, cfg.obs_clip),
            expert: Transitions::new(cfg.obs_dim, act_dim, None),
            agent: Transitions::new(cfg.obs_dim, act_dim, Some(cfg.agent_replay)),
            varmap,
            net,
            opt,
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

    /// Adds expert rows (kept for good) and merges their obs into the normalizer.
    pub fn add_expert(&mut self, obs: &[f32], act: &[f32]) -> Result<(), DiscError> {
        self.rows(obs, act)?;
        self.obs_norm.update(obs);
        self.expert.push(obs, act);
        Ok(())
    }

    /// Adds agent rows (only the last `agent_replay` are kept) and merges their obs into the
    /// normalizer.
    pub fn add_agent(&mut self, obs: &[f32], act: &[f32]) -> Result<(), DiscError> {
        self.rows(obs, act)?;
        self.obs_norm.update(obs);
        self.agent.push(obs, act);
        Ok(())
    }

    /// One AdamW step on a balanced batch (half expert, label 1; half agent, label 0) of BCE on
    /// logits, minus the entropy bonus, plus the gradient penalty. Bumps [`Self::version`].
    pub fn train_step(&mut self) -> Result<Metrics, DiscError> {
        if self.expert.is_empty() {
            return Err(DiscError::Empty("expert"));
        }
        if self.agent.is_empty() {
            return Err(DiscError::Empty("agent"));
        }
        let half = self.cfg.batch / 2;
        let (mut obs, mut act) = (Vec::new(), Vec::new());
        self.expert.sample_into(half, &mut self.rng, &mut obs, &mut act);
        self.agent.sample_into(half, &mut self.rng, &mut obs, &mut act);
        let n = 2 * half;
        let x = self.net.input(&self.obs_norm.normalized(&obs), &act, n)?;
        let labels: Vec<f32> = (0..n).map(|i| if i < half { 1.0 } else { 0.0 }).collect();
        let y = Tensor::from_vec(labels, n, &Device::Cpu)?;

        let (logits, input_grad) = if self.cfg.grad_penalty > 0.0 {
            let (l, g) = self.net.forward_with_input_grad(&x)?;
            (l, Some(g))
        } else {
            (self.net.forward(&x)?, None)
        };
        // BCE with logits: softplus(l) − y·l.
        let bce = (softplus(&logits)? - (&logits * &y)?)?.mean_all()?;
        let mut loss = bce;
        if self.cfg.entropy_bonus > 0.0 {
            // Bernoulli entropy of σ(l): softplus(l) − l·σ(l).
            let p = candle_nn::ops::sigmoid(&logits)?;
            let ent = (softplus(&logits)? - (&logits * &p)?)?.mean_all()?;
            loss = (loss - (ent * self.cfg.entropy_bonus)?)?;
        }
        if let Some(g) = input_grad {
            let gp = g.narrow(0, 0, half)?.sqr()?.sum(1)?.mean_all()?;
            loss = (loss + (gp * self.cfg.grad_penalty)?)?;
        }
        self.opt.backward_step(&loss)?;
        self.version += 1;

        let l: Vec<f32> = logits.to_vec1()?;
        let (le, la) = l.split_at(half);
        let sig = |v: f32| 1.0 / (1.0 + (-v).exp());
        let frac = |xs: &[f32], f: &dyn Fn(f32) -> bool| {
            xs.iter().filter(|&&v| f(v)).count() as f32 / xs.len().max(1) as f32
        };
        let mean_d = |xs: &[f32]| xs.iter().map(|&v| sig(v)).sum::<f32>() / xs.len().max(1) as f32;
        let m = Metrics {
            loss: loss.to_scalar::<f32>()?,
            acc_expert: frac(le, &|v| v > 0.0),
            acc_agent: frac(la, &|v| v < 0.0),
            d_expert: mean_d(le),
            d_agent: mean_d(la),
        };
        tracing::debug!(?m, version = self.version, "discriminator step");
        Ok(m)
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
