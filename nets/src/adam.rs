//! Adam over candle `Var`s with its moments in plain vectors, so a checkpoint can save and a
//! resume restore them (candle_nn's `AdamW` keeps its state private), and global gradient-norm
//! clipping before each step. The arithmetic is torch's `Adam` and `clip_grad_norm_`:
//!
//! ```text
//! g ← g · min(1, max_norm / (‖g‖ + 1e-6))              (‖g‖ over all parameters together)
//! m ← β1 m + (1 − β1) g,   v ← β2 v + (1 − β2) g²,   t ← t + 1
//! p ← p − (lr / (1 − β1ᵗ)) · m / (sqrt(v) / sqrt(1 − β2ᵗ) + eps)
//! ```
//!
//! One departure: a moment that falls below `f32::MIN_POSITIVE` (into the subnormal range)
//! is stored as 0. A weight whose gradient has become exactly 0 (a first-layer column fed by
//! an observation that normalizes to 0, such as a coordinate that never changes) otherwise
//! decays into the subnormals and stays there, since `0.9 · m` of the smallest subnormals
//! rounds back to `m`. Arithmetic on subnormals is slow on x86 (a microcode assist per
//! operation on many cores): a 160k-step Pusher run ended with 558 of its 23,838 moments
//! (policy and value) stuck there, and 300 such moments doubled the step's time in a scratch
//! loop on an AMD EPYC VM. The flush changes a step by at most `step_size · 1.2e-38 / eps`
//! (nothing f32 can hold next to a weight), is an explicit comparison rather than the CPU's
//! flush-to-zero mode, so the bits stay the same on every CPU, and costs nothing measurable.

use std::collections::BTreeMap;

use candle_core::backprop::GradStore;
use candle_core::{Device, Tensor, Var};

use crate::error::NetError;
use crate::multiversion::multiversion;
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
}

