//! The tanh every network here uses: a branch-free rational approximation, as a scalar
//! function ([`tanh_f32`]) for the actors' plain-Rust forward pass and as a candle op with its
//! own backward ([`tanh`]) for training, so both compute bit-identical activations.
//!
//! Why not candle's `Tensor::tanh`: on the CPU backend it calls libm `tanhf` per element
//! (~10 ns/element on one core), which dominates a PPO minibatch. `2·sigmoid(2x) − 1` through
//! `candle_nn::ops::sigmoid` is ~4× faster but takes three tensor passes forward and more
//! backward. This op takes one pass each way: the forward is the [13/6] rational approximation
//! Eigen uses for `tanh` (the polynomials vectorize; ~0.9 ns/element, absolute error below
//! 5e-7, |result| <= 1), and the backward is one fused pass `grad · (1 − y²)` over the saved
//! output. See `examples/bench_nets.rs` for the measurement.

use candle_core::backend::BackendStorage;
use candle_core::{CpuStorage, CustomOp1, CustomOp2, Layout, Shape, Tensor};
use crate::multiversion::multiversion;

/// Inputs beyond ±this saturate: the approximation is exactly ±1 (to f32) there.
const CLAMP: f32 = 7.905_311;

/// tanh(x) to within 5e-7 absolute; NaN in, NaN out; ±inf give ±1.
// The coefficients are Eigen's, digit for digit; `max`/`min` rather than `clamp`, see below.
#[allow(clippy::excessive_precision, clippy::manual_clamp)]
#[inline(always)]
pub fn tanh_f32(x: f32) -> f32 {
    // `max`/`min` (not `clamp`) keep this branch-free so loops over it vectorize; they map NaN
    // to the bound, so NaN is put back at the end with a select.
    let c = x.max(-CLAMP).min(CLAMP);
    let x2 = c * c;
    // Odd numerator polynomial, Horner in x². Plain `*` and `+` (Rust never fuses them), so the
    // result does not depend on the build's target features: actor and learner agree.
    let mut p = x2 * -2.760_768_5e-16 + 2.000_187_9e-13;
    p = x2 * p + -8.604_671_5e-11;
    p = x2 * p + 5.122_297e-8;
    p = x2 * p + 1.485_722_4e-5;
    p = x2 * p + 6.372_619_3e-4;
    p = x2 * p + 4.893_524_6e-3;
    p *= c;
    // Even denominator polynomial.
    let mut q = x2 * 1.198_258_4e-6 + 1.185_347_1e-4;
    q = x2 * q + 2.268_434_6e-3;
    q = x2 * q + 4.893_525_2e-3;
    let y = p / q;
    if x.is_nan() {
        x
    } else {
        y
    }
}

/// [`tanh_f32`] of every element of `xs`, in place.
#[inline(always)]
pub fn tanh_in_place(xs: &mut [f32]) {
    for x in xs {
        *x = tanh_f32(*x);
    }
}

multiversion!(
    /// [`tanh_f32`] of each element of `src` into `dst` (the shorter length), compiled for
    /// AVX-512 or AVX2 where the CPU has them (bit-identical: the function is lane-wise). Out
    /// of place on purpose: in place, the NaN pass-through becomes a masked store, ~3× slower.
    pub fn tanh_into(src: &[f32], dst: &mut [f32]) => tanh_into_base
);

#[inline(always)]
fn tanh_into_base(src: &[f32], dst: &mut [f32]) {
    for (d, &x) in dst.iter_mut().zip(src) {
        *d = tanh_f32(x);
    }
}

multiversion!(
    /// tanh's backward in place: `g ← g · (1 − y²)` for each pair of `gs` and the saved
    /// outputs `ys`, compiled for AVX-512 or AVX2 where the CPU has them (lane-wise: the same
    /// bits on each).
    pub fn tanh_backward_in_place(gs: &mut [f32], ys: &[f32]) => tanh_backward_base
);

#[inline(always)]
fn tanh_backward_base(gs: &mut [f32], ys: &[f32]) {
    for (g, &y) in gs.iter_mut().zip(ys) {
        *g *= 1.0 - y * y;
    }
}

fn tanh_vec(xs: &[f32]) -> Vec<f32> {
    let mut out = vec![0.0; xs.len()];
    tanh_into(xs, &mut out);
    out
}

fn tanh_grad_vec(ys: &[f32], gs: &[f32]) -> Vec<f32> {
    let n = ys.len().min(gs.len());
    let mut out = gs[..n].to_vec();
    tanh_backward_in_place(&mut out, &ys[..n]);
    out
}

/// tanh of a tensor, with gradient: [`tanh_f32`] elementwise. F32 CPU tensors only.
pub fn tanh(x: &Tensor) -> candle_core::Result<Tensor> {
    x.apply_op1(TanhOp)
}

/// The forward op.
struct TanhOp;

