//! Transposing a layer's weight `W [rows × cols]` (row-major, as stored) into `Wᵀ` with rows
//! `ld` apart: what [`HostMlp`](crate::HostMlp)'s forward pass multiplies by, rebuilt after
//! every optimizer step. Element by element that is a strided store per weight (~6
//! instructions each, 7 % of a PPO update's); here 8 × 8 blocks go through AVX registers
//! (8 loads, 24 shuffles, 8 stores per 64 weights) and only the ragged edges element-wise.
//! Pure data movement: the result is the same bits on every path.

/// `dst[p * ld + o] = w[o * cols + p]` for every `o < rows`, `p < cols`; nothing else of `dst`
/// is written.
///
/// # Panics
///
/// If `w` is shorter than `rows × cols`, `ld < rows`, or `dst` too short for `cols` rows of
/// `ld` (a caller's bug: the sizes come from a validated spec).
pub fn transpose_into(w: &[f32], rows: usize, cols: usize, dst: &mut [f32], ld: usize) {
    if rows == 0 || cols == 0 {
        return;
    }
    assert!(w.len() >= rows * cols && ld >= rows && dst.len() >= (cols - 1) * ld + rows, "transpose: [{rows} × {cols}] into rows of {ld} does not fit");
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU has AVX (checked just above); the extents were checked above.
        let (r8, c8) = unsafe { avx::blocks(w, rows, cols, dst, ld) };
        edges(w, rows, cols, dst, ld, r8, c8);
        return;
    }
    edges(w, rows, cols, dst, ld, 0, 0);
}

/// The elements outside the top-left `r8 × c8` block (all of them for `(0, 0)`), one by one.
fn edges(w: &[f32], rows: usize, cols: usize, dst: &mut [f32], ld: usize, r8: usize, c8: usize) {
    for o in 0..rows {
        let from = if o < r8 { c8 } else { 0 };
        for p in from..cols {
            dst[p * ld + o] = w[o * cols + p];
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod avx {
    use std::arch::x86_64::*;

    /// Transposes the whole 8 × 8 blocks of the top-left corner; returns its extent `(rows,
    /// cols)`, both multiples of 8.
    ///
    /// # Safety
    ///
    /// The CPU has AVX; `w` holds `rows × cols` and `dst` `cols` rows of `ld ≥ rows`.
    #[target_feature(enable = "avx")]
    pub(super) unsafe fn blocks(w: &[f32], rows: usize, cols: usize, dst: &mut [f32], ld: usize) -> (usize, usize) {
        let (r8, c8) = (rows / 8 * 8, cols / 8 * 8);
        let (src, out) = (w.as_ptr(), dst.as_mut_ptr());
        for o in (0..r8).step_by(8) {
            for p in (0..c8).step_by(8) {
                let mut r = [_mm256_setzero_ps(); 8];
                for (i, v) in r.iter_mut().enumerate() {
                    *v = _mm256_loadu_ps(src.add((o + i) * cols + p));
                }
                for (j, v) in block(r).into_iter().enumerate() {
                    _mm256_storeu_ps(out.add((p + j) * ld + o), v);
                }
            }
        }
        (r8, c8)
    }

    /// The transpose of the 8 × 8 matrix whose rows are `r`: pairs of rows interleaved, then
    /// pairs of pairs, then the 128-bit halves exchanged.
    #[inline]
    #[target_feature(enable = "avx")]
    unsafe fn block(r: [__m256; 8]) -> [__m256; 8] {
        let t: [__m256; 8] = [
            _mm256_unpacklo_ps(r[0], r[1]),
            _mm256_unpackhi_ps(r[0], r[1]),
            _mm256_unpacklo_ps(r[2], r[3]),
            _mm256_unpackhi_ps(r[2], r[3]),
            _mm256_unpacklo_ps(r[4], r[5]),
            _mm256_unpackhi_ps(r[4], r[5]),
            _mm256_unpacklo_ps(r[6], r[7]),
            _mm256_unpackhi_ps(r[6], r[7]),
        ];
        let q: [__m256; 8] = [
            _mm256_shuffle_ps::<0x44>(t[0], t[2]),
            _mm256_shuffle_ps::<0xEE>(t[0], t[2]),
            _mm256_shuffle_ps::<0x44>(t[1], t[3]),
            _mm256_shuffle_ps::<0xEE>(t[1], t[3]),
            _mm256_shuffle_ps::<0x44>(t[4], t[6]),
            _mm256_shuffle_ps::<0xEE>(t[4], t[6]),
            _mm256_shuffle_ps::<0x44>(t[5], t[7]),
            _mm256_shuffle_ps::<0xEE>(t[5], t[7]),
        ];
        [
            _mm256_permute2f128_ps::<0x20>(q[0], q[4]),
            _mm256_permute2f128_ps::<0x20>(q[1], q[5]),
            _mm256_permute2f128_ps::<0x20>(q[2], q[6]),
            _mm256_permute2f128_ps::<0x20>(q[3], q[7]),
            _mm256_permute2f128_ps::<0x31>(q[0], q[4]),
            _mm256_permute2f128_ps::<0x31>(q[1], q[5]),
            _mm256_permute2f128_ps::<0x31>(q[2], q[6]),
            _mm256_permute2f128_ps::<0x31>(q[3], q[7]),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every shape the default networks have, and ragged ones, against the definition; the
    /// padding of `dst` is left alone.
    #[test]
    fn matches_the_definition_and_leaves_the_padding() {
        for &(rows, cols) in &[(64usize, 23usize), (64, 64), (7, 64), (1, 64), (64, 30), (9, 17), (8, 8), (16, 3), (1, 1), (0, 5)] {
            let w: Vec<f32> = (0..rows * cols).map(|i| i as f32 * 0.5 - 3.0).collect();
            let ld = rows.div_ceil(16).max(1) * 16 + 1;
            let mut dst = vec![f32::NAN; cols * ld];
            transpose_into(&w, rows, cols, &mut dst, ld);
            for p in 0..cols {
                for o in 0..ld {
                    let got = dst[p * ld + o];
                    if o < rows {
                        assert_eq!(got.to_bits(), w[o * cols + p].to_bits(), "[{rows} × {cols}] ({o}, {p})");
                    } else {
                        assert!(got.is_nan(), "[{rows} × {cols}]: padding ({p}, {o}) written");
                    }
                }
            }
        }
    }

    #[test]
    #[should_panic(expected = "does not fit")]
    fn a_short_destination_is_a_bug_caught_before_any_write() {
        let mut dst = [0.0f32; 10];
        transpose_into(&[1.0; 12], 3, 4, &mut dst, 3);
    }
}
