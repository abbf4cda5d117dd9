//! Adam over candle `Var`s with its moments in plain vectors, so a checkpoint can save and a
//! resume restore them (candle_nn's `AdamW` keeps its state private), and global gradient-norm
//! clipping before each step. The arithmetic is torch's `Adam` and `clip_grad_norm_`:
//!
//! ```text
//! g ← g · min(1, max_norm / (‖g‖ + 1e-6))              (‖g‖ over all parameters together)
//! m ← β1 m + (1 − β1) g,   v ← β2 v + (1 − β2) g²,   t ← t + 1
//! p ← p − (lr / (1 − β1ᵗ)) · m / (sqrt(v) / sqrt(1 − β2ᵗ) + eps)
//! ```

use std::collections::BTreeMap;

use candle_core::backprop::GradStore;
use candle_core::{Device, Tensor, Var};

use crate::error::NetError;
use crate::weights::F32Tensor;

/// Adam β1.
pub const BETA1: f64 = 0.9;
/// Adam β2.
pub const BETA2: f64 = 0.999;

/// One optimized variable and its state.
#[derive(Debug)]
struct Param {
    name: String,
    var: Var,
    shape: Vec<usize>,
    /// The variable's values, kept on the host so a step needs no read-back.
    value: Vec<f32>,
    /// First moment.
    m: Vec<f32>,
    /// Second moment.
    v: Vec<f32>,
    /// This step's (clipped) gradient.
    grad: Vec<f32>,
}

/// Adam with global gradient-norm clipping over a fixed set of named variables.
///
/// # ⚠ It keeps its own copy of the weights
///
/// For speed, every step updates a host-side copy of each variable's values and writes it
/// back into the variable; the step never reads the variable. So if anything else writes one
/// of these variables — another optimizer on a shared variable (BC before PPO), a checkpoint
/// restore, `VarMap::set_one` — call [`Adam::reload_values`] before the next [`Adam::step`],
/// or that step silently overwrites the other writer's values with stale ones.
/// [`Adam::restore`] reloads by itself.
#[derive(Debug)]
pub struct Adam {
    eps: f64,
    step: u64,
    params: Vec<Param>,
}

impl Adam {
    /// An optimizer of `vars` (name, variable), moments 0, step 0. Names must be unique; they
    /// name the moments in checkpoints (`m.<name>`, `v.<name>`).
    pub fn new(vars: impl IntoIterator<Item = (String, Var)>, eps: f64) -> Result<Self, NetError> {
        let mut params = Vec::new();
        for (name, var) in vars {
            let value = var
                .as_tensor()
                .flatten_all()
                .and_then(|t| t.to_vec1::<f32>())
                .map_err(NetError::candle("reading a parameter for the optimizer"))?;
            let n = value.len();
            params.push(Param {
                name,
                shape: var.as_tensor().dims().to_vec(),
                var,
                value,
                m: vec![0.0; n],
                v: vec![0.0; n],
                grad: vec![0.0; n],
            });
        }
        params.sort_by(|a, b| a.name.cmp(&b.name));
        Ok(Self {
            eps,
            step: 0,
            params,
        })
    }

    /// Steps taken so far (t).
    pub fn step_count(&self) -> u64 {
        self.step
    }

