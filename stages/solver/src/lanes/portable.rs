//! The lane passes on plain arrays: any CPU (the compiler vectorises what it can). The same
//! operations in the same order as [`super::avx512`] and [`super::avx`], so the same bits.

// Lane loops index two or three arrays at the same lane, as the intrinsics they mirror.
#![allow(clippy::needless_range_loop)]

use super::*;

/// [`L`] f32 lanes.
#[derive(Debug, Clone, Copy)]
pub(crate) struct FV([f32; L]);

/// [`L`] lane masks (all bits set: true).
#[derive(Debug, Clone, Copy)]
pub(crate) struct MV([u32; L]);

macro_rules! binop {
    ($tr:ident, $f:ident, $op:tt) => {
        impl std::ops::$tr for FV {
            type Output = FV;
            #[inline(always)]
            fn $f(self, o: FV) -> FV {
                let mut r = [0f32; L];
                for i in 0..L {
                    r[i] = self.0[i] $op o.0[i];
                }
                FV(r)
            }
        }
    };
}
binop!(Add, add, +);
binop!(Sub, sub, -);
binop!(Mul, mul, *);
binop!(Div, div, /);

impl FV {
    #[inline(always)]
    fn splat(x: f32) -> FV {
        FV([x; L])
    }
    #[inline(always)]
    fn zero() -> FV {
        FV([0.0; L])
    }
    /// [`L`] consecutive values from `v[j..]`.
    ///
    /// # Safety
    /// `j + L <= v.len()`.
    #[inline(always)]
    unsafe fn load(v: &[f32], j: usize) -> FV {
        debug_assert!(j + L <= v.len());
        // SAFETY: in bounds by the caller's guarantee; [f32; L] has f32's alignment.
        FV(unsafe { std::ptr::read_unaligned(v.as_ptr().add(j).cast::<[f32; L]>()) })
    }
    #[inline(always)]
    fn sqrt(self) -> FV {
        FV(self.0.map(f32::sqrt))
    }
    /// Lane-wise max as `maxps` takes it: `self` where `self > o`, else `o`.
    #[inline(always)]
    fn max(self, o: FV) -> FV {
        let mut r = [0f32; L];
        for i in 0..L {
            r[i] = if self.0[i] > o.0[i] {
                self.0[i]
            } else {
                o.0[i]
            };
        }
        FV(r)
    }
    #[inline(always)]
    fn lt(self, o: FV) -> MV {
        let mut r = [0u32; L];
        for i in 0..L {
            r[i] = if self.0[i] < o.0[i] { u32::MAX } else { 0 };
        }
        MV(r)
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

impl MV {
    /// Lanes k < n.
    #[inline(always)]
    fn first(n: i32) -> MV {
        let mut r = [0u32; L];
        for (k, x) in r.iter_mut().enumerate() {
            *x = if (k as i32) < n { u32::MAX } else { 0 };
        }
        MV(r)
    }
    #[inline(always)]
    fn and(self, o: MV) -> MV {
        let mut r = [0u32; L];
        for i in 0..L {
            r[i] = self.0[i] & o.0[i];
        }
        MV(r)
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
    fn select(self, a: FV, b: FV) -> FV {
        let mut r = [0f32; L];
        for i in 0..L {
            r[i] = f32::from_bits((a.0[i].to_bits() & self.0[i]) | (b.0[i].to_bits() & !self.0[i]));
        }
        FV(r)
    }
}

include!("passes.rs");
include!("bodies.rs");

/// The continuity pass (see [`super::continuity`]).
pub(crate) fn continuity<K: GradV, D: DiffV, O: Sink, S: SolidSink, const SPH_SOLID: bool>(
    inp: &LaneIn<'_, K>,
    diff: D,
    out_fluid: &O,
    out_solid: &S,
) -> (u64, u64) {
    continuity_body!(inp, diff, out_fluid, out_solid)
}

/// The momentum pass (see [`super::momentum`]).
pub(crate) fn momentum<K: GradV, V: ViscV, O: Sink, const SPH_SOLID: bool, const REPULSE: bool>(
    inp: &LaneIn<'_, K>,
    model: &PairModel,
    visc: V,
    out: &O,
) {
    momentum_body!(inp, model, visc, out)
}

/// The symmetric continuity pass (see [`super::continuity_sym`]).
pub(crate) fn continuity_sym<K: GradV, D: DiffV, const SPH_SOLID: bool>(
    inp: &LaneIn<'_, K>,
    diff: D,
    out: &Slots<'_>,
) -> (u64, u64) {
    continuity_sym_body!(inp, diff, out)
}

/// The symmetric momentum pass (see [`super::momentum_sym`]).
pub(crate) fn momentum_sym<K: GradV, V: ViscV, const SPH_SOLID: bool, const REPULSE: bool>(
    inp: &LaneIn<'_, K>,
    model: &PairModel,
    visc: V,
    out: &Slots<'_>,
) {
    momentum_sym_body!(inp, model, visc, out)
}

/// The extrapolated wall's sums (see [`super::walls`]).
pub(crate) fn walls<K: GradV, H: Fn(usize) -> [f32; 3] + Sync>(
    inp: &LaneIn<'_, K>,
    head: H,
    out: &mut [[f64; 2]],
) {
    walls_body!(inp, head, out)
}
