//! Small dense matrix products for the learner's minibatch step: `C = init + A · B` on the
//! shapes of the default MLPs (a few hundred rows, inner sizes 1–64), where a general GEMM's
//! packing and dispatch cost as much as the arithmetic.
//!
//! Register-blocked micro-kernels with fused multiply-adds, picked at run time ([`Isa`]):
//! AVX-512F (6 rows × 64 columns, 12 × 32 or 24 × 16 in 24 accumulators), AVX2 + FMA (6 × 16
//! or 12 × 8 in 12), or plain loops elsewhere. `A` is read through two strides, so one kernel serves `A · B` (A
//! row-major) and `Aᵀ · B` (A column-major): the forward pass `X · Wᵀ` (with `Wᵀ` stored),
//! the input gradient `∂Z · W` and the weight gradient `∂Zᵀ · X`.
//!
//! Each output element is `init + Σ_p a(r, p) · b(p, j)` summed in `p` order, so a given ISA
//! computes the same bits on every run (the learner's bit-for-bit resume relies on that);
//! different ISAs differ in rounding (fused or not), not in order.

use crate::multiversion::multiversion;

/// A read-only matrix view: element `(r, p)` is `data[r * row_stride + p * col_stride]`.
#[derive(Debug, Clone, Copy)]
pub struct Strided<'a> {
    /// The elements.
    pub data: &'a [f32],
    /// Rows (`m`).
    pub rows: usize,
    /// Columns (`k`, the reduction).
    pub cols: usize,
    /// Distance between rows.
    pub row_stride: usize,
    /// Distance between columns.
    pub col_stride: usize,
}

impl<'a> Strided<'a> {
    /// A row-major `[rows × cols]` matrix whose rows are `stride` apart.
    pub fn rows(data: &'a [f32], rows: usize, cols: usize, stride: usize) -> Self {
        Self { data, rows, cols, row_stride: stride, col_stride: 1 }
    }

    /// The transpose of a row-major `[cols × rows]` matrix whose rows are `stride` apart:
    /// element `(r, p)` is the stored `(p, r)`.
    pub fn transposed(data: &'a [f32], rows: usize, cols: usize, stride: usize) -> Self {
        Self { data, rows, cols, row_stride: 1, col_stride: stride }
    }

    /// The largest index read, plus one (0 for an empty view).
    fn extent(&self) -> usize {
        if self.rows == 0 || self.cols == 0 {
            0
        } else {
            (self.rows - 1) * self.row_stride + (self.cols - 1) * self.col_stride + 1
        }
    }
}

/// The row-major `[k × n]` right-hand side `B`, rows `stride` apart.
#[derive(Debug, Clone, Copy)]
pub struct RowMajor<'a> {
    /// The elements.
    pub data: &'a [f32],
    /// Distance between rows (≥ the product's `n`).
    pub stride: usize,
}

/// The instruction set a product runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    /// Plain loops (any CPU).
    Scalar,
    /// AVX2 with FMA, 8 lanes.
    Avx2,
    /// AVX-512F, 16 lanes.
    Avx512,
}

impl Isa {
    /// The widest one this CPU has.
    pub fn detect() -> Isa {
        [Isa::Avx512, Isa::Avx2].into_iter().find(|i| i.supported()).unwrap_or(Isa::Scalar)
    }

    /// Every one this CPU can run, narrowest first (for tests and benchmarks).
    pub fn available() -> Vec<Isa> {
        [Isa::Scalar, Isa::Avx2, Isa::Avx512].into_iter().filter(|&i| i.supported()).collect()
    }