    /// One step with learning rate `lr`, after clipping the global gradient norm to
    /// `max_grad_norm`. A variable without a gradient in `grads` counts as gradient 0.
    /// Returns the norm before clipping. A non-finite norm is refused with
    /// [`NetError::NonFiniteGradNorm`] before anything changes.
    pub fn step(
        &mut self,
        grads: &GradStore,
        lr: f64,
        max_grad_norm: f64,
    ) -> Result<f64, NetError> {
        let mut sq = 0.0f64;
        for p in &mut self.params {
            match grads.get(p.var.as_tensor()) {
                Some(g) => {
                    p.grad = g
                        .flatten_all()
                        .and_then(|t| t.to_vec1::<f32>())
                        .map_err(NetError::candle("reading a gradient"))?;
                }
                None => p.grad.iter_mut().for_each(|g| *g = 0.0),
            }
            sq += p
                .grad
                .iter()
                .map(|&g| f64::from(g) * f64::from(g))
                .sum::<f64>();
        }
        let norm = sq.sqrt();
        if !norm.is_finite() {
            return Err(NetError::NonFiniteGradNorm { norm });
        }
        let clip = (max_grad_norm / (norm + 1e-6)).min(1.0) as f32;

        self.step += 1;
        let t = self.step as i32;
        let step_size = (lr / (1.0 - BETA1.powi(t))) as f32;
        let bc2_sqrt = (1.0 - BETA2.powi(t)).sqrt() as f32;
        let (b1, b2, eps) = (BETA1 as f32, BETA2 as f32, self.eps as f32);
        for p in &mut self.params {
            for (((x, m), v), &g) in p.value.iter_mut().zip(&mut p.m).zip(&mut p.v).zip(&p.grad) {
                let g = g * clip;
                *m = b1 * *m + (1.0 - b1) * g;
                *v = b2 * *v + (1.0 - b2) * g * g;
                *x -= step_size * *m / (v.sqrt() / bc2_sqrt + eps);
            }
            let t = Tensor::from_slice(&p.value, p.shape.as_slice(), &Device::Cpu)
                .map_err(NetError::candle("building an updated parameter"))?;
            p.var
                .set(&t)
                .map_err(NetError::candle("writing an updated parameter"))?;
        }
        Ok(norm)
    }

    /// `(name, shape)` of every moment tensor, as [`Self::moments`] names them.
    pub fn moment_names(&self) -> Vec<(String, Vec<usize>)> {
        self.params
            .iter()
            .flat_map(|p| {
                [
                    (format!("m.{}", p.name), p.shape.clone()),
                    (format!("v.{}", p.name), p.shape.clone()),
                ]
            })
            .collect()
    }

    /// The moments as tensors named `m.<name>` and `v.<name>`, for a checkpoint.
    pub fn moments(&self) -> Result<Vec<(String, Tensor)>, NetError> {
        let mut out = Vec::with_capacity(2 * self.params.len());
        for p in &self.params {
            for (prefix, data) in [("m", &p.m), ("v", &p.v)] {
                let t = Tensor::from_slice(data, p.shape.as_slice(), &Device::Cpu)
                    .map_err(NetError::candle("building a moment tensor"))?;
                out.push((format!("{prefix}.{}", p.name), t));
            }
        }
        Ok(out)
    }

    /// Restores the moments (as [`Self::moments`] wrote them, already checked against
    /// [`Self::moment_names`]) and the step count, and re-reads the variables' current values.
    pub fn restore(
        &mut self,
        moments: &BTreeMap<String, F32Tensor>,
        step: u64,
    ) -> Result<(), NetError> {
        for p in &mut self.params {
            for (prefix, dst) in [("m", &mut p.m), ("v", &mut p.v)] {
                let name = format!("{prefix}.{}", p.name);
                let src = moments
                    .get(&name)
                    .filter(|t| t.data.len() == dst.len())
                    .ok_or_else(|| NetError::Length {
                        what: "optimizer moment",
                        got: moments.get(&name).map_or(0, |t| t.data.len()),
                        expected: dst.len(),
                    })?;
                dst.copy_from_slice(&src.data);
            }
        }
        self.step = step;
        self.reload_values()
    }

