//! The PPO loss of one minibatch, as in CleanRL's `ppo_continuous_action.py`:
//!
//! ```text
//! ratio    = exp(logπ_θ(a|s) − logπ_behaviour(a|s))
//! pg       = mean(max(−A · ratio, −A · clip(ratio, 1 − ε, 1 + ε)))
//! v        = ½ mean(max((V − R)², (V_old + clip(V − V_old, −ε, ε) − R)²))    (clip_vloss)
//!          = ½ mean((V − R)²)                                                (otherwise)
//! total    = pg − ent_coef · entropy + vf_coef · v
//! approx_kl = mean((ratio − 1) − log ratio),   clipfrac = mean(|ratio − 1| > ε)
//! ```

use candle_core::Tensor;

use crate::config::PpoConfig;

/// Inputs of [`ppo_loss`] for a minibatch of B samples; all [B] f32 except `entropy`.
#[derive(Debug, Clone, Copy)]
pub struct LossInputs<'a> {
    /// log π_θ(a | s) under the parameters being optimized (carries the gradient).
    pub new_logp: &'a Tensor,
    /// The behaviour policy's recorded log π(a | s): the ratio's denominator.
    pub old_logp: &'a Tensor,
    /// Advantages (already normalized, if that is wanted).
    pub advantages: &'a Tensor,
    /// V_θ(s) (carries the gradient).
    pub new_values: &'a Tensor,
    /// V(s) before the update, the centre of value clipping.
    pub old_values: &'a Tensor,
    /// Value targets R = A + V_old.
    pub returns: &'a Tensor,
    /// Policy entropy: a scalar, or [B] (its mean is used).
    pub entropy: &'a Tensor,
}

/// The coefficients of [`ppo_loss`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LossCoefs {
    /// Clip ε of the ratio and of the value change.
    pub clip_coef: f64,
    /// Clip the value loss.
    pub clip_vloss: bool,
    /// Entropy bonus weight.
    pub ent_coef: f64,
    /// Value loss weight.
    pub vf_coef: f64,
}

impl From<&PpoConfig> for LossCoefs {
    fn from(c: &PpoConfig) -> Self {
        Self {
            clip_coef: c.clip_coef,
            clip_vloss: c.clip_vloss,
            ent_coef: c.ent_coef,
            vf_coef: c.vf_coef,
        }
    }
}

/// The loss to differentiate and its parts as numbers.
#[derive(Debug, Clone)]
pub struct LossParts {
    /// Scalar tensor `pg − ent_coef · entropy + vf_coef · v`, to call `backward` on.
    pub total: Tensor,
    /// Clipped surrogate policy loss.
    pub pg: f32,
    /// (Clipped) value loss, with the ½.
    pub v: f32,
    /// Mean entropy.
    pub entropy: f32,
    /// `mean((ratio − 1) − log ratio)`, an unbiased low-variance KL(behaviour ‖ θ) estimate.
    pub approx_kl: f32,
    /// Fraction of samples with `|ratio − 1| > clip_coef`.
    pub clipfrac: f32,
}

/// The PPO loss of a minibatch (see the module doc).
pub fn ppo_loss(x: &LossInputs, c: &LossCoefs) -> candle_core::Result<LossParts> {
    let eps = c.clip_coef;
    let logratio = (x.new_logp - x.old_logp)?;
    let ratio = logratio.exp()?;

    let neg_adv = x.advantages.neg()?;
    let pg_unclipped = (&neg_adv * &ratio)?;
    let pg_clipped = (&neg_adv * ratio.clamp(1.0 - eps, 1.0 + eps)?)?;
    let pg = pg_unclipped.maximum(&pg_clipped)?.mean_all()?;

    let v = if c.clip_vloss {
        let unclipped = (x.new_values - x.returns)?.sqr()?;
        let change = (x.new_values - x.old_values)?.clamp(-eps, eps)?;
        let clipped = ((x.old_values + change)? - x.returns)?.sqr()?;
        (unclipped.maximum(&clipped)?.mean_all()? * 0.5)?
    } else {
        ((x.new_values - x.returns)?.sqr()?.mean_all()? * 0.5)?
    };
    let entropy = x.entropy.mean_all()?;
    let total = ((&pg - (&entropy * c.ent_coef)?)? + (&v * c.vf_coef)?)?;

    let stats = RatioStats::of(&logratio.detach().to_vec1::<f32>()?, eps);
    Ok(LossParts {
        pg: pg.to_scalar()?,
        v: v.to_scalar()?,
        entropy: entropy.to_scalar()?,
        approx_kl: stats.approx_kl,
        clipfrac: stats.clipfrac,
        total,
    })
}

