//! `y = x · Wᵀ + b` as one candle op with a lean backward.
//!
//! The plain composition (`x.matmul(&w.t())?.broadcast_add(&b)`) costs a PPO minibatch step
//! three things this op avoids: candle reduces the bias gradient over the batch with a generic
//! strided `sum_keepdim` (that alone took ~30% of the step), it always computes the gradient of
//! `x` (a wasted GEMM for the first layer, whose input is data), and `W`'s gradient arrives
//! through the transpose as a strided add. Here the forward is candle's own CPU GEMM plus a bias
//! pass, and the backward gives `∂x = g · W` (only when `x` tracks gradients),
//! `∂W = gᵀ · x` and `∂b = Σ_rows g` (a contiguous pass, accumulated in row order).

use candle_core::backend::BackendStorage;
use candle_core::{CpuStorage, CustomOp1, CustomOp3, Layout, Shape, Tensor};

/// x: [B, in] · weight: [out, in]ᵀ + bias: [out] → [B, out], with gradients for all three.
/// F32 CPU tensors; `bias` must be contiguous (a `VarMap` variable is).
pub fn linear(x: &Tensor, weight: &Tensor, bias: &Tensor) -> candle_core::Result<Tensor> {
    x.apply_op3(weight, bias, Linear)
}

/// Column sums of a [B, n] f32 tensor: [n] (no gradient).
pub fn sum_rows(x: &Tensor) -> candle_core::Result<Tensor> {
    x.contiguous()?.apply_op1_no_bwd(&SumRows)
}

/// `(rows, cols)` of a rank-2 layout.
fn dims2(l: &Layout, op: &str) -> candle_core::Result<(usize, usize)> {
    match *l.dims() {
        [r, c] => Ok((r, c)),
        ref d => candle_core::bail!("{op}: expected a rank-2 tensor, got shape {d:?}"),
    }
}

struct Linear;

impl CustomOp3 for Linear {
    fn name(&self) -> &'static str {
        "trgail-linear"
    }

    fn cpu_fwd(
        &self,
        x: &CpuStorage,
        lx: &Layout,
        w: &CpuStorage,
        lw: &Layout,
        b: &CpuStorage,
        lb: &Layout,
    ) -> candle_core::Result<(CpuStorage, Shape)> {
        let (m, k) = dims2(lx, self.name())?;
        let (n, kw) = dims2(lw, self.name())?;
        if kw != k || lb.dims() != [n] {
            candle_core::bail!(
                "trgail-linear: x {:?}, weight {:?}, bias {:?} do not fit",
                lx.dims(),
                lw.dims(),
                lb.dims()
            )
        }
        let CpuStorage::F32(bs) = b else {
            candle_core::bail!("trgail-linear: f32 only, got {:?}", b.dtype())
        };
        let Some((b0, b1)) = lb.contiguous_offsets() else {
            candle_core::bail!("trgail-linear: contiguous bias only")
        };
        // x [m, k] · Wᵀ [k, n]: the transposed view of W's layout, as `w.t()` would pass it.
        let mut out = x.matmul(w, (1, m, n, k), lx, &lw.transpose(0, 1)?)?;
        let CpuStorage::F32(ys) = &mut out else {
            candle_core::bail!("trgail-linear: f32 only, got {:?}", out.dtype())
        };
        let bs = &bs[b0..b1];
        for row in ys.chunks_exact_mut(n.max(1)) {
            for (y, &bj) in row.iter_mut().zip(bs) {
                *y += bj;
            }
        }
        Ok((out, Shape::from((m, n))))
    }

    fn bwd(
        &self,
        x: &Tensor,
        w: &Tensor,
        _b: &Tensor,
        _res: &Tensor,
        grad: &Tensor,
    ) -> candle_core::Result<(Option<Tensor>, Option<Tensor>, Option<Tensor>)> {
        // x is data (observations) in the first layer: no one needs its gradient.
        let dx = if x.track_op() {
            Some(grad.matmul(w)?)
        } else {
            None
        };
        Ok((dx, Some(grad.t()?.matmul(x)?), Some(sum_rows(grad)?)))
    }
}

