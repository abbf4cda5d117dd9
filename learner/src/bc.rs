//! Behaviour cloning ([`Bc`]): maximum likelihood of expert actions under the learner's own
//! Gaussian policy, the paper's BC baseline and the pretraining phase of BC+PPO.
//!
//! ```text
//! Bc::new:   demo obs ─► ppo.obs_norm.update (once)      targets = expert actions (clipped to [−1, 1])
//! Bc::train: minibatch (seeded shuffle) ─► ppo.obs_norm.normalize ─► PolicyNet::mean
//!            loss = mean_b −log N(a_b; mean_b, diag(exp(log_std))²)
//!            ─► backward ─► BC's own Adam over the policy variables (global-norm clip)
//!            ─► log_std clamped to ≥ min_log_std ─► ppo.version += 1
//! ```
//!
//! The policy is trained in place in the [`Ppo`]'s variables, so [`Ppo::snapshot`] publishes it
//! and a following [`Ppo::update`] continues from it (BC+PPO). Only the policy's variables
//! move; the value network and PPO's optimizer moments are untouched.
//!
//! Both optimizers keep a host copy of the values they update, so after a BC call PPO's Adam
//! re-reads the policy's values (`Adam::reload_values`: its moments and step count stay), and before one BC's Adam
//! does the same: interleaving BC calls and PPO updates never reverts either's work.

use std::time::Instant;

use candle_core::{Device, Tensor, TensorId, Var};
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use trgail_nets::{gaussian_log_prob, NetError};
use trgail_proto::POLICY_PREFIX;

use crate::error::LearnerError;
use crate::ppo::Ppo;
use trgail_nets::Adam;

/// Rows per chunk of [`Bc::evaluate`].
const EVAL_CHUNK: usize = 4096;

/// BC hyper-parameters. Every field has a default; in a TOML or JSON file, unknown keys are
/// an error.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BcConfig {
    /// Minibatch steps in all (the sum over [`Bc::train`] calls).
    pub steps: usize,
    /// Rows per minibatch (all rows when the demonstrations have fewer).
    pub batch: usize,
    /// Adam learning rate (constant).
    pub lr: f64,
    /// Clip the global gradient norm of the policy's variables to this.
    pub max_grad_norm: f64,
    /// Seed of the minibatch shuffles.
    pub seed: u64,
    /// Also clip the expert actions to `[-1, 1]` before fitting. Off by default: the trainer
    /// already clips them to the task's own control range (±2 for Pusher and Striker, ±10/±15
    /// for Thrower), which is what the environment applies.
    pub clip_actions: bool,
    /// Lower bound on every `log_std` entry, applied after each step.
    ///
    /// The likelihood of a state-independent Gaussian grows without bound as `log_std`
    /// shrinks once the mean fits the targets (a tiny or deterministic dataset), and the
    /// policy would collapse to `log_std → −∞` (no exploration for PPO afterwards, huge
    /// gradients). The default −5 (σ ≈ 0.0067) is far below any useful exploration noise and
    /// only stops that collapse; BC+PPO may want a larger bound.
    pub min_log_std: f64,
}

impl Default for BcConfig {
    fn default() -> Self {
        Self {
            steps: 2000,
            batch: 256,
            lr: 1e-3,
            max_grad_norm: 1.0,
            seed: 1,
            clip_actions: false,
            min_log_std: -5.0,
        }
    }
}

impl BcConfig {
    /// Checks the ranges: `batch >= 1`; `lr` and `max_grad_norm` finite and > 0;
    /// `min_log_std` finite. Fields are named `bc.*` in errors.
    pub fn validate(&self) -> Result<(), LearnerError> {
        let bad = |field: &'static str, reason: &str| {
            Err(LearnerError::Config {
                field,
                reason: reason.to_string(),
            })
        };
        if self.batch == 0 {
            return bad("bc.batch", "must be at least 1");
        }
        if !(self.lr.is_finite() && self.lr > 0.0) {
            return bad("bc.lr", "must be finite and > 0");
        }
        if !(self.max_grad_norm.is_finite() && self.max_grad_norm > 0.0) {
            return bad("bc.max_grad_norm", "must be finite and > 0");
        }
        if !self.min_log_std.is_finite() {
            return bad("bc.min_log_std", "must be finite");
        }
        Ok(())
    }
}