/// The inputs of [`ppo_loss_direct`]: [`LossInputs`] as plain slices of B values.
#[derive(Debug, Clone, Copy)]
pub struct LossSlices<'a> {
    /// log π_θ(a | s) under the parameters being optimized.
    pub new_logp: &'a [f32],
    /// The behaviour policy's recorded log π(a | s).
    pub old_logp: &'a [f32],
    /// Advantages (already normalized, if that is wanted).
    pub advantages: &'a [f32],
    /// V_θ(s).
    pub new_values: &'a [f32],
    /// V(s) before the update.
    pub old_values: &'a [f32],
    /// Value targets.
    pub returns: &'a [f32],
    /// Policy entropy (a scalar).
    pub entropy: f32,
}

/// [`ppo_loss`]'s numbers and the gradient of its total with respect to the new
/// log-probabilities and values (the entropy's term, −ent_coef per entropy unit, is the
/// caller's to apply: it depends on the policy's parameterisation).
#[derive(Debug, Clone, PartialEq)]
pub struct LossGrads {
    /// `pg − ent_coef · entropy + vf_coef · v`.
    pub total: f32,
    /// Clipped surrogate policy loss.
    pub pg: f32,
    /// (Clipped) value loss, with the ½.
    pub v: f32,
    /// The entropy.
    pub entropy: f32,
    /// `mean((ratio − 1) − log ratio)`.
    pub approx_kl: f32,
    /// Fraction of samples with `|ratio − 1| > clip_coef`.
    pub clipfrac: f32,
    /// ∂ total / ∂ new_logp.
    pub d_logp: Vec<f32>,
    /// ∂ total / ∂ new_values.
    pub d_values: Vec<f32>,
}

/// The PPO loss of a minibatch computed directly, with its gradient (the learner's hot
/// path: no autograd graph for the loss). The same function as [`ppo_loss`], with its
/// subgradients: where the unclipped term of a `max` ties the clipped one, the gradient is
/// the unclipped term's; a clipped term that wins outright is saturated, so contributes 0.
pub fn ppo_loss_direct(x: &LossSlices, c: &LossCoefs) -> LossGrads {
    let n = x.new_logp.len();
    let inv_n = 1.0 / n.max(1) as f64;
    let eps = c.clip_coef;
    let (mut pg, mut v) = (0.0f64, 0.0f64);
    let mut d_logp = vec![0.0f32; n];
    let mut d_values = vec![0.0f32; n];
    let mut logratio = Vec::with_capacity(n);
    for i in 0..n {
        let lr = f64::from(x.new_logp[i]) - f64::from(x.old_logp[i]);
        logratio.push(lr as f32);
        let ratio = lr.exp();
        let neg_adv = -f64::from(x.advantages[i]);
        let (unclipped, clipped) = (neg_adv * ratio, neg_adv * ratio.clamp(1.0 - eps, 1.0 + eps));
        if unclipped >= clipped {
            pg += unclipped;
            d_logp[i] = (neg_adv * ratio * inv_n) as f32;
        } else {
            pg += clipped;
        }
        let (nv, ov, ret) = (f64::from(x.new_values[i]), f64::from(x.old_values[i]), f64::from(x.returns[i]));
        let u = (nv - ret).powi(2);
        // An unsaturated clip gives the unclipped term itself (computed so, no rounding tie).
        let change = nv - ov;
        let k = if c.clip_vloss && change.abs() > eps { (ov + change.clamp(-eps, eps) - ret).powi(2) } else { u };
        if u >= k {
            v += u;
            d_values[i] = (c.vf_coef * (nv - ret) * inv_n) as f32;
        } else {
            v += k;
        }
    }
    let (pg, v) = (pg * inv_n, 0.5 * v * inv_n);
    let stats = RatioStats::of(&logratio, eps);
    let entropy = f64::from(x.entropy);
    LossGrads {
        total: (pg - c.ent_coef * entropy + c.vf_coef * v) as f32,
        pg: pg as f32,
        v: v as f32,
        entropy: x.entropy,
        approx_kl: stats.approx_kl,
        clipfrac: stats.clipfrac,
        d_logp,
        d_values,
    }
}