    /// Whether this CPU can run it.
    pub fn supported(self) -> bool {
        match self {
            Isa::Scalar => true,
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma"),
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => std::is_x86_feature_detected!("avx512f"),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// Its name, as benchmarks print it.
    pub fn name(self) -> &'static str {
        match self {
            Isa::Scalar => "scalar",
            Isa::Avx2 => "avx2+fma",
            Isa::Avx512 => "avx512f",
        }
    }
}

/// `C[m × n] = init + A · B` with `m = a.rows`, `k = a.cols`, `B` `[k × n]`, `C` row-major
/// with rows `ldc` apart; `bias` (`[n]`, broadcast over rows) is the init, zero without it.
/// Runs on [`Isa::detect`].
///
/// # Panics
///
/// If a view is too short for its shape, or a stride is below `n`: the callers' shapes come
/// from a validated [`NetSpec`](trgail_proto::NetSpec), so that is a bug, never input.
pub fn gemm(a: Strided, b: RowMajor, n: usize, c: &mut [f32], ldc: usize, bias: Option<&[f32]>) {
    gemm_on(Isa::detect(), a, b, n, c, ldc, bias);
}

/// [`gemm`] on a given instruction set, which the CPU must have (see [`Isa::available`]);
/// one it lacks runs as [`Isa::Scalar`].
pub fn gemm_on(isa: Isa, a: Strided, b: RowMajor, n: usize, c: &mut [f32], ldc: usize, bias: Option<&[f32]>) {
    let (m, k) = (a.rows, a.cols);
    if m == 0 || n == 0 {
        return;
    }
    assert!(a.data.len() >= a.extent(), "gemm: A [{m} × {k}] needs {} elements, has {}", a.extent(), a.data.len());
    assert!(k == 0 || b.stride >= n && b.data.len() >= (k - 1) * b.stride + n, "gemm: B [{k} × {n}] does not fit");
    assert!(ldc >= n && c.len() >= (m - 1) * ldc + n, "gemm: C [{m} × {n}] does not fit");
    assert!(bias.is_none_or(|b| b.len() >= n), "gemm: the bias is shorter than n = {n}");
    let job = Job { a, b, n, c: c.as_mut_ptr(), ldc, bias };
    // SAFETY: every index the kernels form is within the extents checked above, and `isa`
    // is only taken when the CPU has it (`Isa::available`).
    let done = unsafe {
        match isa {
            // 16-lane panels, then an 8-lane one for a remainder of 8 or more (AVX-512F
            // CPUs have AVX2 and FMA; the check keeps the claim honest): the same fused
            // multiply-adds in the same order, so the same bits as 16-lane panels there.
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 if isa.supported() => {
                let done = avx512::columns(&job, 0);
                if Isa::Avx2.supported() {
                    avx2::columns(&job, done)
                } else {
                    done
                }
            }
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 if isa.supported() => avx2::columns(&job, 0),
            _ => 0,
        }
    };
    scalar_columns(&job, done, c);
}

/// One product's operands, checked by [`gemm_on`].
struct Job<'a> {
    a: Strided<'a>,
    b: RowMajor<'a>,
    n: usize,
    c: *mut f32,
    ldc: usize,
    bias: Option<&'a [f32]>,
}

/// Columns `from..n` of the product with plain loops (all of it without SIMD).
fn scalar_columns(j: &Job, from: usize, c: &mut [f32]) {
    if from >= j.n {
        return;
    }
    let (a, width) = (&j.a, j.n - from);
    for r in 0..a.rows {
        let row = &mut c[r * j.ldc + from..r * j.ldc + j.n];
        match j.bias {
            Some(bias) => row.copy_from_slice(&bias[from..j.n]),
            None => row.fill(0.0),
        }
        for p in 0..a.cols {
            let av = a.data[r * a.row_stride + p * a.col_stride];
            let brow = &j.b.data[p * j.b.stride + from..p * j.b.stride + from + width];
            for (x, &bv) in row.iter_mut().zip(brow) {
                *x += av * bv;
            }
        }
    }
}