    /// Re-reads the variables' current values into the host copy a step updates from,
    /// keeping the moments and the step count: call it after anything else (another
    /// optimizer, a clamp) wrote the variables.
    pub fn reload_values(&mut self) -> Result<(), NetError> {
        for p in &mut self.params {
            p.value = p
                .var
                .as_tensor()
                .flatten_all()
                .and_then(|t| t.to_vec1::<f32>())
                .map_err(NetError::candle("re-reading a parameter"))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_torch_adam_and_clips_the_global_norm() {
        // Two scalars x = 1, y = 2; loss = 3x + 4y, so g = (3, 4), ‖g‖ = 5.
        let x = Var::new(&[1.0f32], &Device::Cpu).unwrap();
        let y = Var::new(&[2.0f32], &Device::Cpu).unwrap();
        let mut adam = Adam::new(
            [("x".to_string(), x.clone()), ("y".to_string(), y.clone())],
            1e-8,
        )
        .unwrap();
        let loss = ((x.as_tensor() * 3.0).unwrap() + (y.as_tensor() * 4.0).unwrap())
            .unwrap()
            .sum_all()
            .unwrap();
        let grads = loss.backward().unwrap();
        // max_norm 1: g is scaled by 1 / (5 + 1e-6) to ≈ (0.6, 0.8).
        let norm = adam.step(&grads, 0.1, 1.0).unwrap();
        assert!((norm - 5.0).abs() < 1e-6);
        // Step 1: m = 0.1 g, v = 0.001 g²; m̂ = g, v̂ = g²: x ← x − 0.1 · g / (|g| + eps) = x − 0.1.
        let xv = x.as_tensor().to_vec1::<f32>().unwrap()[0];
        let yv = y.as_tensor().to_vec1::<f32>().unwrap()[0];
        assert!(
            (xv - 0.9).abs() < 1e-6 && (yv - 1.9).abs() < 1e-6,
            "{xv} {yv}"
        );
        // Step 2 with the same (clipped) gradient: m̂ = g, v̂ = g² again: another −0.1.
        adam.step(&grads, 0.1, 1.0).unwrap();
        let xv = x.as_tensor().to_vec1::<f32>().unwrap()[0];
        // (f32 rounding of the bias corrections costs a few ulps.)
        assert!((xv - 0.8).abs() < 1e-5, "{xv}");
        assert_eq!(adam.step_count(), 2);
        // m after 2 steps: 0.1 g + 0.9 · 0.1 g = 0.19 g, with g ≈ 0.6 for x.
        let m = adam.moments().unwrap();
        assert_eq!(m[0].0, "m.x");
        let mx = m[0].1.to_vec1::<f32>().unwrap()[0];
        assert!((mx - 0.19 * 0.6).abs() < 1e-6, "{mx}");
    }

    #[test]
    fn non_finite_gradients_and_missing_moments_are_refused() {
        let x = Var::new(&[1.0f32], &Device::Cpu).unwrap();
        let mut adam = Adam::new([("x".to_string(), x.clone())], 1e-8).unwrap();
        let loss = (x.as_tensor() * f64::NAN).unwrap().sum_all().unwrap();
        let grads = loss.backward().unwrap();
        assert!(matches!(
            adam.step(&grads, 0.1, 1.0),
            Err(NetError::NonFiniteGradNorm { norm }) if norm.is_nan()
        ));
        // Nothing changed: no step counted, the variable as it was.
        assert_eq!(adam.step_count(), 0);
        assert_eq!(x.as_tensor().to_vec1::<f32>().unwrap(), [1.0]);
        assert!(matches!(
            adam.restore(&BTreeMap::new(), 3),
            Err(NetError::Length {
                what: "optimizer moment",
                got: 0,
                expected: 1
            })
        ));
    }

    #[test]
    fn state_restores_into_a_fresh_optimizer() {
        let x = Var::new(&[1.0f32, -1.0], &Device::Cpu).unwrap();
        let mut a = Adam::new([("x".to_string(), x.clone())], 1e-5).unwrap();
        let grads = (x.as_tensor().sqr().unwrap().sum_all().unwrap())
            .backward()
            .unwrap();
        a.step(&grads, 0.01, 10.0).unwrap();
        let saved: BTreeMap<String, F32Tensor> = a
            .moments()
            .unwrap()
            .into_iter()
            .map(|(k, t)| {
                let shape = t.dims().to_vec();
                (
                    k,
                    F32Tensor {
                        shape,
                        data: t.to_vec1().unwrap(),
                    },
                )
            })
            .collect();
        let mut b = Adam::new([("x".to_string(), x.clone())], 1e-5).unwrap();
        b.restore(&saved, a.step_count()).unwrap();
        // Both take the same next step from the same state.
        let before = x.as_tensor().to_vec1::<f32>().unwrap();
        a.step(&grads, 0.01, 10.0).unwrap();
        let after_a = x.as_tensor().to_vec1::<f32>().unwrap();
        x.set(&Tensor::new(before.as_slice(), &Device::Cpu).unwrap())
            .unwrap();
        b.restore(&saved, 1).unwrap();
        b.step(&grads, 0.01, 10.0).unwrap();
        assert_eq!(x.as_tensor().to_vec1::<f32>().unwrap(), after_a);
        assert_eq!(b.moment_names()[1], ("v.x".to_string(), vec![2]));
    }
}