struct SumRows;

impl CustomOp1 for SumRows {
    fn name(&self) -> &'static str {
        "trgail-sum-rows"
    }

    fn cpu_fwd(
        &self,
        storage: &CpuStorage,
        layout: &Layout,
    ) -> candle_core::Result<(CpuStorage, Shape)> {
        let CpuStorage::F32(xs) = storage else {
            candle_core::bail!("trgail-sum-rows: f32 only, got {:?}", storage.dtype())
        };
        let (_, cols) = dims2(layout, self.name())?;
        let Some((start, end)) = layout.contiguous_offsets() else {
            candle_core::bail!("trgail-sum-rows: contiguous input only")
        };
        let mut acc = vec![0.0f32; cols];
        for row in xs[start..end].chunks_exact(cols.max(1)) {
            for (a, &x) in acc.iter_mut().zip(row) {
                *a += x;
            }
        }
        Ok((CpuStorage::F32(acc), Shape::from(cols)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::{Device, Var};

    #[test]
    fn matches_the_plain_composition_forward_and_backward() {
        let dev = Device::Cpu;
        let x = Var::from_slice(&[1.0f32, 2.0, 3.0, 4.0, 5.0, 6.0], (3, 2), &dev).unwrap();
        let w = Var::from_slice(&[0.5f32, -1.0, 2.0, 0.25], (2, 2), &dev).unwrap();
        let b = Var::from_slice(&[10.0f32, -1.0], 2, &dev).unwrap();
        let g = Tensor::new(&[[1.0f32, 2.0], [3.0, 4.0], [5.0, 6.0]], &dev).unwrap();
        let ours = linear(x.as_tensor(), w.as_tensor(), b.as_tensor()).unwrap();
        let plain = x
            .as_tensor()
            .matmul(&w.as_tensor().t().unwrap())
            .unwrap()
            .broadcast_add(b.as_tensor())
            .unwrap();
        // Row 0: (1·0.5 − 2·1 + 10, 1·2 + 2·0.25 − 1) = (8.5, 1.5).
        assert_eq!(ours.to_vec2::<f32>().unwrap()[0], [8.5, 1.5]);
        assert_eq!(
            ours.to_vec2::<f32>().unwrap(),
            plain.to_vec2::<f32>().unwrap()
        );
        // loss = Σ y ⊙ g: ∂x = g·W, ∂W = gᵀ·x, ∂b = column sums of g = (9, 12).
        let ga = (ours * &g).unwrap().sum_all().unwrap().backward().unwrap();
        let gb = (plain * &g).unwrap().sum_all().unwrap().backward().unwrap();
        for v in [&x, &w, &b] {
            let a = ga
                .get(v.as_tensor())
                .unwrap()
                .flatten_all()
                .unwrap()
                .to_vec1::<f32>()
                .unwrap();
            let b = gb
                .get(v.as_tensor())
                .unwrap()
                .flatten_all()
                .unwrap()
                .to_vec1::<f32>()
                .unwrap();
            assert_eq!(a, b);
        }
        assert_eq!(
            ga.get(b.as_tensor()).unwrap().to_vec1::<f32>().unwrap(),
            [9.0, 12.0]
        );
        // Data input: no gradient is computed for it, the weights still get theirs.
        let data = Tensor::new(&[[1.0f32, 2.0]], &dev).unwrap();
        let grads = linear(&data, w.as_tensor(), b.as_tensor())
            .unwrap()
            .sum_all()
            .unwrap()
            .backward()
            .unwrap();
        assert!(grads.get(&data).is_none() && grads.get(w.as_tensor()).is_some());
        // Shapes that do not fit are errors.
        assert!(linear(
            &data,
            &Tensor::zeros((2, 3), candle_core::DType::F32, &dev).unwrap(),
            b.as_tensor()
        )
        .is_err());
    }
}