impl CustomOp1 for TanhOp {
    fn name(&self) -> &'static str {
        "trgail-tanh"
    }

    fn cpu_fwd(
        &self,
        storage: &CpuStorage,
        layout: &Layout,
    ) -> candle_core::Result<(CpuStorage, Shape)> {
        let CpuStorage::F32(xs) = storage else {
            candle_core::bail!("trgail-tanh: f32 only, got {:?}", storage.dtype())
        };
        let ys = match layout.contiguous_offsets() {
            Some((start, end)) => tanh_vec(&xs[start..end]),
            None => candle_core::cpu_backend::unary_map(xs, layout, tanh_f32),
        };
        Ok((CpuStorage::F32(ys), layout.shape().clone()))
    }

    fn bwd(
        &self,
        _arg: &Tensor,
        res: &Tensor,
        grad_res: &Tensor,
    ) -> candle_core::Result<Option<Tensor>> {
        // d tanh(x)/dx = 1 − tanh(x)², from the saved output.
        Ok(Some(res.apply_op2_no_bwd(grad_res, &TanhGradOp)?))
    }
}

/// `grad · (1 − y²)` in one pass: lhs = y (the forward output), rhs = grad.
struct TanhGradOp;

impl CustomOp2 for TanhGradOp {
    fn name(&self) -> &'static str {
        "trgail-tanh-grad"
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &Layout,
        s2: &CpuStorage,
        l2: &Layout,
    ) -> candle_core::Result<(CpuStorage, Shape)> {
        let (CpuStorage::F32(ys), CpuStorage::F32(gs)) = (s1, s2) else {
            candle_core::bail!("trgail-tanh-grad: f32 only")
        };
        if l1.shape() != l2.shape() {
            candle_core::bail!(
                "trgail-tanh-grad: shapes {:?} and {:?} differ",
                l1.shape(),
                l2.shape()
            )
        }
        let f = |y: f32, g: f32| g * (1.0 - y * y);
        let out = match (l1.contiguous_offsets(), l2.contiguous_offsets()) {
            (Some((a0, a1)), Some((b0, b1))) => tanh_grad_vec(&ys[a0..a1], &gs[b0..b1]),
            _ => candle_core::cpu_backend::binary_map(l1, l2, ys, gs, f),
        };
        Ok((CpuStorage::F32(out), l1.shape().clone()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::{Device, Var};

    #[test]
    fn close_to_tanh_everywhere() {
        let mut worst = 0f64;
        let mut x = -12.0f32;
        while x < 12.0 {
            let err = (f64::from(tanh_f32(x)) - f64::from(x).tanh()).abs();
            worst = worst.max(err);
            assert!(tanh_f32(x).abs() <= 1.0);
            x += 1e-3;
        }
        assert!(worst < 5e-7, "{worst}");
        assert_eq!(tanh_f32(0.0), 0.0);
        assert_eq!(tanh_f32(f32::INFINITY), 1.0);
        assert_eq!(tanh_f32(f32::NEG_INFINITY), -1.0);
        assert!(tanh_f32(f32::NAN).is_nan());
        assert_eq!(tanh_f32(-3.0), -tanh_f32(3.0));
    }

    #[test]
    fn op_matches_scalar_and_gradient_is_one_minus_y_squared() {
        let xs: Vec<f32> = (0..24).map(|i| (i as f32 - 12.0) * 0.4).collect();
        let x = Var::from_slice(&xs, (4, 6), &Device::Cpu).unwrap();
        // A strided (transposed) input takes the non-contiguous path.
        for input in [x.as_tensor().clone(), x.as_tensor().t().unwrap()] {
            let y = tanh(&input).unwrap();
            let want: Vec<f32> = input
                .flatten_all()
                .unwrap()
                .to_vec1::<f32>()
                .unwrap()
                .into_iter()
                .map(tanh_f32)
                .collect();
            assert_eq!(y.flatten_all().unwrap().to_vec1::<f32>().unwrap(), want);
        }
        // The dispatched (AVX2 where present) and baseline loops agree bit for bit.
        let xs_long: Vec<f32> = (0..1000).map(|i| (i as f32 - 500.0) * 0.017).collect();
        let mut base = xs_long.clone();
        tanh_in_place(&mut base);
        assert_eq!(tanh_vec(&xs_long), base);
        let mut base = xs_long.clone();
        tanh_backward_base(&mut base, &xs_long);
        assert_eq!(tanh_grad_vec(&xs_long, &xs_long), base);
        // d/dx sum(3 · tanh(x)) = 3 (1 − tanh²(x)).
        let loss = (tanh(x.as_tensor()).unwrap() * 3.0)
            .unwrap()
            .sum_all()
            .unwrap();
        let grads = loss.backward().unwrap();
        let g = grads.get(x.as_tensor()).unwrap().flatten_all().unwrap();
        for (gi, &xi) in g.to_vec1::<f32>().unwrap().iter().zip(&xs) {
            let want = 3.0 * (1.0 - f64::from(xi).tanh().powi(2));
            assert!(
                (f64::from(*gi) - want).abs() < 3e-6,
                "{gi} vs {want} at {xi}"
            );
        }
    }
}