/// What one [`Bc::train`] call did (or what [`Bc::evaluate`] measured).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct BcMetrics {
    /// Minibatch steps run by this call (0 for [`Bc::evaluate`]).
    pub steps: usize,
    /// Mean negative log-likelihood of the targets, per row (summed over action dimensions),
    /// on the last step's minibatch before its update; NaN (JSON null) when no step ran.
    pub nll: f64,
    /// Mean squared error of the policy's mean action against the targets, per element (over
    /// rows and action dimensions), on the last step's minibatch before its update; NaN
    /// (JSON null) when no step ran.
    pub mse: f64,
    /// Mean of the `log_std` entries after the call.
    pub log_std_mean: f64,
    /// Wall time of the call.
    pub seconds: f64,
}

/// Behaviour cloning of demonstrations into a [`Ppo`]'s policy (see the module doc).
pub struct Bc {
    cfg: BcConfig,
    obs_dim: usize,
    act_dim: usize,
    /// obs: [rows, obs_dim] f32, raw.
    obs: Vec<f32>,
    /// targets: [rows, act_dim] f32, the expert actions (clipped with `clip_actions`).
    targets: Vec<f32>,
    adam: Adam,
    /// The policy's `log_std` variable, for the clamp.
    log_std: Var,
    /// (name, tensor id) of the policy variables of the learner this was built for, sorted.
    var_ids: Vec<(String, TensorId)>,
    rng: ChaCha8Rng,
    /// The current shuffle of row indices and the position in it.
    order: Vec<usize>,
    cursor: usize,
    done: usize,
}

impl std::fmt::Debug for Bc {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Bc")
            .field("cfg", &self.cfg)
            .field("rows", &self.rows())
            .field("done", &self.done)
            .finish_non_exhaustive()
    }
}

impl Bc {
    /// Takes the demonstrations and prepares training of `ppo`'s policy.
    ///
    /// - obs: [rows, obs_dim] f32, raw observations (flattened rows);
    /// - act: [rows, act_dim] f32, the expert's (unclipped) actions.
    ///
    /// The widths are `ppo.spec()`'s. Merges the observations into `ppo`'s observation
    /// normalizer, once, here: the policy is trained on what the normalizer its snapshots
    /// carry produces. Fails on an invalid config, empty demonstrations, lengths that do not
    /// make whole rows of those widths or disagree on the row count, or a NaN or infinite
    /// value; then `ppo` is unchanged.
    pub fn new(cfg: BcConfig, ppo: &mut Ppo, obs: &[f32], act: &[f32]) -> Result<Bc, LearnerError> {
        cfg.validate()?;
        let (obs_dim, act_dim) = (ppo.spec.obs_dim as usize, ppo.spec.act_dim as usize);
        let rows = check_demos(obs, act, obs_dim, act_dim)?;
        let mut targets = act.to_vec();
        if cfg.clip_actions {
            targets.iter_mut().for_each(|a| *a = a.clamp(-1.0, 1.0));
        }

        let vars = policy_vars(ppo);
        let var_ids = ids(&vars);
        let log_std_name = format!("{POLICY_PREFIX}.log_std");
        let log_std = vars
            .iter()
            .find(|(name, _)| *name == log_std_name)
            .map(|(_, v)| v.clone())
            .ok_or_else(|| LearnerError::Bc {
                reason: format!("the policy has no variable {log_std_name}"),
            })?;
        let adam = Adam::new(vars, ppo.cfg.adam_eps)?;

        ppo.obs_norm.update(obs);
        let rng = ChaCha8Rng::seed_from_u64(cfg.seed);
        Ok(Self {
            cfg,
            obs_dim,
            act_dim,
            obs: obs.to_vec(),
            targets,
            adam,
            log_std,
            var_ids,
            rng,
            order: (0..rows).collect(),
            // At the end: the first step shuffles.
            cursor: rows,
            done: 0,
        })
    }

