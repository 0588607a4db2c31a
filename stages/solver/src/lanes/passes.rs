// The lane passes' arithmetic, written once over `FV`/`MV` and included by `avx512.rs`,
// `avx.rs` and `portable.rs`, each with its own lane types. The pass bodies (`bodies.rs`,
// included next) are macros so that their closures are defined inside the functions that
// enable AVX-512 or AVX2 (closures take their defining function's target features).

use crate::forces::CHUNK;
use runup_state::Vec3;

/// x^p for p ≥ 1 (binary powering).
#[inline(always)]
fn powiv(x: FV, mut p: i32) -> FV {
    let mut r = FV::splat(1.0);
    let mut b = x;
    while p > 0 {
        if p & 1 == 1 {
            r = r * b;
        }
        b = b * b;
        p >>= 1;
    }
    r
}

/// Particle a as the scans read it.
#[derive(Clone, Copy)]
struct A {
    cx: f32,
    o: [f32; 3],
    v: [f32; 3],
    dr: f32,
    pr: f32,
    inv_rho: f32,
    m: f32,
}

impl A {
    #[inline(always)]
    fn of(set: &LaneSet, s: usize) -> A {
        A {
            cx: set.cx[s],
            o: [set.ox[s], set.oy[s], set.oz[s]],
            v: [set.vx[s], set.vy[s], set.vz[s]],
            dr: set.dr[s],
            pr: set.pr[s],
            inv_rho: set.inv_rho[s],
            m: set.m[s],
        }
    }
}

/// Particle a's own terms, splatted.
#[derive(Clone, Copy)]
pub(crate) struct AV {
    v: [FV; 3],
    dr: FV,
    rho: FV,
    inv_rho: FV,
    pr: FV,
}

impl AV {
    #[inline(always)]
    fn of(a: &A, rho0: f32) -> AV {
        AV {
            v: [FV::splat(a.v[0]), FV::splat(a.v[1]), FV::splat(a.v[2])],
            dr: FV::splat(a.dr),
            rho: FV::splat(rho0 + a.dr),
            inv_rho: FV::splat(a.inv_rho),
            pr: FV::splat(a.pr),
        }
    }
}

/// What a pair term reads of b, for a block's lanes.
#[derive(Clone, Copy)]
pub(crate) struct B {
    v: [FV; 3],
    dr: FV,
    pr: FV,
    m: FV,
    inv_rho: FV,
}

impl B {
    #[inline(always)]
    fn of(set: &LaneSet, j: usize) -> B {
        // SAFETY: `j` is a block's first slot, below the particle count, and every array is
        // padded by L (LaneSet::check, called before each pass).
        unsafe {
            B {
                v: [
                    FV::load(&set.vx, j),
                    FV::load(&set.vy, j),
                    FV::load(&set.vz, j),
                ],
                dr: FV::load(&set.dr, j),
                pr: FV::load(&set.pr, j),
                m: FV::load(&set.m, j),
                inv_rho: FV::load(&set.inv_rho, j),
            }
        }
    }
}

/// A pair block: [`L`] candidates of one row.
#[derive(Clone, Copy)]
struct Block {
    /// First slot.
    j: usize,
    /// The row's slots from `j` on (at least 1; more than [`L`] where the row goes on).
    n: usize,
    /// Candidates within the radius (and in the row, and not at r = 0).
    m: MV,
    /// r_ab.
    r: [FV; 3],
    r2: FV,
}

/// Calls `f` for every block of the rows with at least one candidate b within `radius2` of
/// `a` with r_ab ≠ 0 (a itself is at r = 0; so is a particle exactly on top of a, whose every
/// pair term is zero or singular).
#[inline(always)]
fn scan(rows: &Rows, set: &LaneSet, a: &A, radius2: f32, side_x: f32, f: impl FnMut(Block)) {
    scan_from(rows, set, a, None, radius2, side_x, f)
}