/// Adam with global gradient-norm clipping over a fixed set of named variables.
///
/// # ⚠ It keeps its own copy of the weights
///
/// For speed, every step updates a host-side copy of each variable's values ([`Adam::step`]
/// writes it back into the variable; [`Adam::step_host`] leaves that to
/// [`Adam::write_vars`]); a step never reads the variable. So if anything else writes one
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
    /// `max_grad_norm`, and the new values written into the variables. A variable without a
    /// gradient in `grads` counts as gradient 0. Returns the norm before clipping. A
    /// non-finite norm is refused with [`NetError::NonFiniteGradNorm`] before anything changes.
    pub fn step(
        &mut self,
        grads: &GradStore,
        lr: f64,
        max_grad_norm: f64,
    ) -> Result<f64, NetError> {
        let host: Vec<Vec<f32>> = self
            .params
            .iter()
            .map(|p| match grads.get(p.var.as_tensor()) {
                Some(g) => g
                    .flatten_all()
                    .and_then(|t| t.to_vec1::<f32>())
                    .map_err(NetError::candle("reading a gradient")),
                None => Ok(vec![0.0; p.value.len()]),
            })
            .collect::<Result<_, _>>()?;
        let norm = self.apply(&host, lr, max_grad_norm)?;
        self.write_vars()?;
        Ok(norm)
    }

    /// [`Self::step`] from host gradients, `grads[i]` for parameter `i` (in
    /// [`Self::position`] order), updating the host copy only: the variables keep their old
    /// values until [`Self::write_vars`], so a run of steps (one PPO update) writes them once.
    pub fn step_host(&mut self, grads: &[Vec<f32>], lr: f64, max_grad_norm: f64) -> Result<f64, NetError> {
        if grads.len() != self.params.len() {
            return Err(NetError::Length { what: "gradient list", got: grads.len(), expected: self.params.len() });
        }
        for (p, g) in self.params.iter().zip(grads) {
            if g.len() != p.value.len() {
                return Err(NetError::Length { what: "parameter gradient", got: g.len(), expected: p.value.len() });
            }
        }
        self.apply(grads, lr, max_grad_norm)
    }

    /// The position of the parameter named `name`, if it is one of these.
    pub fn position(&self, name: &str) -> Option<usize> {
        self.params.iter().position(|p| p.name == name)
    }

    /// Parameter `i`'s current values (the host copy, ahead of the variable between
    /// [`Self::step_host`] and [`Self::write_vars`]).
    pub fn value(&self, i: usize) -> &[f32] {
        &self.params[i].value
    }

    /// Parameter `i`'s host values, to change in place between steps (a projection such as a
    /// bound on some entries); [`Self::write_vars`] carries them to the variable.
    pub fn value_mut(&mut self, i: usize) -> &mut [f32] {
        &mut self.params[i].value
    }

    /// The positions of each layer's `(weight, bias)` in `tensors` (consecutive pairs, as
    /// [`mlp_tensors`](trgail_proto::mlp_tensors) lists them), for [`Self::layer_params`].
    pub fn layer_positions(&self, tensors: &[(String, Vec<usize>)]) -> Result<Vec<(usize, usize)>, NetError> {
        let at = |name: &str| self.position(name).ok_or_else(|| NetError::MissingTensor { name: name.to_string() });
        tensors.chunks_exact(2).map(|wb| Ok((at(&wb[0].0)?, at(&wb[1].0)?))).collect()
    }

    /// The current values of the layers at `positions` ([`Self::layer_positions`]).
    pub fn layer_params(&self, positions: &[(usize, usize)]) -> Vec<crate::LayerParams<'_>> {
        positions.iter().map(|&(w, b)| (self.value(w), self.value(b))).collect()
    }

    /// How many parameters there are.
    pub fn len(&self) -> usize {
        self.params.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.params.is_empty()
    }

    /// Writes the host copy into the variables.
    pub fn write_vars(&self) -> Result<(), NetError> {
        for p in &self.params {
            let t = Tensor::from_slice(&p.value, p.shape.as_slice(), &Device::Cpu)
                .map_err(NetError::candle("building an updated parameter"))?;
            p.var
                .set(&t)
                .map_err(NetError::candle("writing an updated parameter"))?;
        }
        Ok(())
    }

    /// Clips the gradients `grads[i]` of parameter `i` (one per parameter, as long as it)
    /// and takes the Adam step on the host copy, reading them in place.
    fn apply(&mut self, grads: &[Vec<f32>], lr: f64, max_grad_norm: f64) -> Result<f64, NetError> {
        let sq: f64 = grads.iter().map(|g| sum_squares(g)).sum();
        let norm = sq.sqrt();
        if !norm.is_finite() {
            return Err(NetError::NonFiniteGradNorm { norm });
        }
        self.step += 1;
        let t = self.step as i32;
        let k = StepConsts {
            clip: (max_grad_norm / (norm + 1e-6)).min(1.0) as f32,
            step_size: (lr / (1.0 - BETA1.powi(t))) as f32,
            bc2_sqrt: (1.0 - BETA2.powi(t)).sqrt() as f32,
            b1: BETA1 as f32,
            b2: BETA2 as f32,
            eps: self.eps as f32,
        };
        for (p, g) in self.params.iter_mut().zip(grads) {
            update(&mut p.value, &mut p.m, &mut p.v, g, &k);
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

/// The scalars of one Adam step.
struct StepConsts {
    clip: f32,
    step_size: f32,
    bc2_sqrt: f32,
    b1: f32,
    b2: f32,
    eps: f32,
}

multiversion!(
    /// Σ g² in f64 with 8 partial sums (combined pairwise, then the tail in order), so the
    /// loop vectorizes — compiled for AVX-512 or AVX2 where the CPU has them: a fixed order,
    /// the same bits on every CPU.
    fn sum_squares(g: &[f32]) -> f64 => sum_squares_base
);

#[inline(always)]
fn sum_squares_base(g: &[f32]) -> f64 {
    let mut acc = [0.0f64; 8];
    let chunks = g.chunks_exact(8);
    let tail = chunks.remainder();
    for c in chunks {
        for k in 0..8 {
            acc[k] += f64::from(c[k]) * f64::from(c[k]);
        }
    }
    let mut s = ((acc[0] + acc[4]) + (acc[2] + acc[6])) + ((acc[1] + acc[5]) + (acc[3] + acc[7]));
    for &x in tail {
        s += f64::from(x) * f64::from(x);
    }
    s
}

multiversion!(
    /// One parameter's Adam step (see the module doc), compiled for AVX-512 or AVX2 where the
    /// CPU has them: lane-wise IEEE arithmetic (no fused operations), so the bits do not depend
    /// on the instruction set.
    fn update(x: &mut [f32], m: &mut [f32], v: &mut [f32], g: &[f32], k: &StepConsts) => update_base
);

#[inline(always)]
fn update_base(x: &mut [f32], m: &mut [f32], v: &mut [f32], g: &[f32], k: &StepConsts) {
    let n = x.len().min(m.len()).min(v.len()).min(g.len());
    let (x, m, v, g) = (&mut x[..n], &mut m[..n], &mut v[..n], &g[..n]);
    for i in 0..n {
        let gi = g[i] * k.clip;
        m[i] = flush_subnormal(k.b1 * m[i] + (1.0 - k.b1) * gi);
        v[i] = flush_subnormal(k.b2 * v[i] + (1.0 - k.b2) * gi * gi);
        x[i] -= k.step_size * m[i] / (v[i].sqrt() / k.bc2_sqrt + k.eps);
    }
}

/// `x`, or 0 where `x` is subnormal (see the module doc); a select, so the loop vectorizes.
#[inline(always)]
fn flush_subnormal(x: f32) -> f32 {
    if x.abs() < f32::MIN_POSITIVE {
        0.0
    } else {
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_vectorized_step_and_norm_give_the_plain_loops_bits() {
        let n = 1003;
        let r = |seed: u32| -> Vec<f32> { (0..n).map(|i| ((i as f32 + seed as f32) * 0.731).sin() * 0.3).collect() };
        let k = StepConsts { clip: 0.7, step_size: 3e-4, bc2_sqrt: 0.05, b1: 0.9, b2: 0.999, eps: 1e-5 };
        let (g, mut x1, mut m1) = (r(1), r(2), r(3));
        let mut v1: Vec<f32> = r(4).iter().map(|x| x * x).collect();
        let (mut x2, mut m2, mut v2) = (x1.clone(), m1.clone(), v1.clone());
        update(&mut x1, &mut m1, &mut v1, &g, &k);
        update_base(&mut x2, &mut m2, &mut v2, &g, &k);
        assert_eq!((x1, m1, v1), (x2, m2, v2));
        let plain: f64 = g.iter().map(|&x| f64::from(x) * f64::from(x)).sum();
        assert!((sum_squares(&g) - plain).abs() < 1e-12 * plain);
        assert_eq!(sum_squares(&g).to_bits(), sum_squares_base(&g).to_bits());
    }

    #[test]
    fn moments_stuck_in_the_subnormal_range_become_zero() {
        let tiny = f32::from_bits(4); // 5.6e-45, the fourth smallest subnormal
        assert_eq!(0.9 * tiny, tiny, "without the flush the decay would stay there for good");
        let k = StepConsts { clip: 1.0, step_size: 1e-3, bc2_sqrt: 0.5, b1: 0.9, b2: 0.999, eps: 1e-5 };
        let (mut x, mut m, mut v) = (vec![0.5f32, 0.5], vec![tiny, 1e-3], vec![tiny, 1e-6]);
        update(&mut x, &mut m, &mut v, &[0.0, 0.0], &k);
        assert_eq!((m[0], v[0], x[0]), (0.0, 0.0, 0.5));
        // Normal moments decay as before.
        assert_eq!((m[1], v[1]), (0.9 * 1e-3, 0.999 * 1e-6));
        assert!(x[1] < 0.5);
    }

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