    /// Runs `min(steps, remaining)` minibatch steps of maximum likelihood of the targets under
    /// `ppo`'s Gaussian policy (the mean network and the state-independent `log_std` both
    /// train), with BC's own Adam over the policy's variables only, then clamps `log_std` to
    /// at least [`BcConfig::min_log_std`]. Minibatches are drawn without replacement from a
    /// seeded shuffle, reshuffled when it runs out. Observations are normalized by
    /// `ppo`'s current normalizer, which BC does not update.
    ///
    /// Bumps `ppo`'s version by 1 when at least one step ran (so each published snapshot
    /// differs); a call with nothing left to do changes nothing and reports NaN losses.
    ///
    /// `ppo` must be the learner this was built with ([`LearnerError::Bc`] otherwise). If a
    /// loss or gradient turns non-finite the call stops with [`LearnerError::NonFinite`]
    /// (`minibatch` = the step within the call); the policy keeps the steps before it, and
    /// those count in [`Self::done`] and the version.
    pub fn train(&mut self, ppo: &mut Ppo, steps: usize) -> Result<BcMetrics, LearnerError> {
        let start = Instant::now();
        self.check_learner(ppo)?;
        let steps = steps.min(self.total() - self.done);
        if steps == 0 {
            return Ok(BcMetrics {
                steps: 0,
                nll: f64::NAN,
                mse: f64::NAN,
                log_std_mean: self.log_std_mean()?,
                seconds: start.elapsed().as_secs_f64(),
            });
        }
        // PPO (or anyone) may have moved the policy since the last call.
        self.adam.reload_values()?;
        let mut ran = 0usize;
        let mut last = (f64::NAN, f64::NAN);
        let result = (|| {
            for step in 0..steps {
                last = self.step(ppo, step)?;
                ran += 1;
                self.done += 1;
            }
            Ok::<_, LearnerError>(())
        })();
        if ran > 0 {
            // PPO's Adam must continue from the cloned values, not its stale copy.
            ppo.adam.reload_values()?;
            ppo.version += 1;
        }
        result?;
        Ok(BcMetrics {
            steps: ran,
            nll: last.0,
            mse: last.1,
            log_std_mean: self.log_std_mean()?,
            seconds: start.elapsed().as_secs_f64(),
        })
    }

    /// The current policy's mean negative log-likelihood and mean-action MSE over all the
    /// demonstrations (as [`BcMetrics::nll`] and [`BcMetrics::mse`] define them), normalized
    /// by `ppo`'s current normalizer; changes nothing. `steps` is 0.
    pub fn evaluate(&self, ppo: &Ppo) -> Result<BcMetrics, LearnerError> {
        let start = Instant::now();
        self.check_learner(ppo)?;
        let (od, ad) = (self.obs_dim, self.act_dim);
        let (mut nll, mut sq) = (0.0f64, 0.0f64);
        let rows = self.rows();
        for first in (0..rows).step_by(EVAL_CHUNK) {
            let n = EVAL_CHUNK.min(rows - first);
            let obs = ppo
                .obs_norm
                .normalized(&self.obs[first * od..(first + n) * od]);
            let act = self.targets[first * ad..(first + n) * ad].to_vec();
            let (chunk_nll, chunk_mse) = forward(ppo, obs, act, n, od, ad)
                .and_then(|(loss, mse)| Ok((scalar(&loss)?, scalar(&mse)?)))
                .map_err(LearnerError::candle("evaluating the BC loss"))?;
            nll += chunk_nll * n as f64;
            sq += chunk_mse * n as f64;
        }
        Ok(BcMetrics {
            steps: 0,
            nll: nll / rows as f64,
            mse: sq / rows as f64,
            log_std_mean: self.log_std_mean()?,
            seconds: start.elapsed().as_secs_f64(),
        })
    }