/// As [`scan`] over the half of the window ahead of place `s` of `set` (`a`) along the
/// slabs' axis `axis` (1: y, 2: z): the rows of the next layers along the axis, and in
/// a's own layer the places after `s` (cell order, so the rows of the next layers along
/// the other axis and the rest of a's own row). Each pair of one set is met once, by
/// the first of the two in this order.
#[inline(always)]
fn scan_half(
    rows: &Rows,
    set: &LaneSet,
    a: &A,
    (s, axis): (usize, usize),
    radius2: f32,
    side_x: f32,
    f: impl FnMut(Block),
) {
    scan_from(rows, set, a, Some((s, axis)), radius2, side_x, f)
}

/// [`scan`], or [`scan_half`] with `half`.
#[inline(always)]
fn scan_from(
    rows: &Rows,
    set: &LaneSet,
    a: &A,
    half: Option<(usize, usize)>,
    radius2: f32,
    side_x: f32,
    mut f: impl FnMut(Block),
) {
    let (acx, sx) = (FV::splat(a.cx), FV::splat(side_x));
    let (aox, aoy, aoz) = (FV::splat(a.o[0]), FV::splat(a.o[1]), FV::splat(a.o[2]));
    let rad2 = FV::splat(radius2);
    for &(lo, hi, dy, dz) in rows.rows() {
        let mut j = lo as usize;
        if let Some((s, axis)) = half {
            // The row's offset along the axis: (a's layer − the row's)·side, exact.
            let d = if axis == 1 { dy } else { dz };
            if d > 0.0 {
                continue; // a layer behind a
            }
            if d == 0.0 {
                j = j.max(s + 1);
            }
        }
        let (dy, dz) = (FV::splat(dy), FV::splat(dz));
        let hi = hi as usize;
        while j < hi {
            // SAFETY: j < hi ≤ the particle count; arrays padded by L (LaneSet::check).
            let (cx, ox, oy, oz) = unsafe {
                (
                    FV::load(&set.cx, j),
                    FV::load(&set.ox, j),
                    FV::load(&set.oy, j),
                    FV::load(&set.oz, j),
                )
            };
            let rx = (acx - cx) * sx + (aox - ox);
            let ry = dy + (aoy - oy);
            let rz = dz + (aoz - oz);
            let r2 = rx * rx + ry * ry + rz * rz;
            let m = r2
                .lt(rad2)
                .and(FV::zero().lt(r2))
                .and(MV::first((hi - j) as i32));
            if m.any() {
                f(Block {
                    j,
                    n: hi - j,
                    m,
                    r: [rx, ry, rz],
                    r2,
                });
            }
            j += L;
        }
    }
}

crate::effects::kernel::kernel_lanes!();
crate::effects::diffusion::diffusion_lanes!();
crate::effects::viscosity::viscosity_lanes!();

/// r² ≥ 1e-30 m² keeps every lane finite at r = 0 (candidates the mask leaves out, whose
/// terms it zeroes: 0 × finite, never 0 × ∞).
const R2_MIN: f32 = 1e-30;

/// F(r) from r² (one square root, one division).
#[inline(always)]
fn grad<K: GradV>(k: &K, r2: FV) -> FV {
    let r = r2.max(FV::splat(R2_MIN)).sqrt();
    k.gradv(r, FV::splat(1.0) / r)
}

/// r, 1/r and 1/(r² + η²) from r² with one division, D = 1/(r (r² + η²)).
#[inline(always)]
fn inverses(r2: FV, eta2: FV) -> (FV, FV, FV) {
    let r = r2.max(FV::splat(R2_MIN)).sqrt();
    let e = r2 + eta2;
    let d = FV::splat(1.0) / (r * e);
    (r, d * e, d * r)
}

