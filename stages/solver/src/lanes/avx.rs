//! The lane passes on AVX2 registers (x86-64-v3, picked at run time where AVX-512 is not),
//! a 16-lane block in two `ymm` registers. The same operations in the same order as
//! [`super::portable`] and [`super::avx512`], so the same bits: no fused multiply–add, IEEE
//! division and square root, `maxps`/`cmpltps` semantics written out there.

use super::*;
use std::arch::x86_64::*;

/// Sixteen f32 lanes, as two registers (lanes 0–7, 8–15).
#[derive(Debug, Clone, Copy)]
pub(crate) struct FV(__m256, __m256);

/// Sixteen lane masks (all bits set: true), as two float registers.
#[derive(Debug, Clone, Copy)]
pub(crate) struct MV(__m256, __m256);

const _: () = assert!(L == 16, "the AVX2 lanes are two ymm registers");

// SAFETY (every `unsafe` block below): these run only inside the `#[target_feature]`
// functions at the end of this file, which run only where `Isa::v3` found AVX2.

macro_rules! binop {
    ($tr:ident, $f:ident, $intr:ident) => {
        impl std::ops::$tr for FV {
            type Output = FV;
            #[inline(always)]
            fn $f(self, o: FV) -> FV {
                unsafe { FV($intr(self.0, o.0), $intr(self.1, o.1)) }
            }
        }
    };
}
binop!(Add, add, _mm256_add_ps);
binop!(Sub, sub, _mm256_sub_ps);
binop!(Mul, mul, _mm256_mul_ps);
binop!(Div, div, _mm256_div_ps);

/// Half a block.
const H: usize = L / 2;

/// Lanes k < n of one register, as integers.
#[inline(always)]
fn first_half(n: i32) -> __m256i {
    unsafe {
        _mm256_cmpgt_epi32(
            _mm256_set1_epi32(n),
            _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7),
        )
    }
}

/// Adds the first `n` (< 8) lanes of `x` into `p[..n]`, masked.
///
/// # Safety
/// As [`FV::add_into`].
#[inline(always)]
unsafe fn add_half_masked(x: __m256, p: *mut f32, n: usize) {
    unsafe {
        // Masked lanes are neither read nor written (`vmaskmovps`).
        let k = first_half(n as i32);
        _mm256_maskstore_ps(p, k, _mm256_add_ps(_mm256_maskload_ps(p, k), x));
    }
}

impl FV {
    #[inline(always)]
    fn splat(x: f32) -> FV {
        unsafe { FV(_mm256_set1_ps(x), _mm256_set1_ps(x)) }
    }
    #[inline(always)]
    fn zero() -> FV {
        unsafe { FV(_mm256_setzero_ps(), _mm256_setzero_ps()) }
    }
    /// Sixteen consecutive values from `v[j..]`.
    ///
    /// # Safety
    /// `j + L <= v.len()`.
    #[inline(always)]
    unsafe fn load(v: &[f32], j: usize) -> FV {
        debug_assert!(j + L <= v.len());
        unsafe {
            let p = v.as_ptr().add(j);
            FV(_mm256_loadu_ps(p), _mm256_loadu_ps(p.add(H)))
        }
    }
    #[inline(always)]
    fn sqrt(self) -> FV {
        unsafe { FV(_mm256_sqrt_ps(self.0), _mm256_sqrt_ps(self.1)) }
    }
    /// `self` where `self > o`, else `o` (`maxps`).
    #[inline(always)]
    fn max(self, o: FV) -> FV {
        unsafe { FV(_mm256_max_ps(self.0, o.0), _mm256_max_ps(self.1, o.1)) }
    }
    #[inline(always)]
    fn lt(self, o: FV) -> MV {
        unsafe {
            MV(
                _mm256_cmp_ps::<_CMP_LT_OQ>(self.0, o.0),
                _mm256_cmp_ps::<_CMP_LT_OQ>(self.1, o.1),
            )
        }
    }
    /// The lanes' sum in f64, in lane order.
    #[inline(always)]
    fn sum(self) -> f64 {
        let mut a = [0f32; L];
        unsafe {
            _mm256_storeu_ps(a.as_mut_ptr(), self.0);
            _mm256_storeu_ps(a.as_mut_ptr().add(H), self.1);
        }
        a.iter().fold(0.0, |s, &x| s + f64::from(x))
    }
    /// Adds the first `n` lanes into `p[..n]` (all sixteen at once where `n ≥ L`; masked
    /// otherwise, so nothing past `p[n - 1]` is read or written).
    ///
    /// # Safety
    /// `p[..n.min(L)]` is valid for reads and writes, and no other thread reaches it.
    #[inline(always)]
    unsafe fn add_into(self, p: *mut f32, n: usize) {
        unsafe {
            if n >= H {
                _mm256_storeu_ps(p, _mm256_add_ps(_mm256_loadu_ps(p), self.0));
                let q = p.add(H);
                if n >= L {
                    _mm256_storeu_ps(q, _mm256_add_ps(_mm256_loadu_ps(q), self.1));
                } else if n > H {
                    add_half_masked(self.1, q, n - H);
                }
            } else {
                add_half_masked(self.0, p, n);
            }
        }
    }
}

impl MV {
    /// Lanes k < n.
    #[inline(always)]
    fn first(n: i32) -> MV {
        unsafe {
            MV(
                _mm256_castsi256_ps(first_half(n)),
                _mm256_castsi256_ps(first_half(n - H as i32)),
            )
        }
    }
    #[inline(always)]
    fn and(self, o: MV) -> MV {
        unsafe { MV(_mm256_and_ps(self.0, o.0), _mm256_and_ps(self.1, o.1)) }
    }
    #[inline(always)]
    fn any(self) -> bool {
        unsafe { _mm256_movemask_ps(_mm256_or_ps(self.0, self.1)) != 0 }
    }
    #[inline(always)]
    fn count(self) -> u32 {
        unsafe { _mm256_movemask_ps(self.0).count_ones() + _mm256_movemask_ps(self.1).count_ones() }
    }
    /// `a` where set, `b` elsewhere.
    #[inline(always)]
    fn select(self, a: FV, b: FV) -> FV {
        unsafe {
            FV(
                _mm256_blendv_ps(b.0, a.0, self.0),
                _mm256_blendv_ps(b.1, a.1, self.1),
            )
        }
    }
}

include!("passes.rs");
include!("bodies.rs");

simd_entry_points!(
    "avx2,fma,bmi1,bmi2,lzcnt,popcnt,sse4.1,sse4.2",
    "The CPU has AVX2 and FMA."
);