    /// Steps done so far.
    pub fn done(&self) -> usize {
        self.done
    }

    /// Steps configured ([`BcConfig::steps`]).
    pub fn total(&self) -> usize {
        self.cfg.steps
    }

    /// Whether every configured step has run.
    pub fn finished(&self) -> bool {
        self.done >= self.cfg.steps
    }

    /// Demonstration rows.
    pub fn rows(&self) -> usize {
        self.targets.len() / self.act_dim.max(1)
    }

    /// The configuration.
    pub fn config(&self) -> &BcConfig {
        &self.cfg
    }

    /// One minibatch step; returns the minibatch's (nll, mse) before the update.
    fn step(&mut self, ppo: &Ppo, step: usize) -> Result<(f64, f64), LearnerError> {
        let (od, ad) = (self.obs_dim, self.act_dim);
        let rows = self.rows();
        let b = self.cfg.batch.min(rows);
        if self.cursor + b > rows {
            self.order.shuffle(&mut self.rng);
            self.cursor = 0;
        }
        let idx = &self.order[self.cursor..self.cursor + b];
        self.cursor += b;
        let mut obs = Vec::with_capacity(b * od);
        let mut act = Vec::with_capacity(b * ad);
        for &i in idx {
            obs.extend_from_slice(&self.obs[i * od..(i + 1) * od]);
            act.extend_from_slice(&self.targets[i * ad..(i + 1) * ad]);
        }
        let obs = ppo.obs_norm.normalized(&obs);

        let (loss, mse) = forward(ppo, obs, act, b, od, ad)
            .map_err(LearnerError::candle("computing the BC loss"))?;
        let (nll, mse) = (|| Ok((scalar(&loss)?, scalar(&mse)?)))()
            .map_err(LearnerError::candle("reading the BC loss"))?;
        let nonfinite = |what| LearnerError::NonFinite {
            what,
            epoch: 0,
            minibatch: step,
        };
        if !nll.is_finite() {
            return Err(nonfinite("BC loss"));
        }
        let grads = loss
            .backward()
            .map_err(LearnerError::candle("backpropagating the BC loss"))?;
        match self.adam.step(&grads, self.cfg.lr, self.cfg.max_grad_norm) {
            Err(NetError::NonFiniteGradNorm { .. }) => return Err(nonfinite("BC gradient norm")),
            other => other?,
        };
        self.clamp_log_std()?;
        Ok((nll, mse))
    }

    /// Raises `log_std` entries below the bound to it (and lets Adam see the new values).
    fn clamp_log_std(&mut self) -> Result<(), LearnerError> {
        let min = self.cfg.min_log_std as f32;
        let values = self
            .log_std
            .as_tensor()
            .to_vec1::<f32>()
            .map_err(LearnerError::candle("reading log_std"))?;
        if values.iter().all(|&v| v >= min) {
            return Ok(());
        }
        let clamped: Vec<f32> = values.iter().map(|&v| v.max(min)).collect();
        let t = Tensor::from_vec(clamped, values.len(), &Device::Cpu)
            .map_err(LearnerError::candle("building the clamped log_std"))?;
        self.log_std
            .set(&t)
            .map_err(LearnerError::candle("writing the clamped log_std"))?;
        Ok(self.adam.reload_values()?)
    }

    fn log_std_mean(&self) -> Result<f64, LearnerError> {
        let v = self
            .log_std
            .as_tensor()
            .to_vec1::<f32>()
            .map_err(LearnerError::candle("reading log_std"))?;
        Ok(v.iter().map(|&x| f64::from(x)).sum::<f64>() / v.len().max(1) as f64)
    }