/// A block's pressure and viscous terms, from `inv` = (r, 1/r, 1/(r² + η²)): the acceleration
/// of a is c r_ab + c_v v_ab (c_v with [`ViscV::DV`] only) per lane, with the viscous power:
/// (c, c_v, v_ab, power). With `UNIT`, per unit mass of b: a's acceleration is then
/// m_b (c r_ab + c_v v_ab) and b's −m_a (c r_ab + c_v v_ab). The viscous part is scaled by
/// `wf` (1 between fluid particles, `boundary_factor` against a wall).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn sph_terms<K: GradV, V: ViscV, const UNIT: bool>(
    k: &K,
    visc: &V,
    av: &AV,
    b: &B,
    blk: &Block,
    rho0: f32,
    (r, inv_r, inv_e): (FV, FV, FV),
    wf: FV,
) -> (FV, FV, [FV; 3], FV) {
    let f = blk.m.select(k.gradv(r, inv_r), FV::zero());
    let (dv, vdotr) = dv_dot(av, b, &blk.r);
    let pair = PairV {
        a: av,
        b,
        rho_b: FV::splat(rho0) + b.dr,
        dv,
        r2: blk.r2,
        vdotr,
        f,
        inv_e,
    };
    if UNIT {
        let (cr, cv, pv) = visc.unitv(&pair);
        (cr * wf - (av.pr + b.pr) * f, cv * wf, dv, pv * wf)
    } else {
        let (cr, cv, pv) = visc.pairv(&pair);
        (cr * wf - b.m * (av.pr + b.pr) * f, cv * wf, dv, pv * wf)
    }
}

/// The wall terms' constants in f32: the repulsive force's and the factor on the viscous
/// term of (fluid, boundary) pairs (`solver.viscosity.boundary_factor`).
#[derive(Clone, Copy)]
struct Repel {
    /// r0² \[m²\].
    r02: f32,
    /// r0 \[m\].
    r0: f32,
    strength: f32,
    p1: i32,
    p2: i32,
    /// The factor on the viscous term (0: free-slip walls).
    visc: f32,
}

impl Repel {
    #[inline(always)]
    fn of(model: &PairModel) -> Self {
        Self {
            r02: (model.r0 * model.r0) as f32,
            r0: model.r0 as f32,
            strength: model.strength as f32,
            p1: model.p1,
            p2: model.p2,
            visc: model.wall_viscosity as f32,
        }
    }
}

/// A block of boundary neighbours' acceleration of a (the SPH terms with `SPH_SOLID`, the
/// repulsion with `REPULSE`) and the SPH terms' viscous power.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn solid_pair<K: GradV, V: ViscV, const SPH_SOLID: bool, const REPULSE: bool>(
    k: &K,
    visc: &V,
    av: &AV,
    b: &B,
    blk: &Block,
    rho0: f32,
    eta2: f32,
    rep: &Repel,
) -> ([FV; 3], FV) {
    let r = &blk.r;
    let inv = inverses(blk.r2, FV::splat(eta2));
    let inv_r = inv.1;
    let mut pair = [FV::zero(); 3];
    let mut power = FV::zero();
    if SPH_SOLID {
        let wf = FV::splat(rep.visc);
        let (c, cv, dv, pv) = sph_terms::<K, V, false>(k, visc, av, b, blk, rho0, inv, wf);
        for d in 0..3 {
            pair[d] = r[d] * c;
            if V::DV {
                pair[d] = pair[d] + dv[d] * cv;
            }
        }
        power = pv;
    }
    if REPULSE {
        let near = blk.m.and(blk.r2.lt(FV::splat(rep.r02)));
        if near.any() {
            let x = FV::splat(rep.r0) * inv_r;
            let f = FV::splat(rep.strength)
                * (powiv(x, rep.p1) - powiv(x, rep.p2))
                * (inv_r * inv_r);
            let f = near.select(f, FV::zero());
            for d in 0..3 {
                pair[d] = pair[d] + r[d] * f;
            }
        }
    }
    (pair, power)
}

/// (v_a − v_b) and its dot with r, per lane.
#[inline(always)]
fn dv_dot(a: &AV, b: &B, r: &[FV; 3]) -> ([FV; 3], FV) {
    let dv = [a.v[0] - b.v[0], a.v[1] - b.v[1], a.v[2] - b.v[2]];
    (dv, dv[0] * r[0] + dv[1] * r[1] + dv[2] * r[2])
}

/// The radius² within which boundary particles are a fluid particle's neighbours.
#[inline(always)]
fn solid_radius2<K: GradV, const SPH_SOLID: bool>(inp: &LaneIn<'_, K>) -> f32 {
    if SPH_SOLID {
        inp.kernel.support2()
    } else {
        (inp.r02 as f32).min(inp.kernel.support2())
    }
}