/// A SIMD kernel family: `$lanes`-wide vectors; panels of `$nv` vectors (widest first), each
/// in blocks of `$mr` rows.
macro_rules! simd_kernels {
    ($module:ident, $feature:literal, $vec:ty, $lanes:expr,
     $zero:ident, $load:ident, $store:ident, $set1:ident, $fmadd:ident,
     $( ($nv:expr, $mr:expr) ),+) => {
        #[cfg(target_arch = "x86_64")]
        mod $module {
            use super::Job;
            use std::arch::x86_64::*;

            const LANES: usize = $lanes;

            /// Rows `r0..r0 + MR`, columns `c0..c0 + NV · LANES` of the product, accumulated
            /// in registers over the whole reduction.
            ///
            /// # Safety
            ///
            /// The CPU has the feature; the block lies within the job's checked extents.
            #[target_feature(enable = $feature)]
            unsafe fn block<const MR: usize, const NV: usize>(j: &Job, r0: usize, c0: usize) {
                let (a, b) = (j.a.data.as_ptr(), j.b.data.as_ptr());
                let (rs, cs, ldb) = (j.a.row_stride, j.a.col_stride, j.b.stride);
                let mut acc: [[$vec; NV]; MR] = [[$zero(); NV]; MR];
                if let Some(bias) = j.bias {
                    for v in 0..NV {
                        let bv = $load(bias.as_ptr().add(c0 + v * LANES));
                        for row in acc.iter_mut() {
                            row[v] = bv;
                        }
                    }
                }
                for p in 0..j.a.cols {
                    let bp = b.add(p * ldb + c0);
                    let mut bv: [$vec; NV] = [$zero(); NV];
                    for (v, x) in bv.iter_mut().enumerate() {
                        *x = $load(bp.add(v * LANES));
                    }
                    for (r, row) in acc.iter_mut().enumerate() {
                        let av = $set1(*a.add((r0 + r) * rs + p * cs));
                        for (x, &w) in row.iter_mut().zip(&bv) {
                            *x = $fmadd(av, w, *x);
                        }
                    }
                }
                for (r, row) in acc.iter().enumerate() {
                    let cp = j.c.add((r0 + r) * j.ldc + c0);
                    for (v, &x) in row.iter().enumerate() {
                        $store(cp.add(v * LANES), x);
                    }
                }
            }

            /// Every row of the columns `c0..c0 + NV · LANES`: blocks of `MR` rows, then the
            /// rest in blocks of 8, 4, 2, 1.
            #[target_feature(enable = $feature)]
            unsafe fn panel<const NV: usize, const MR: usize>(j: &Job, c0: usize) {
                let m = j.a.rows;
                let mut r0 = 0;
                while r0 + MR <= m {
                    block::<MR, NV>(j, r0, c0);
                    r0 += MR;
                }
                while r0 + 8 <= m {
                    block::<8, NV>(j, r0, c0);
                    r0 += 8;
                }
                if r0 + 4 <= m {
                    block::<4, NV>(j, r0, c0);
                    r0 += 4;
                }
                if r0 + 2 <= m {
                    block::<2, NV>(j, r0, c0);
                    r0 += 2;
                }
                if r0 < m {
                    block::<1, NV>(j, r0, c0);
                }
            }

            /// The product's columns from `from` on in whole vectors, widest panels first;
            /// returns where it stopped (the columns from there are the caller's).
            ///
            /// # Safety
            ///
            /// The CPU has the feature; the job's extents were checked.
            #[target_feature(enable = $feature)]
            pub(super) unsafe fn columns(j: &Job, from: usize) -> usize {
                let mut c0 = from;
                $(
                    while c0 + $nv * LANES <= j.n {
                        panel::<{ $nv }, { $mr }>(j, c0);
                        c0 += $nv * LANES;
                    }
                )+
                c0
            }
        }
    };
}

// Blocks of 24 accumulators where the registers allow it (32 vector registers with AVX-512,
// 16 with AVX2: 12 there): enough independent FMA chains to hide their latency, few enough
// loads per FMA (the column vectors, one broadcast per row) to keep the FMA units busy.
simd_kernels!(avx512, "avx512f", __m512, 16,
    _mm512_setzero_ps, _mm512_loadu_ps, _mm512_storeu_ps, _mm512_set1_ps, _mm512_fmadd_ps,
    (4, 6), (2, 12), (1, 24));
simd_kernels!(avx2, "avx2,fma", __m256, 8,
    _mm256_setzero_ps, _mm256_loadu_ps, _mm256_storeu_ps, _mm256_set1_ps, _mm256_fmadd_ps,
    (2, 6), (1, 12));