    /// Refuses a learner whose policy variables are not the ones this was built for.
    fn check_learner(&self, ppo: &Ppo) -> Result<(), LearnerError> {
        if ids(&policy_vars(ppo)) == self.var_ids {
            Ok(())
        } else {
            Err(LearnerError::Bc {
                reason: "this is not the learner the demonstrations were prepared for".into(),
            })
        }
    }
}

/// Checks the demonstrations against the widths; returns the row count.
fn check_demos(
    obs: &[f32],
    act: &[f32],
    obs_dim: usize,
    act_dim: usize,
) -> Result<usize, LearnerError> {
    let bad = |reason: String| Err(LearnerError::Demos { reason });
    if obs.is_empty() || act.is_empty() {
        return bad(format!(
            "empty ({} observation and {} action values)",
            obs.len(),
            act.len()
        ));
    }
    if obs_dim == 0 || !obs.len().is_multiple_of(obs_dim) {
        return bad(format!(
            "{} observation values are not whole rows of {obs_dim}",
            obs.len()
        ));
    }
    if act_dim == 0 || !act.len().is_multiple_of(act_dim) {
        return bad(format!(
            "{} action values are not whole rows of {act_dim}",
            act.len()
        ));
    }
    let rows = obs.len() / obs_dim;
    if act.len() / act_dim != rows {
        return bad(format!(
            "{rows} observation rows but {} action rows",
            act.len() / act_dim
        ));
    }
    for (what, values, dim) in [("observation", obs, obs_dim), ("action", act, act_dim)] {
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return bad(format!(
                "{what} row {} column {} is {}",
                i / dim,
                i % dim,
                values[i]
            ));
        }
    }
    Ok(rows)
}

/// (loss, mse): the mean negative log-likelihood and the mean-action MSE of `n` rows.
fn forward(
    ppo: &Ppo,
    obs: Vec<f32>,
    act: Vec<f32>,
    n: usize,
    od: usize,
    ad: usize,
) -> candle_core::Result<(Tensor, Tensor)> {
    let obs = Tensor::from_vec(obs, (n, od), &Device::Cpu)?;
    let act = Tensor::from_vec(act, (n, ad), &Device::Cpu)?;
    let mean = ppo.policy.mean(&obs)?;
    let loss = gaussian_log_prob(&mean, ppo.policy.log_std(), &act)?
        .mean_all()?
        .neg()?;
    let mse = (&mean - &act)?.sqr()?.mean_all()?;
    Ok((loss, mse))
}

fn scalar(t: &Tensor) -> candle_core::Result<f64> {
    Ok(f64::from(t.to_scalar::<f32>()?))
}

/// The policy's (name, variable) pairs, sorted by name.
fn policy_vars(ppo: &Ppo) -> Vec<(String, Var)> {
    let data = ppo
        .policy_vars
        .data()
        .lock()
        .unwrap_or_else(|e| e.into_inner());
    let mut vars: Vec<_> = data.iter().map(|(k, v)| (k.clone(), v.clone())).collect();
    vars.sort_by(|a, b| a.0.cmp(&b.0));
    vars
}

fn ids(vars: &[(String, Var)]) -> Vec<(String, TensorId)> {
    vars.iter()
        .map(|(k, v)| (k.clone(), v.as_tensor().id()))
        .collect()
}