/// The no-gradient diagnostics of the ratio.
struct RatioStats {
    approx_kl: f32,
    clipfrac: f32,
}

impl RatioStats {
    /// From `log ratio` of each sample.
    fn of(logratio: &[f32], clip_coef: f64) -> Self {
        let n = logratio.len().max(1) as f64;
        let (mut kl, mut clipped) = (0.0f64, 0usize);
        for &lr in logratio {
            let lr = f64::from(lr);
            let ratio = lr.exp();
            kl += (ratio - 1.0) - lr;
            clipped += usize::from((ratio - 1.0).abs() > clip_coef);
        }
        Self {
            approx_kl: (kl / n) as f32,
            clipfrac: (clipped as f64 / n) as f32,
        }
    }
}

/// `(A − mean(A)) / (std(A) + 1e-8)` in place, with the unbiased (n − 1) std as torch's
/// `Tensor.std()`. A single element becomes 0.
pub fn normalize_advantages(adv: &mut [f32]) {
    let n = adv.len();
    if n == 0 {
        return;
    }
    let mean = adv.iter().map(|&a| f64::from(a)).sum::<f64>() / n as f64;
    let ss: f64 = adv.iter().map(|&a| (f64::from(a) - mean).powi(2)).sum();
    let std = (ss / (n.max(2) - 1) as f64).sqrt();
    for a in adv {
        *a = ((f64::from(*a) - mean) / (std + 1e-8)) as f32;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::{Device, Var};

    fn t(v: &[f32]) -> Tensor {
        Tensor::from_slice(v, v.len(), &Device::Cpu).unwrap()
    }

    /// ratio = (1, 1.5, 0.5, 1.1), A = (1, 1, −1, −2), ε = 0.2;
    /// V_old = (0, 0, 1, 1), V = (0.1, 0.5, 1, 0.7), R = (1, −1, 1, 0.5); entropy 1.5.
    struct Case {
        new_logp: Var,
        new_values: Var,
        old_logp: Tensor,
        adv: Tensor,
        old_values: Tensor,
        returns: Tensor,
        entropy: Tensor,
    }

    fn case() -> Case {
        let ratios = [1.0f32, 1.5, 0.5, 1.1];
        let new_logp: Vec<f32> = ratios.iter().map(|r| -1.0 + r.ln()).collect();
        Case {
            new_logp: Var::from_slice(&new_logp, 4, &Device::Cpu).unwrap(),
            new_values: Var::from_slice(&[0.1f32, 0.5, 1.0, 0.7], 4, &Device::Cpu).unwrap(),
            old_logp: t(&[-1.0; 4]),
            adv: t(&[1.0, 1.0, -1.0, -2.0]),
            old_values: t(&[0.0, 0.0, 1.0, 1.0]),
            returns: t(&[1.0, -1.0, 1.0, 0.5]),
            entropy: Tensor::new(1.5f32, &Device::Cpu).unwrap(),
        }
    }

    fn loss(c: &Case, coefs: LossCoefs) -> LossParts {
        let x = LossInputs {
            new_logp: c.new_logp.as_tensor(),
            old_logp: &c.old_logp,
            advantages: &c.adv,
            new_values: c.new_values.as_tensor(),
            old_values: &c.old_values,
            returns: &c.returns,
            entropy: &c.entropy,
        };
        ppo_loss(&x, &coefs).unwrap()
    }

    const COEFS: LossCoefs = LossCoefs {
        clip_coef: 0.2,
        clip_vloss: true,
        ent_coef: 0.01,
        vf_coef: 0.5,
    };

    fn close(a: f32, b: f64) {
        assert!((f64::from(a) - b).abs() < 1e-6, "{a} vs {b}");
    }

    #[test]
    fn clipped_surrogate_value_clipping_and_diagnostics() {
        let c = case();
        let p = loss(&c, COEFS);
        // −A·r = (−1, −1.5, 0.5, 2.2); clip(r) = (1, 1.2, 0.8, 1.1); −A·clip = (−1, −1.2, 0.8, 2.2)
        // max = (−1, −1.2, 0.8, 2.2) → pg = 0.8 / 4 = 0.2
        close(p.pg, 0.2);
        // (V − R)² = (0.81, 2.25, 0, 0.04); V_clipped = (0.1, 0.2, 1, 0.8);
        // (V_clipped − R)² = (0.81, 1.44, 0, 0.09); max = (0.81, 2.25, 0, 0.09), sum 3.15
        // v = ½ · 3.15 / 4 = 0.39375
        close(p.v, 0.39375);
        close(p.entropy, 1.5);
        // total = 0.2 − 0.01 · 1.5 + 0.5 · 0.39375 = 0.381875
        close(p.total.to_scalar().unwrap(), 0.381_875);
        // (r − 1) − ln r = (0, 0.5 − 0.405465, −0.5 + 0.693147, 0.1 − 0.0953102)
        //               = (0, 0.0945349, 0.1931472, 0.0046898) → mean 0.0730930
        close(p.approx_kl, 0.073_093);
        // |r − 1| > 0.2 for r = 1.5 and 0.5: 2 of 4.
        close(p.clipfrac, 0.5);
        // Without value clipping: ½ · (0.81 + 2.25 + 0 + 0.04) / 4 = 0.3875.
        let p = loss(
            &c,
            LossCoefs {
                clip_vloss: false,
                ..COEFS
            },
        );
        close(p.v, 0.3875);
    }

    #[test]
    fn gradients_flow_only_through_the_active_terms() {
        let c = case();
        let p = loss(&c, COEFS);
        let grads = p.total.backward().unwrap();
        let g = |v: &Var| grads.get(v.as_tensor()).unwrap().to_vec1::<f32>().unwrap();
        // d pg / d logπ_i = −A_i r_i / 4 where the unclipped term is active (ties count once),
        // 0 where the clip saturates: (−1·1/4, 0, 0, 2·1.1/4) = (−0.25, 0, 0, 0.55).
        let gl = g(&c.new_logp);
        for (a, b) in gl.iter().zip([-0.25, 0.0, 0.0, 0.55]) {
            close(*a, b);
        }
        // d (vf_coef · v) / d V_i = 0.5 · ½ · 2 (V_i − R_i) / 4 = 0.125 (V_i − R_i) where the
        // unclipped term is active (or ties), 0 where the clipped term wins with a saturated
        // clip: (0.125 · −0.9, 0.125 · 1.5, 0, 0) = (−0.1125, 0.1875, 0, 0).
        let gv = g(&c.new_values);
        for (a, b) in gv.iter().zip([-0.1125, 0.1875, 0.0, 0.0]) {
            close(*a, b);
        }
    }

    #[test]
    fn the_direct_loss_and_its_gradients_match_autograd() {
        let c = case();
        let vec = |t: &Tensor| t.to_vec1::<f32>().unwrap();
        let (new_logp, new_values) = (vec(c.new_logp.as_tensor()), vec(c.new_values.as_tensor()));
        for coefs in [COEFS, LossCoefs { clip_vloss: false, ..COEFS }] {
            let p = loss(&c, coefs);
            let d = ppo_loss_direct(
                &LossSlices {
                    new_logp: &new_logp,
                    old_logp: &vec(&c.old_logp),
                    advantages: &vec(&c.adv),
                    new_values: &new_values,
                    old_values: &vec(&c.old_values),
                    returns: &vec(&c.returns),
                    entropy: 1.5,
                },
                &coefs,
            );
            for (a, b) in [(d.pg, p.pg), (d.v, p.v), (d.entropy, p.entropy), (d.approx_kl, p.approx_kl), (d.clipfrac, p.clipfrac)] {
                close(a, f64::from(b));
            }
            close(d.total, f64::from(p.total.to_scalar::<f32>().unwrap()));
            let grads = p.total.backward().unwrap();
            let g = |v: &Var| grads.get(v.as_tensor()).unwrap().to_vec1::<f32>().unwrap();
            for (a, b) in d.d_logp.iter().zip(g(&c.new_logp)) {
                close(*a, f64::from(b));
            }
            for (a, b) in d.d_values.iter().zip(g(&c.new_values)) {
                close(*a, f64::from(b));
            }
        }
    }

    #[test]
    fn advantage_normalization_uses_the_unbiased_std() {
        // mean 2.5, std = sqrt((2.25 + 0.25 + 0.25 + 2.25) / 3) = sqrt(5/3) = 1.2909944
        let mut a = [1.0f32, 2.0, 3.0, 4.0];
        normalize_advantages(&mut a);
        for (x, y) in a
            .iter()
            .zip([-1.161_895, -0.387_298_3, 0.387_298_3, 1.161_895])
        {
            close(*x, y);
        }
        let mut one = [3.0f32];
        normalize_advantages(&mut one);
        assert_eq!(one, [0.0]);
        normalize_advantages(&mut []);
    }
}