/// `out[j] = Σ_r m[r · ld + j]` over the first `rows` rows, for `j < out.len()`, summed in
/// row order from 0 (the same bits as the plain loop): a bias gradient `∂b = ∂Zᵀ · 1`.
/// Columns go 16 at a time through accumulators that stay in registers, compiled for
/// AVX-512 or AVX2 where the CPU has them; `ld` must be a whole number of 16-column blocks at
/// least `out.len()` wide, as [`padded`] gives (the lanes beyond `out.len()` are read, not
/// kept).
///
/// # Panics
///
/// If `ld` is not a multiple of 16 at least `out.len()`, or `m` is shorter than `rows × ld`.
pub fn column_sums(m: &[f32], rows: usize, ld: usize, out: &mut [f32]) {
    assert!(ld.is_multiple_of(16) && ld >= out.len() && m.len() >= rows * ld, "column sums: {rows} rows of {ld} for {} columns do not fit", out.len());
    column_sums_simd(m, rows, ld, out)
}

multiversion!(
    /// [`column_sums`] past its checks.
    fn column_sums_simd(m: &[f32], rows: usize, ld: usize, out: &mut [f32]) => column_sums_base
);

#[inline(always)]
fn column_sums_base(m: &[f32], rows: usize, ld: usize, out: &mut [f32]) {
    for (c0, dst) in (0..out.len()).step_by(16).zip(out.chunks_mut(16)) {
        let mut acc = [0.0f32; 16];
        for row in m.chunks_exact(ld).take(rows) {
            for (a, &x) in acc.iter_mut().zip(&row[c0..c0 + 16]) {
                *a += x;
            }
        }
        dst.copy_from_slice(&acc[..dst.len()]);
    }
}

/// Rounds `n` up to a whole number of the widest vectors (16 floats): the padded row length
/// that lets [`gemm`] run every column in SIMD.
pub fn padded(n: usize) -> usize {
    n.div_ceil(16) * 16
}

/// Rounds `n` up to a whole number of 8-float vectors: the columns to ask of [`gemm`] when
/// only the first `n` are wanted and the rows are [`padded`]. Every one of them runs in SIMD
/// (a remainder of 8 in one 8-lane panel, also on AVX-512), and a 7- or 1-wide output (the
/// policy's and the value's heads) costs half of a 16-wide one.
pub fn vector_cols(n: usize) -> usize {
    n.div_ceil(8) * 8
}

/// Lays `rows` out in `dst` `stride` apart (each row at the start of its slot, the rest of
/// the slot 0): the padded layout [`gemm`] and [`HostMlp`](crate::HostMlp) work on. `dst`
/// ends up `stride × rows` long. One fill of the whole buffer, then each row with
/// [`copy_short`]: a minibatch's rows are a few floats each, and two C-library calls per row
/// (a copy and a fill) cost more than the copying.
///
/// # Panics
///
/// If a row is longer than `stride`.
pub fn pad_rows<'a, I>(rows: I, stride: usize, dst: &mut Vec<f32>)
where
    I: IntoIterator<Item = &'a [f32]>,
    I::IntoIter: ExactSizeIterator,
{
    let rows = rows.into_iter();
    zeroed(dst, rows.len() * stride);
    for (k, row) in rows.enumerate() {
        assert!(row.len() <= stride, "pad_rows: a row of {} is wider than the stride {stride}", row.len());
        copy_short(&mut dst[k * stride..(k + 1) * stride], row);
    }
}

/// `dst[..src.len()] = src` for a short `src` (a row of a few floats) in whole 8-float moves,
/// then 4, 2 and 1: fixed-size moves the compiler writes inline, where a copy of a length
/// only known at run time is a call into the C library's `memcpy`.
///
/// # Panics
///
/// If `dst` is shorter than `src`.
#[inline]
pub fn copy_short(dst: &mut [f32], src: &[f32]) {
    let dst = &mut dst[..src.len()];
    let (mut d8, mut s8) = (dst.chunks_exact_mut(8), src.chunks_exact(8));
    for (d, s) in (&mut d8).zip(&mut s8) {
        d.copy_from_slice(s);
    }
    let (d, s) = (d8.into_remainder(), s8.remainder());
    let mut at = 0;
    for w in [4, 2, 1] {
        if s.len() - at >= w {
            d[at..at + w].copy_from_slice(&s[at..at + w]);
            at += w;
        }
    }
}