#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::PpoConfig;
    use candle_core::DType;
    use candle_nn::VarBuilder;
    use rand::Rng;
    use trgail_nets::{InferencePolicy, ValueNet};
    use trgail_proto::NetSpec;
    use trgail_proto::Header;

    const OBS: usize = 6;
    const ACT: usize = 3;

    fn learner() -> Ppo {
        let cfg = PpoConfig::default();
        let spec = NetSpec {
            obs_dim: OBS as u32,
            act_dim: ACT as u32,
            hidden: cfg.hidden.clone(),
            ..NetSpec::default()
        };
        Ppo::new(cfg, spec).unwrap()
    }

    /// The expert: a fixed linear map of the raw observation, clipped into [-0.9, 0.9].
    fn expert(o: &[f32]) -> [f32; ACT] {
        let mut a = [0.0f32; ACT];
        for (j, aj) in a.iter_mut().enumerate() {
            let mut s = 0.1 * j as f32 - 0.1;
            for (i, &x) in o.iter().enumerate() {
                let w = ((i * 7 + j * 3) % 5) as f32 * 0.3 - 0.6;
                s += w * (x - 2.0) / 3.0;
            }
            *aj = s.clamp(-0.9, 0.9);
        }
        a
    }

    /// `rows` observations around 2 with scale 3 (so the normalizer matters) and their actions.
    fn demos(rows: usize, seed: u64) -> (Vec<f32>, Vec<f32>) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let obs: Vec<f32> = (0..rows * OBS)
            .map(|_| 2.0 + 3.0 * rng.random_range(-1.0f32..1.0))
            .collect();
        let act = obs.chunks_exact(OBS).flat_map(expert).collect();
        (obs, act)
    }

    fn mse(a: &[f32], b: &[f32]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(x, y)| f64::from(x - y).powi(2))
            .sum::<f64>()
            / a.len() as f64
    }

    #[test]
    fn fits_a_linear_expert_and_the_snapshot_acts_like_it() {
        let mut ppo = learner();
        let (obs, act) = demos(4096, 1);
        let cfg = BcConfig {
            steps: 1500,
            ..BcConfig::default()
        };
        let mut bc = Bc::new(cfg, &mut ppo, &obs, &act).unwrap();
        // The normalizer saw the demonstrations: mean ≈ 2, var ≈ 3² / 3 = 3.
        let st = ppo.obs_normalizer().state();
        assert!(st.mean.iter().all(|m| (m - 2.0).abs() < 0.15), "{st:?}");
        assert!(st.var.iter().all(|v| (v - 3.0).abs() < 0.3), "{st:?}");
        let before = bc.evaluate(&ppo).unwrap();

        let first = bc.train(&mut ppo, 500).unwrap();
        let rest = bc.train(&mut ppo, 1000).unwrap();
        let after = bc.evaluate(&ppo).unwrap();
        let per_1000 = (first.seconds + rest.seconds) / 1.5;
        eprintln!(
            "BC: mse {:.5} -> {:.5} (last minibatch {:.5}), nll {:.3} -> {:.3}, \
             log_std mean {:.3}, {per_1000:.2} s per 1000 steps at batch 256",
            before.mse, after.mse, rest.mse, before.nll, after.nll, after.log_std_mean
        );
        assert_eq!((first.steps, rest.steps, bc.done()), (500, 1000, 1500));
        assert!(bc.finished());
        assert!(before.mse > 0.05, "{before:?}");
        assert!(
            after.mse < 0.01 && after.mse < before.mse / 10.0,
            "{after:?}"
        );
        assert!(rest.mse < 0.01 && rest.nll < before.nll, "{rest:?}");
        // log_std trained downwards from 0, and stays within the bound.
        assert!(
            after.log_std_mean < -1.0 && after.log_std_mean >= -5.0,
            "{after:?}"
        );

        // The published snapshot, run by an actor, gives deterministic actions close to the
        // expert's on fresh observations, and equal to the learner's own forward.
        let snap = ppo.snapshot(Header::new("bc", "learner", 0)).unwrap();
        assert_eq!(snap.version, 2);
        let policy = InferencePolicy::from_snapshot(&snap).unwrap();
        let (test_obs, test_act) = demos(512, 2);
        let mut actions = vec![0.0f32; test_act.len()];
        let mut logp = vec![0.0f32; 512];
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        policy
            .act(&test_obs, true, &mut rng, &mut actions, &mut logp)
            .unwrap();
        let held_out = mse(&actions, &test_act);
        eprintln!("BC: held-out deterministic-action mse {held_out:.5}");
        assert!(held_out < 0.01, "{held_out}");
        let norm = Tensor::from_vec(
            ppo.obs_normalizer().normalized(&test_obs),
            (512, OBS),
            &Device::Cpu,
        )
        .unwrap();
        let mean: Vec<f32> = ppo
            .policy
            .mean(&norm)
            .unwrap()
            .flatten_all()
            .unwrap()
            .to_vec1()
            .unwrap();
        assert!(mse(&mean, &actions) < 1e-8);
    }

    #[test]
    fn bad_demos_and_configs_are_errors_and_change_nothing() {
        let mut ppo = learner();
        let fresh = ppo.obs_normalizer().clone();
        let (obs, act) = demos(10, 1);
        let cfg = BcConfig::default;
        let demo_err = |r: Result<Bc, LearnerError>| matches!(r, Err(LearnerError::Demos { .. }));
        assert!(demo_err(Bc::new(cfg(), &mut ppo, &[], &[])));
        assert!(demo_err(Bc::new(cfg(), &mut ppo, &obs, &[])));
        // Not whole rows; whole rows of the wrong count; widths swapped.
        assert!(demo_err(Bc::new(cfg(), &mut ppo, &obs[1..], &act)));
        assert!(demo_err(Bc::new(cfg(), &mut ppo, &obs, &act[..ACT * 9])));
        assert!(demo_err(Bc::new(
            cfg(),
            &mut ppo,
            &obs[..ACT * 10],
            &act[..OBS * 5]
        )));
        let mut nan = act.clone();
        nan[7] = f32::NAN;
        let err = Bc::new(cfg(), &mut ppo, &obs, &nan).unwrap_err();
        assert!(err.to_string().contains("action row 2 column 1"), "{err}");
        let mut inf = obs.clone();
        inf[3] = f32::NEG_INFINITY;
        assert!(demo_err(Bc::new(cfg(), &mut ppo, &inf, &act)));
        for bad in [
            BcConfig { batch: 0, ..cfg() },
            BcConfig {
                lr: f64::NAN,
                ..cfg()
            },
            BcConfig {
                max_grad_norm: 0.0,
                ..cfg()
            },
            BcConfig {
                min_log_std: f64::NEG_INFINITY,
                ..cfg()
            },
        ] {
            assert!(matches!(
                Bc::new(bad, &mut ppo, &obs, &act),
                Err(LearnerError::Config { .. })
            ));
        }
        assert_eq!(ppo.obs_normalizer(), &fresh);
        assert_eq!(ppo.version(), 0);

        // A Bc refuses a learner it was not built for.
        let mut bc = Bc::new(cfg(), &mut ppo, &obs, &act).unwrap();
        let mut other = learner();
        assert!(matches!(
            bc.train(&mut other, 1),
            Err(LearnerError::Bc { .. })
        ));
        assert!(matches!(bc.evaluate(&other), Err(LearnerError::Bc { .. })));
        assert_eq!((other.version(), bc.done()), (0, 0));
        // Unknown config keys are refused; missing ones default.
        let parsed: BcConfig = serde_json::from_str(r#"{"steps": 5}"#).unwrap();
        assert_eq!(parsed, BcConfig { steps: 5, ..cfg() });
        assert!(serde_json::from_str::<BcConfig>(r#"{"stepz": 5}"#).is_err());
    }

    #[test]
    fn each_call_bumps_the_version_until_the_budget_is_spent() {
        let mut ppo = learner();
        let (obs, act) = demos(100, 4);
        let cfg = BcConfig {
            steps: 25,
            batch: 64,
            ..BcConfig::default()
        };
        let mut bc = Bc::new(cfg, &mut ppo, &obs, &act).unwrap();
        let env_steps = ppo.env_steps();
        for (ask, ran, version) in [(10, 10, 1), (10, 10, 2), (10, 5, 3), (10, 0, 3), (0, 0, 3)] {
            let m = bc.train(&mut ppo, ask).unwrap();
            assert_eq!((m.steps, ppo.version()), (ran, version), "{m:?}");
            assert_eq!(m.nll.is_nan(), ran == 0);
        }
        assert_eq!((bc.done(), bc.total(), bc.finished()), (25, 25, true));
        assert_eq!(ppo.env_steps(), env_steps);
    }

    #[test]
    fn only_the_policy_moves_and_log_std_stays_bounded() {
        let mut ppo = learner();
        // Two rows, an exactly fittable target: the likelihood wants log_std → −∞.
        let (obs, act) = demos(2, 5);
        let cfg = BcConfig {
            steps: 3000,
            lr: 1e-2,
            min_log_std: -3.0,
            ..BcConfig::default()
        };
        let value_before = trgail_nets::varmap_to_bytes(&ppo.value_vars).unwrap();
        let ppo_adam_steps = ppo.adam.step_count();
        let mut bc = Bc::new(cfg, &mut ppo, &obs, &act).unwrap();
        let m = bc.train(&mut ppo, 3000).unwrap();
        let log_std = ppo.policy.log_std().to_vec1::<f32>().unwrap();
        assert!(log_std.iter().all(|&v| v == -3.0), "{log_std:?} {m:?}");
        assert_eq!(
            trgail_nets::varmap_to_bytes(&ppo.value_vars).unwrap(),
            value_before
        );
        assert_eq!(ppo.adam.step_count(), ppo_adam_steps);
    }

    /// A PPO optimizer step after BC continues from the cloned policy instead of writing its
    /// stale copy of the initial weights back, and a BC step after a PPO step continues from
    /// PPO's values.
    #[test]
    fn interleaved_optimizers_never_revert_each_other() {
        let mut ppo = learner();
        let (obs, act) = demos(256, 6);
        let mut bc = Bc::new(BcConfig::default(), &mut ppo, &obs, &act).unwrap();
        bc.train(&mut ppo, 200).unwrap();
        let cloned = trgail_nets::varmap_to_bytes(&ppo.policy_vars).unwrap();

        // A PPO-optimizer step on a value-only loss: the policy's gradient is 0 and its
        // moments are 0, so its values must stay exactly as BC left them.
        let vb = VarBuilder::from_varmap(&ppo.value_vars, DType::F32, &Device::Cpu);
        let value = ValueNet::new(&vb, &ppo.spec).unwrap();
        let x = Tensor::ones((4, OBS), DType::F32, &Device::Cpu).unwrap();
        let grads = value
            .forward(&x)
            .unwrap()
            .sum_all()
            .unwrap()
            .backward()
            .unwrap();
        ppo.adam.step(&grads, 1e-3, 0.5).unwrap();
        let after_ppo = trgail_nets::varmap_to_bytes(&ppo.policy_vars).unwrap();
        assert_eq!(after_ppo, cloned);

        // A PPO-optimizer step that moves log_std down by ≈ 0.07 (lr 0.1, Adam's second
        // step), then one BC step (lr 1e-3, so at most a few 1e-3).
        let loss = ppo.policy.log_std().sum_all().unwrap();
        let grads = loss.backward().unwrap();
        let before = ppo.policy.log_std().to_vec1::<f32>().unwrap();
        ppo.adam.step(&grads, 0.1, 10.0).unwrap();
        let moved = ppo.policy.log_std().to_vec1::<f32>().unwrap();
        assert!(
            before.iter().zip(&moved).all(|(b, m)| b - m > 0.05),
            "{before:?} {moved:?}"
        );
        bc.train(&mut ppo, 1).unwrap();
        let after_bc = ppo.policy.log_std().to_vec1::<f32>().unwrap();
        assert!(
            moved
                .iter()
                .zip(&after_bc)
                .all(|(m, a)| (m - a).abs() < 5e-3),
            "{moved:?} {after_bc:?}"
        );
    }
}
