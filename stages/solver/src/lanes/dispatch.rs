//! The passes' entry points: each picks the AVX-512, AVX2 or portable copy at run time, the
//! widest the CPU runs within the solver's `solver.simd` ([`LaneIn::isa`]).

use super::*;

/// [`continuity`] on one rank, each pair once ([`Slabs`]): the fluid rates into `out`'s
/// slots, the boundary particles' (with `SPH_SOLID`) left in [`Recv`] by place for
/// [`LaneSet::finish_solid`], which must run before the momentum pass.
/// Returns the numbers of (fluid, neighbour) and of (boundary, fluid) pairs.
pub(crate) fn continuity_sym<K: GradV, D: DiffV, const SPH_SOLID: bool>(
    inp: &LaneIn<'_, K>,
    diff: D,
    out: &Slots<'_>,
) -> (u64, u64) {
    inp.fluid.check();
    inp.solid.check();
    out.check(inp);
    let pairs = 'pass: {
        #[cfg(target_arch = "x86_64")]
        if inp.isa.v4() {
            // SAFETY: the CPU has AVX-512, AVX2 and FMA (`Isa::v4` checks).
            break 'pass unsafe { avx512::continuity_sym::<K, D, SPH_SOLID>(inp, diff, out) };
        }
        #[cfg(target_arch = "x86_64")]
        if inp.isa.v3() {
            // SAFETY: the CPU has AVX2 and FMA (`Isa::v3` checks).
            break 'pass unsafe { avx::continuity_sym::<K, D, SPH_SOLID>(inp, diff, out) };
        }
        portable::continuity_sym::<K, D, SPH_SOLID>(inp, diff, out)
    };
    out.finish_continuity();
    pairs
}

/// [`momentum`] on one rank, each fluid pair once ([`Slabs`]): the accelerations into
/// `out`'s slots.
pub(crate) fn momentum_sym<K: GradV, V: ViscV, const SPH_SOLID: bool, const REPULSE: bool>(
    inp: &LaneIn<'_, K>,
    model: &PairModel,
    visc: V,
    out: &Slots<'_>,
) {
    inp.fluid.check();
    inp.solid.check();
    out.check(inp);
    'pass: {
        #[cfg(target_arch = "x86_64")]
        if inp.isa.v4() {
            // SAFETY: the CPU has AVX-512, AVX2 and FMA (`Isa::v4` checks).
            unsafe { avx512::momentum_sym::<K, V, SPH_SOLID, REPULSE>(inp, model, visc, out) };
            break 'pass;
        }
        #[cfg(target_arch = "x86_64")]
        if inp.isa.v3() {
            // SAFETY: the CPU has AVX2 and FMA (`Isa::v3` checks).
            unsafe { avx::momentum_sym::<K, V, SPH_SOLID, REPULSE>(inp, model, visc, out) };
            break 'pass;
        }
        portable::momentum_sym::<K, V, SPH_SOLID, REPULSE>(inp, model, visc, out)
    }
    out.finish_momentum();
}

/// The continuity pass on lanes (see [`crate::forces::continuity`]; no
/// [`crate::forces::Aux`] sums, no lists). Returns the numbers of (fluid, neighbour) pairs
/// and of (boundary, fluid) pairs.
pub(crate) fn continuity<K: GradV, D: DiffV, O: Sink, S: SolidSink, const SPH_SOLID: bool>(
    inp: &LaneIn<'_, K>,
    diff: D,
    out_fluid: &O,
    out_solid: &S,
) -> (u64, u64) {
    inp.fluid.check();
    inp.solid.check();
    #[cfg(target_arch = "x86_64")]
    if inp.isa.v4() {
        // SAFETY: the CPU has AVX-512, AVX2 and FMA (`Isa::v4` checks).
        return unsafe {
            avx512::continuity::<K, D, O, S, SPH_SOLID>(inp, diff, out_fluid, out_solid)
        };
    }
    #[cfg(target_arch = "x86_64")]
    if inp.isa.v3() {
        // SAFETY: the CPU has AVX2 and FMA (`Isa::v3` checks).
        return unsafe {
            avx::continuity::<K, D, O, S, SPH_SOLID>(inp, diff, out_fluid, out_solid)
        };
    }
    portable::continuity::<K, D, O, S, SPH_SOLID>(inp, diff, out_fluid, out_solid)
}

/// The momentum pass on lanes (see [`crate::forces::momentum`]; no tensile control, the
/// neighbours found again).
pub(crate) fn momentum<K: GradV, V: ViscV, O: Sink, const SPH_SOLID: bool, const REPULSE: bool>(
    inp: &LaneIn<'_, K>,
    model: &PairModel,
    visc: V,
    out: &O,
) {
    inp.fluid.check();
    inp.solid.check();
    #[cfg(target_arch = "x86_64")]
    if inp.isa.v4() {
        // SAFETY: the CPU has AVX-512, AVX2 and FMA (`Isa::v4` checks).
        return unsafe { avx512::momentum::<K, V, O, SPH_SOLID, REPULSE>(inp, model, visc, out) };
    }
    #[cfg(target_arch = "x86_64")]
    if inp.isa.v3() {
        // SAFETY: the CPU has AVX2 and FMA (`Isa::v3` checks).
        return unsafe { avx::momentum::<K, V, O, SPH_SOLID, REPULSE>(inp, model, visc, out) };
    }
    portable::momentum::<K, V, O, SPH_SOLID, REPULSE>(inp, model, visc, out)
}

/// The extrapolated wall's sums by boundary place into `out` (see `walls_body`): `head(s)`
/// is g − a of place `s` (the piston's acceleration; zero for fixed walls).
pub(crate) fn walls<K: GradV, H: Fn(usize) -> [f32; 3] + Sync>(
    inp: &LaneIn<'_, K>,
    head: H,
    out: &mut [[f64; 2]],
) {
    inp.fluid.check();
    inp.solid.check();
    assert_eq!(out.len(), inp.solid.n, "boundary lanes out of step");
    #[cfg(target_arch = "x86_64")]
    if inp.isa.v4() {
        // SAFETY: the CPU has AVX-512, AVX2 and FMA (`Isa::v4` checks).
        return unsafe { avx512::walls(inp, head, out) };
    }
    #[cfg(target_arch = "x86_64")]
    if inp.isa.v3() {
        // SAFETY: the CPU has AVX2 and FMA (`Isa::v3` checks).
        return unsafe { avx::walls(inp, head, out) };
    }
    portable::walls(inp, head, out)
}
