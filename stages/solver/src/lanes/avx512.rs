//! The lane passes on AVX-512 registers (x86-64-v4, picked at run time): one 16-lane `zmm`
//! register a block, masks in mask registers, masked loads and stores at a row's end. The
//! same operations in the same order as [`super::portable`] and [`super::avx`], so the same
//! bits: no fused multiply–add, IEEE division and square root, `maxps`/`cmpltps` semantics
//! written out there.

use super::*;
use std::arch::x86_64::*;

/// Sixteen f32 lanes.
#[derive(Debug, Clone, Copy)]
pub(crate) struct FV(__m512);

/// Sixteen lane masks, one bit a lane.
#[derive(Debug, Clone, Copy)]
pub(crate) struct MV(__mmask16);

const _: () = assert!(L == 16, "the AVX-512 lanes are one zmm register");

// SAFETY (every `unsafe` block below): these run only inside the `#[target_feature]`
// functions at the end of this file, which run only where `Isa::v4` found AVX-512.

macro_rules! binop {
    ($tr:ident, $f:ident, $intr:ident) => {
        impl std::ops::$tr for FV {
            type Output = FV;
            #[inline(always)]
            fn $f(self, o: FV) -> FV {
                FV(unsafe { $intr(self.0, o.0) })
            }
        }
    };
}
binop!(Add, add, _mm512_add_ps);
binop!(Sub, sub, _mm512_sub_ps);
binop!(Mul, mul, _mm512_mul_ps);
binop!(Div, div, _mm512_div_ps);

/// Lanes k < n, for 0 ≤ n.
#[inline(always)]
fn first_bits(n: usize) -> __mmask16 {
    if n >= L {
        0xffff
    } else {
        ((1u32 << n) - 1) as __mmask16
    }
}

impl FV {
    #[inline(always)]
    fn splat(x: f32) -> FV {
        FV(unsafe { _mm512_set1_ps(x) })
    }
    #[inline(always)]
    fn zero() -> FV {
        FV(unsafe { _mm512_setzero_ps() })
    }
    /// Sixteen consecutive values from `v[j..]`.
    ///
    /// # Safety
    /// `j + L <= v.len()`.
    #[inline(always)]
    unsafe fn load(v: &[f32], j: usize) -> FV {
        debug_assert!(j + L <= v.len());
        FV(unsafe { _mm512_loadu_ps(v.as_ptr().add(j)) })
    }
    #[inline(always)]
    fn sqrt(self) -> FV {
        FV(unsafe { _mm512_sqrt_ps(self.0) })
    }
    /// `self` where `self > o`, else `o` (`maxps`).
    #[inline(always)]
    fn max(self, o: FV) -> FV {
        FV(unsafe { _mm512_max_ps(self.0, o.0) })
    }
    #[inline(always)]
    fn lt(self, o: FV) -> MV {
        MV(unsafe { _mm512_cmp_ps_mask::<_CMP_LT_OQ>(self.0, o.0) })
    }
    /// The lanes' sum in f64, in lane order.
    #[inline(always)]
    fn sum(self) -> f64 {
        let mut a = [0f32; L];
        unsafe { _mm512_storeu_ps(a.as_mut_ptr(), self.0) };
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
            if n >= L {
                _mm512_storeu_ps(p, _mm512_add_ps(_mm512_loadu_ps(p), self.0));
            } else {
                // Masked lanes are neither read nor written (fault suppression).
                let k = first_bits(n);
                let sum = _mm512_add_ps(_mm512_maskz_loadu_ps(k, p), self.0);
                _mm512_mask_storeu_ps(p, k, sum);
            }
        }
    }
}

impl MV {
    /// Lanes k < n.
    #[inline(always)]
    fn first(n: i32) -> MV {
        MV(first_bits(n.max(0) as usize))
    }
    #[inline(always)]
    fn and(self, o: MV) -> MV {
        MV(self.0 & o.0)
    }
    #[inline(always)]
    fn any(self) -> bool {
        self.0 != 0
    }
    #[inline(always)]
    fn count(self) -> u32 {
        self.0.count_ones()
    }
    /// `a` where set, `b` elsewhere.
    #[inline(always)]
    fn select(self, a: FV, b: FV) -> FV {
        FV(unsafe { _mm512_mask_blend_ps(self.0, b.0, a.0) })
    }
}

include!("passes.rs");
include!("bodies.rs");

simd_entry_points!(
    "avx512f,avx512vl,avx512bw,avx512dq,avx2,fma,bmi1,bmi2,lzcnt,popcnt,sse4.1,sse4.2",
    "The CPU has AVX-512 (F, VL, BW, DQ), AVX2 and FMA."
);
