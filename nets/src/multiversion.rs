//! One loop compiled for several instruction sets, picked at run time.
//!
//! The element-wise kernels here (tanh, Adam's step, the bias sums) are plain Rust loops that
//! LLVM vectorizes; built for the baseline x86-64 target they get SSE2 only. [`multiversion!`]
//! compiles such a loop once more for AVX-512F and once for AVX2 and dispatches on the CPU's
//! features, so the same source runs 8 or 16 lanes wide where the CPU has them. The loops are
//! lane-wise IEEE arithmetic (Rust never fuses `*` and `+`), so every version gives the same
//! bits.

/// Defines `fn $name(args) [-> ret]` that runs `$base(args)` compiled for AVX-512F where the
/// CPU has it, else for AVX2, else for the baseline target. `$base` should be `#[inline(always)]` so
/// each version gets its own copy of the loop.
macro_rules! multiversion {
    ($(#[$meta:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) => $base:ident) => {
        multiversion!($(#[$meta])* $vis fn $name($($arg: $ty),*) -> () => $base);
    };
    ($(#[$meta:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) -> $ret:ty => $base:ident) => {
        $(#[$meta])*
        $vis fn $name($($arg: $ty),*) -> $ret {
            #[cfg(target_arch = "x86_64")]
            {
                /// # Safety
                ///
                /// The CPU must support AVX-512F.
                #[target_feature(enable = "avx512f")]
                unsafe fn avx512($($arg: $ty),*) -> $ret {
                    $base($($arg),*)
                }
                /// # Safety
                ///
                /// The CPU must support AVX2.
                #[target_feature(enable = "avx2")]
                unsafe fn avx2($($arg: $ty),*) -> $ret {
                    $base($($arg),*)
                }
                if std::is_x86_feature_detected!("avx512f") {
                    // SAFETY: the CPU supports AVX-512F (checked just above).
                    return unsafe { avx512($($arg),*) };
                }
                if std::is_x86_feature_detected!("avx2") {
                    // SAFETY: the CPU supports AVX2 (checked just above).
                    return unsafe { avx2($($arg),*) };
                }
            }
            $base($($arg),*)
        }
    };
}

pub(crate) use multiversion;