/// `buf` as `len` zeros, keeping its allocation (buffers reused between steps whose sizes
/// vary grow to the largest and then stop allocating).
pub fn zeroed(buf: &mut Vec<f32>, len: usize) {
    buf.clear();
    buf.resize(len, 0.0);
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn naive(a: &Strided, b: &RowMajor, n: usize, bias: Option<&[f32]>) -> Vec<f64> {
        let mut out = vec![0.0f64; a.rows * n];
        for r in 0..a.rows {
            for j in 0..n {
                let mut s = bias.map_or(0.0, |b| f64::from(b[j]));
                for p in 0..a.cols {
                    s += f64::from(a.data[r * a.row_stride + p * a.col_stride]) * f64::from(b.data[p * b.stride + j]);
                }
                out[r * n + j] = s;
            }
        }
        out
    }

    #[test]
    fn every_isa_matches_the_definition_on_odd_shapes_and_strides() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(11);
        let mut r = |n: usize| -> Vec<f32> { (0..n).map(|_| rng.random_range(-1.0..1.0)).collect() };
        for isa in Isa::available() {
            for &(m, k, n) in &[(1, 1, 1), (5, 3, 7), (128, 23, 64), (7, 128, 64), (23, 128, 64), (130, 64, 80), (4, 0, 16), (9, 64, 17)] {
                for transposed in [false, true] {
                    let pad = 3;
                    let (data, a) = if transposed {
                        let data = r(k * (m + pad));
                        (data, (m, k, m + pad))
                    } else {
                        let data = r(m * (k + pad));
                        (data, (m, k, k + pad))
                    };
                    let av = if transposed {
                        Strided::transposed(&data, a.0, a.1, a.2)
                    } else {
                        Strided::rows(&data, a.0, a.1, a.2)
                    };
                    let bdata = r(k.max(1) * (n + 2));
                    let bv = RowMajor { data: &bdata, stride: n + 2 };
                    let bias = r(n);
                    for bias in [None, Some(bias.as_slice())] {
                        let ldc = n + 5;
                        let mut c = vec![f32::NAN; m * ldc];
                        gemm_on(isa, av, bv, n, &mut c, ldc, bias);
                        let want = naive(&av, &bv, n, bias);
                        for row in 0..m {
                            for j in 0..n {
                                let (got, w) = (c[row * ldc + j], want[row * n + j]);
                                assert!((f64::from(got) - w).abs() < 1e-4, "{isa:?} {m}×{k}×{n} t={transposed}: [{row},{j}] {got} vs {w}");
                            }
                            // Beyond n the row is untouched.
                            assert!(c[row * ldc + n..row * ldc + ldc].iter().all(|x| x.is_nan()));
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn the_same_isa_gives_the_same_bits_every_time() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(5);
        let a: Vec<f32> = (0..128 * 64).map(|_| rng.random_range(-1.0..1.0)).collect();
        let b: Vec<f32> = (0..64 * 64).map(|_| rng.random_range(-1.0..1.0)).collect();
        for isa in Isa::available() {
            let run = || {
                let mut c = vec![0.0f32; 128 * 64];
                gemm_on(isa, Strided::rows(&a, 128, 64, 64), RowMajor { data: &b, stride: 64 }, 64, &mut c, 64, None);
                c
            };
            assert_eq!(run(), run(), "{isa:?}");
        }
    }

    #[test]
    #[should_panic(expected = "does not fit")]
    fn a_short_output_is_a_bug_caught_before_any_write() {
        let a = [1.0f32; 4];
        let mut c = [0.0f32; 3];
        gemm(Strided::rows(&a, 2, 2, 2), RowMajor { data: &a, stride: 2 }, 2, &mut c, 2, None);
    }

    #[test]
    fn column_sums_are_the_plain_loops_bits() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(8);
        for &(rows, n) in &[(128, 64), (128, 7), (37, 1), (5, 23), (0, 16)] {
            let ld = padded(n);
            let m: Vec<f32> = (0..rows * ld).map(|_| rng.random_range(-1.0..1.0)).collect();
            let mut want = vec![0.0f32; n];
            for row in m.chunks_exact(ld) {
                for (w, &x) in want.iter_mut().zip(row) {
                    *w += x;
                }
            }
            let mut got = vec![f32::NAN; n];
            column_sums(&m, rows, ld, &mut got);
            assert_eq!(got.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), want.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), "{rows} × {n}");
        }
    }

    /// A product of 8 or 24 columns (an 8-lane panel after the 16-lane ones on AVX-512) has
    /// the bits of the same columns computed as part of a wider, 16-aligned product.
    #[test]
    fn eight_lane_remainders_give_the_bits_of_whole_panels() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(9);
        let mut r = |n: usize| -> Vec<f32> { (0..n).map(|_| rng.random_range(-1.0..1.0)).collect() };
        let (m, k, ld) = (37, 64, 32);
        let (a, b, bias) = (r(m * k), r(k * ld), r(ld));
        for isa in Isa::available() {
            for n in [8, 24] {
                let run = |cols: usize| {
                    let mut c = vec![f32::NAN; m * ld];
                    gemm_on(isa, Strided::rows(&a, m, k, k), RowMajor { data: &b, stride: ld }, cols, &mut c, ld, Some(&bias));
                    c.chunks_exact(ld).flat_map(|row| row[..n].iter().map(|x| x.to_bits()).collect::<Vec<_>>()).collect::<Vec<_>>()
                };
                assert_eq!(run(n), run(ld), "{isa:?} n = {n}");
            }
        }
    }

    #[test]
    fn padding_rounds_up_to_sixteen() {
        assert_eq!((vector_cols(1), vector_cols(7), vector_cols(23), vector_cols(64)), (8, 8, 24, 64));
        assert_eq!((padded(1), padded(16), padded(23), padded(64)), (16, 16, 32, 64));
        let mut dst = vec![9.0; 7];
        pad_rows([&[1.0f32, 2.0][..], &[3.0][..]], 3, &mut dst);
        assert_eq!(dst, [1.0, 2.0, 0.0, 3.0, 0.0, 0.0]);
    }

    #[test]
    fn short_copies_of_every_length_copy_exactly_that_prefix() {
        let src: Vec<f32> = (0..40).map(|i| i as f32 + 0.25).collect();
        for n in 0..=40 {
            let mut dst = vec![-1.0f32; 41];
            copy_short(&mut dst, &src[..n]);
            assert_eq!(&dst[..n], &src[..n], "length {n}");
            assert!(dst[n..].iter().all(|&x| x == -1.0), "length {n}: wrote past the copy");
        }
    }

    #[test]
    #[should_panic(expected = "wider than the stride")]
    fn a_row_wider_than_the_stride_is_a_bug() {
        let mut dst = Vec::new();
        pad_rows([&[1.0f32, 2.0, 3.0][..]], 2, &mut dst);
    }

    #[test]
    fn rows_of_every_width_keep_every_value_and_zero_the_rest() {
        // Widths across the 8-float moves and their remainders, each row padded to 48.
        let data: Vec<f32> = (0..41 * 41).map(|i| i as f32 + 0.5).collect();
        let rows: Vec<&[f32]> = (0..=40).map(|w| &data[w * 41..w * 41 + w]).collect();
        let mut dst = vec![f32::NAN; 3];
        pad_rows(rows.iter().copied(), 48, &mut dst);
        assert_eq!(dst.len(), 41 * 48);
        for (w, slot) in dst.chunks_exact(48).enumerate() {
            assert_eq!(&slot[..w], rows[w], "width {w}");
            assert!(slot[w..].iter().all(|&x| x == 0.0), "width {w}: the padding is not zero");
        }
    }
}
