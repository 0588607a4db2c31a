//! The lane passes on plain arrays: any CPU (the compiler vectorises what it can). The same
//! operations in the same order as [`super::avx`], so the same bits.

// Lane loops index two or three arrays at the same lane, as the intrinsics they mirror.
#![allow(clippy::needless_range_loop)]

use super::*;

/// Eight f32 lanes.
#[derive(Debug, Clone, Copy)]
pub(crate) struct F8([f32; L]);

/// Eight lane masks (all bits set: true).
#[derive(Debug, Clone, Copy)]
pub(crate) struct M8([u32; L]);

macro_rules! binop {
    ($tr:ident, $f:ident, $op:tt) => {
        impl std::ops::$tr for F8 {
            type Output = F8;
            #[inline(always)]
            fn $f(self, o: F8) -> F8 {
                let mut r = [0f32; L];
                for i in 0..L {
                    r[i] = self.0[i] $op o.0[i];
                }
                F8(r)
            }
        }
    };
}
binop!(Add, add, +);
binop!(Sub, sub, -);
binop!(Mul, mul, *);
binop!(Div, div, /);

impl F8 {
    #[inline(always)]
    fn splat(x: f32) -> F8 {
        F8([x; L])
    }
    #[inline(always)]
    fn zero() -> F8 {
        F8([0.0; L])
    }
    /// Eight consecutive values from `v[j..]`.
    ///
    /// # Safety
    /// `j + L <= v.len()`.
    #[inline(always)]
    unsafe fn load(v: &[f32], j: usize) -> F8 {
        debug_assert!(j + L <= v.len());
        // SAFETY: in bounds by the caller's guarantee; [f32; L] has f32's alignment.
        F8(unsafe { std::ptr::read_unaligned(v.as_ptr().add(j).cast::<[f32; L]>()) })
    }
    #[inline(always)]
    fn sqrt(self) -> F8 {
        F8(self.0.map(f32::sqrt))
    }
    /// Lane-wise max as `maxps` takes it: `self` where `self > o`, else `o`.
    #[inline(always)]
    fn max(self, o: F8) -> F8 {
        let mut r = [0f32; L];
        for i in 0..L {
            r[i] = if self.0[i] > o.0[i] {
                self.0[i]
            } else {
                o.0[i]
            };
        }
        F8(r)
    }
    #[inline(always)]
    fn lt(self, o: F8) -> M8 {
        let mut r = [0u32; L];
        for i in 0..L {
            r[i] = if self.0[i] < o.0[i] { u32::MAX } else { 0 };
        }
        M8(r)
    }
    /// The lanes' sum in f64, in lane order.
    #[inline(always)]
    fn sum(self) -> f64 {
        self.0.iter().fold(0.0, |s, &x| s + f64::from(x))
    }
    /// Adds the first `n` lanes into `p[..n]` (at most [`L`]; nothing past `p[n - 1]` is
    /// read or written).
    ///
    /// # Safety
    /// `p[..n.min(L)]` is valid for reads and writes, and no other thread reaches it.
    #[inline(always)]
    unsafe fn add_into(self, p: *mut f32, n: usize) {
        for (l, x) in self.0.iter().enumerate().take(n) {
            // SAFETY: l < n.min(L), valid and ours (the caller's guarantee).
            unsafe { *p.add(l) += x };
        }
    }
}

impl M8 {
    /// Lanes k < n.
    #[inline(always)]
    fn first(n: i32) -> M8 {
        let mut r = [0u32; L];
        for (k, x) in r.iter_mut().enumerate() {
            *x = if (k as i32) < n { u32::MAX } else { 0 };
        }
        M8(r)
    }
    #[inline(always)]
    fn and(self, o: M8) -> M8 {
        let mut r = [0u32; L];
        for i in 0..L {
            r[i] = self.0[i] & o.0[i];
        }
        M8(r)
    }
    #[inline(always)]
    fn any(self) -> bool {
        self.0.iter().any(|&x| x != 0)
    }
    #[inline(always)]
    fn count(self) -> u32 {
        self.0.iter().map(|&x| x & 1).sum()
    }
    /// `a` where set, `b` elsewhere.
    #[inline(always)]
    fn select(self, a: F8, b: F8) -> F8 {
        let mut r = [0f32; L];
        for i in 0..L {
            r[i] = f32::from_bits((a.0[i].to_bits() & self.0[i]) | (b.0[i].to_bits() & !self.0[i]));
        }
        F8(r)
    }
}

include!("passes.rs");

/// The continuity pass (see [`super::continuity`]).
pub(crate) fn continuity<K: Grad8, D: Diff8, O: Sink, S: SolidSink, const SPH_SOLID: bool>(
    inp: &LaneIn<'_, K>,
    diff: D,
    out_fluid: &O,
    out_solid: &S,
) -> (u64, u64) {
    continuity_body!(inp, diff, out_fluid, out_solid)
}

/// The momentum pass (see [`super::momentum`]).
pub(crate) fn momentum<K: Grad8, V: Visc8, O: Sink, const SPH_SOLID: bool, const REPULSE: bool>(
    inp: &LaneIn<'_, K>,
    model: &PairModel,
    visc: V,
    out: &O,
) {
    momentum_body!(inp, model, visc, out)
}

/// The symmetric continuity pass (see [`super::continuity_sym`]).
pub(crate) fn continuity_sym<K: Grad8, D: Diff8, const SPH_SOLID: bool>(
    inp: &LaneIn<'_, K>,
    diff: D,
    out: &Slots<'_>,
) -> (u64, u64) {
    continuity_sym_body!(inp, diff, out)
}

/// The symmetric momentum pass (see [`super::momentum_sym`]).
pub(crate) fn momentum_sym<K: Grad8, V: Visc8, const SPH_SOLID: bool, const REPULSE: bool>(
    inp: &LaneIn<'_, K>,
    model: &PairModel,
    visc: V,
    out: &Slots<'_>,
) {
    momentum_sym_body!(inp, model, visc, out)
}
