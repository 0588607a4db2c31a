// The lane passes, written once over `F8`/`M8` and included by `avx.rs` and `portable.rs`,
// each with its own lane types. The pass bodies are macros so that their closures are
// defined inside the functions that enable AVX2 (closures take their defining function's
// target features).

use crate::forces::CHUNK;
use runup_state::Vec3;

/// x^p for p ≥ 1 (binary powering).
#[inline(always)]
fn powi8(x: F8, mut p: i32) -> F8 {
    let mut r = F8::splat(1.0);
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
pub(crate) struct A8 {
    v: [F8; 3],
    dr: F8,
    rho: F8,
    inv_rho: F8,
    pr: F8,
}

impl A8 {
    #[inline(always)]
    fn of(a: &A, rho0: f32) -> A8 {
        A8 {
            v: [F8::splat(a.v[0]), F8::splat(a.v[1]), F8::splat(a.v[2])],
            dr: F8::splat(a.dr),
            rho: F8::splat(rho0 + a.dr),
            inv_rho: F8::splat(a.inv_rho),
            pr: F8::splat(a.pr),
        }
    }
}

/// What a pair term reads of b, for a block's lanes.
#[derive(Clone, Copy)]
pub(crate) struct B {
    v: [F8; 3],
    dr: F8,
    pr: F8,
    m: F8,
    inv_rho: F8,
}

impl B {
    #[inline(always)]
    fn of(set: &LaneSet, j: usize) -> B {
        // SAFETY: `j` is a block's first slot, below the particle count, and every array is
        // padded by L (LaneSet::check, called before each pass).
        unsafe {
            B {
                v: [
                    F8::load(&set.vx, j),
                    F8::load(&set.vy, j),
                    F8::load(&set.vz, j),
                ],
                dr: F8::load(&set.dr, j),
                pr: F8::load(&set.pr, j),
                m: F8::load(&set.m, j),
                inv_rho: F8::load(&set.inv_rho, j),
            }
        }
    }
}

/// A pair block: eight candidates of one row.
#[derive(Clone, Copy)]
struct Block {
    /// First slot.
    j: usize,
    /// The row's slots from `j` on (at least 1; more than [`L`] where the row goes on).
    n: usize,
    /// Candidates within the radius (and in the row, and not at r = 0).
    m: M8,
    /// r_ab.
    r: [F8; 3],
    r2: F8,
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
    let (acx, sx) = (F8::splat(a.cx), F8::splat(side_x));
    let (aox, aoy, aoz) = (F8::splat(a.o[0]), F8::splat(a.o[1]), F8::splat(a.o[2]));
    let rad2 = F8::splat(radius2);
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
        let (dy, dz) = (F8::splat(dy), F8::splat(dz));
        let hi = hi as usize;
        while j < hi {
            // SAFETY: j < hi ≤ the particle count; arrays padded by L (LaneSet::check).
            let (cx, ox, oy, oz) = unsafe {
                (
                    F8::load(&set.cx, j),
                    F8::load(&set.ox, j),
                    F8::load(&set.oy, j),
                    F8::load(&set.oz, j),
                )
            };
            let rx = (acx - cx) * sx + (aox - ox);
            let ry = dy + (aoy - oy);
            let rz = dz + (aoz - oz);
            let r2 = rx * rx + ry * ry + rz * rz;
            let m = r2
                .lt(rad2)
                .and(F8::zero().lt(r2))
                .and(M8::first((hi - j) as i32));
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

/// A kernel's F(r) = (dW/dr)/r on lanes.
pub(crate) trait Grad8: Copy + Send + Sync {
    /// F(r) from r and 1/r: lanes at or past the support give 0; at r = 0 the inner branch
    /// is taken, whatever 1/r is.
    fn grad8(&self, r: F8, inv_r: F8) -> F8;
    /// (2h)².
    fn support2(&self) -> f32;
}

impl Grad8 for Cubic8 {
    #[inline(always)]
    fn grad8(&self, r: F8, inv_r: F8) -> F8 {
        let q = r * F8::splat(self.inv_h);
        let s = F8::splat(self.s);
        let inner = s * (F8::splat(-3.0) + F8::splat(2.25) * q);
        let t = F8::splat(2.0) - q;
        // 1/q = h/r.
        let outer = F8::splat(-0.75) * s * t * t * (F8::splat(self.h) * inv_r);
        let outer = q.lt(F8::splat(2.0)).select(outer, F8::zero());
        q.lt(F8::splat(1.0)).select(inner, outer)
    }
    #[inline(always)]
    fn support2(&self) -> f32 {
        self.support2
    }
}

impl Grad8 for Wendland8 {
    #[inline(always)]
    fn grad8(&self, r: F8, _: F8) -> F8 {
        let q = r * F8::splat(self.inv_h);
        let t = F8::splat(1.0) - F8::splat(0.5) * q;
        q.lt(F8::splat(2.0))
            .select(F8::splat(self.s) * t * t * t, F8::zero())
    }
    #[inline(always)]
    fn support2(&self) -> f32 {
        self.support2
    }
}

/// A density diffusion term on lanes (see [`crate::forces::Diffusion`]).
pub(crate) trait Diff8: Copy + Send + Sync {
    /// Whether the term exists.
    const ON: bool;
    /// The lanes' contributions to Dρ_a/dt.
    fn term8(&self, a: &A8, b: &B, r: &[F8; 3], r2: F8, f: F8) -> F8;
    /// The term for both of a pair: (the lanes' contributions to Dρ_a/dt, g), where b's to
    /// Dρ_b/dt is (m_a/ρ_a)·g (the term is antisymmetric but for the volume m/ρ).
    fn split8(&self, a: &A8, b: &B, r: &[F8; 3], r2: F8, f: F8) -> (F8, F8);
}

impl Diff8 for NoDiff8 {
    const ON: bool = false;
    #[inline(always)]
    fn term8(&self, _: &A8, _: &B, _: &[F8; 3], _: F8, _: F8) -> F8 {
        F8::zero()
    }
    #[inline(always)]
    fn split8(&self, _: &A8, _: &B, _: &[F8; 3], _: F8, _: F8) -> (F8, F8) {
        (F8::zero(), F8::zero())
    }
}

impl Diff8 for Delta8 {
    const ON: bool = true;
    #[inline(always)]
    fn term8(&self, a: &A8, b: &B, r: &[F8; 3], r2: F8, f: F8) -> F8 {
        let rho_b = F8::splat(self.rho0) + b.dr;
        let dynamic = (b.dr - a.dr) - F8::splat(self.hydro) * r[2];
        F8::splat(-self.coef) * (b.m / rho_b) * dynamic * f * r2 / (r2 + F8::splat(self.eta2))
    }
    #[inline(always)]
    fn split8(&self, a: &A8, b: &B, r: &[F8; 3], r2: F8, f: F8) -> (F8, F8) {
        let rho_b = F8::splat(self.rho0) + b.dr;
        let dynamic = (b.dr - a.dr) - F8::splat(self.hydro) * r[2];
        let g = F8::splat(self.coef) * dynamic * f * r2 / (r2 + F8::splat(self.eta2));
        (F8::zero() - (b.m / rho_b) * g, g)
    }
}

/// What a pair's viscous term reads, per lane.
pub(crate) struct Pair8<'a> {
    a: &'a A8,
    b: &'a B,
    /// ρ_b.
    rho_b: F8,
    /// v_a − v_b.
    dv: [F8; 3],
    r2: F8,
    /// (v_a − v_b)·r_ab.
    vdotr: F8,
    /// F(r).
    f: F8,
    /// 1/(r² + η²).
    inv_e: F8,
}

/// A viscosity term on lanes (see [`crate::forces::Viscosity`]), as coefficients of r_ab and
/// (with `DV`) of v_ab, so the momentum pass adds them to the pressure term's coefficient.
pub(crate) trait Visc8: Copy + Send + Sync {
    /// Whether the term has a v_ab part (laminar viscosity).
    const DV: bool;
    /// η² \[m²\] of the term's 1/(r² + η²).
    fn eta2(&self) -> f32;
    /// (c_r, c_v, power): the viscous acceleration of a is c_r r_ab + c_v v_ab and its power
    /// a_visc · v_ab, per lane.
    fn pair8(&self, p: &Pair8<'_>) -> (F8, F8, F8);
    /// [`Visc8::pair8`] per unit mass of b (the same for a and b: m_b is the only factor
    /// of a's not symmetric in the pair).
    fn unit8(&self, p: &Pair8<'_>) -> (F8, F8, F8);
}

impl Visc8 for Cleary8 {
    const DV: bool = false;
    #[inline(always)]
    fn eta2(&self) -> f32 {
        self.eta2
    }
    #[inline(always)]
    fn pair8(&self, p: &Pair8<'_>) -> (F8, F8, F8) {
        let s =
            p.b.m * F8::splat(self.k) * p.vdotr * (p.a.inv_rho * p.b.inv_rho * p.inv_e) * p.f;
        (s, F8::zero(), s * p.vdotr)
    }
    #[inline(always)]
    fn unit8(&self, p: &Pair8<'_>) -> (F8, F8, F8) {
        let s = F8::splat(self.k) * p.vdotr * (p.a.inv_rho * p.b.inv_rho * p.inv_e) * p.f;
        (s, F8::zero(), s * p.vdotr)
    }
}

impl Visc8 for Artificial8 {
    const DV: bool = false;
    #[inline(always)]
    fn eta2(&self) -> f32 {
        self.eta2
    }
    #[inline(always)]
    fn pair8(&self, p: &Pair8<'_>) -> (F8, F8, F8) {
        let pi = F8::zero()
            - F8::splat(self.ach) * p.vdotr * p.inv_e / (F8::splat(0.5) * (p.a.rho + p.rho_b));
        let s = F8::zero() - p.b.m * pi * p.f;
        let s = p.vdotr.lt(F8::zero()).select(s, F8::zero());
        (s, F8::zero(), s * p.vdotr)
    }
    #[inline(always)]
    fn unit8(&self, p: &Pair8<'_>) -> (F8, F8, F8) {
        let pi = F8::zero()
            - F8::splat(self.ach) * p.vdotr * p.inv_e / (F8::splat(0.5) * (p.a.rho + p.rho_b));
        let s = F8::zero() - pi * p.f;
        let s = p.vdotr.lt(F8::zero()).select(s, F8::zero());
        (s, F8::zero(), s * p.vdotr)
    }
}

impl Visc8 for Laminar8 {
    const DV: bool = true;
    #[inline(always)]
    fn eta2(&self) -> f32 {
        self.eta2
    }
    #[inline(always)]
    fn pair8(&self, p: &Pair8<'_>) -> (F8, F8, F8) {
        let s = p.b.m * F8::splat(self.four_nu) * p.r2 * p.f * p.inv_e / (p.a.rho + p.rho_b);
        let dv = &p.dv;
        let dv2 = dv[0] * dv[0] + dv[1] * dv[1] + dv[2] * dv[2];
        (F8::zero(), s, s * dv2)
    }
    #[inline(always)]
    fn unit8(&self, p: &Pair8<'_>) -> (F8, F8, F8) {
        let s = F8::splat(self.four_nu) * p.r2 * p.f * p.inv_e / (p.a.rho + p.rho_b);
        let dv = &p.dv;
        let dv2 = dv[0] * dv[0] + dv[1] * dv[1] + dv[2] * dv[2];
        (F8::zero(), s, s * dv2)
    }
}

/// r² ≥ 1e-30 m² keeps every lane finite at r = 0 (candidates the mask leaves out, whose
/// terms it zeroes: 0 × finite, never 0 × ∞).
const R2_MIN: f32 = 1e-30;

/// F(r) from r² (one square root, one division).
#[inline(always)]
fn grad<K: Grad8>(k: &K, r2: F8) -> F8 {
    let r = r2.max(F8::splat(R2_MIN)).sqrt();
    k.grad8(r, F8::splat(1.0) / r)
}

/// r, 1/r and 1/(r² + η²) from r² with one division, D = 1/(r (r² + η²)).
#[inline(always)]
fn inverses(r2: F8, eta2: F8) -> (F8, F8, F8) {
    let r = r2.max(F8::splat(R2_MIN)).sqrt();
    let e = r2 + eta2;
    let d = F8::splat(1.0) / (r * e);
    (r, d * e, d * r)
}

/// A block's pressure and viscous terms, from `inv` = (r, 1/r, 1/(r² + η²)): the acceleration
/// of a is c r_ab + c_v v_ab (c_v with [`Visc8::DV`] only) per lane, with the viscous power:
/// (c, c_v, v_ab, power). With `UNIT`, per unit mass of b: a's acceleration is then
/// m_b (c r_ab + c_v v_ab) and b's −m_a (c r_ab + c_v v_ab).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn sph_terms<K: Grad8, V: Visc8, const UNIT: bool>(
    k: &K,
    visc: &V,
    a8: &A8,
    b: &B,
    blk: &Block,
    rho0: f32,
    (r, inv_r, inv_e): (F8, F8, F8),
) -> (F8, F8, [F8; 3], F8) {
    let f = blk.m.select(k.grad8(r, inv_r), F8::zero());
    let (dv, vdotr) = dv_dot(a8, b, &blk.r);
    let pair = Pair8 {
        a: a8,
        b,
        rho_b: F8::splat(rho0) + b.dr,
        dv,
        r2: blk.r2,
        vdotr,
        f,
        inv_e,
    };
    if UNIT {
        let (cr, cv, pv) = visc.unit8(&pair);
        (cr - (a8.pr + b.pr) * f, cv, dv, pv)
    } else {
        let (cr, cv, pv) = visc.pair8(&pair);
        (cr - b.m * (a8.pr + b.pr) * f, cv, dv, pv)
    }
}

/// The repulsive boundary force's constants in f32.
#[derive(Clone, Copy)]
struct Repel {
    /// r0² \[m²\].
    r02: f32,
    /// r0 \[m\].
    r0: f32,
    strength: f32,
    p1: i32,
    p2: i32,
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
        }
    }
}

/// A block of boundary neighbours' acceleration of a (the SPH terms with `SPH_SOLID`, the
/// repulsion with `REPULSE`) and the SPH terms' viscous power.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn solid_pair<K: Grad8, V: Visc8, const SPH_SOLID: bool, const REPULSE: bool>(
    k: &K,
    visc: &V,
    a8: &A8,
    b: &B,
    blk: &Block,
    rho0: f32,
    eta2: f32,
    rep: &Repel,
) -> ([F8; 3], F8) {
    let r = &blk.r;
    let inv = inverses(blk.r2, F8::splat(eta2));
    let inv_r = inv.1;
    let mut pair = [F8::zero(); 3];
    let mut power = F8::zero();
    if SPH_SOLID {
        let (c, cv, dv, pv) = sph_terms::<K, V, false>(k, visc, a8, b, blk, rho0, inv);
        for d in 0..3 {
            pair[d] = r[d] * c;
            if V::DV {
                pair[d] = pair[d] + dv[d] * cv;
            }
        }
        power = pv;
    }
    if REPULSE {
        let near = blk.m.and(blk.r2.lt(F8::splat(rep.r02)));
        if near.any() {
            let x = F8::splat(rep.r0) * inv_r;
            let f = F8::splat(rep.strength)
                * (powi8(x, rep.p1) - powi8(x, rep.p2))
                * (inv_r * inv_r);
            let f = near.select(f, F8::zero());
            for d in 0..3 {
                pair[d] = pair[d] + r[d] * f;
            }
        }
    }
    (pair, power)
}

/// (v_a − v_b) and its dot with r, per lane.
#[inline(always)]
fn dv_dot(a: &A8, b: &B, r: &[F8; 3]) -> ([F8; 3], F8) {
    let dv = [a.v[0] - b.v[0], a.v[1] - b.v[1], a.v[2] - b.v[2]];
    (dv, dv[0] * r[0] + dv[1] * r[1] + dv[2] * r[2])
}

/// The radius² within which boundary particles are a fluid particle's neighbours.
#[inline(always)]
fn solid_radius2<K: Grad8, const SPH_SOLID: bool>(inp: &LaneIn<'_, K>) -> f32 {
    if SPH_SOLID {
        inp.kernel.support2()
    } else {
        (inp.r02 as f32).min(inp.kernel.support2())
    }
}

/// The body of `continuity` (one per lane type).
macro_rules! continuity_body {
    ($inp:ident, $diff:ident, $out_fluid:ident, $out_solid:ident) => {{
        let (inp, diff, out_fluid, out_solid) = ($inp, $diff, $out_fluid, $out_solid);
        let k = inp.kernel;
        let (grid, fluid, solid) = (inp.grid, inp.fluid, inp.solid);
        let side = grid.cell_size();
        let sx = side[0] as f32;
        let support2 = k.support2();
        let solid_radius2 = solid_radius2::<K, SPH_SOLID>(inp);
        let rho0 = inp.rho0 as f32;
        let nf = fluid.n;
        let fluid_pairs: u64 = (0..nf.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let (mut wf, mut ws) = (Rows::default(), Rows::default());
                let mut pairs = 0u64;
                for s in c * CHUNK..((c + 1) * CHUNK).min(nf) {
                    let cell = fluid.cell_of(s);
                    wf.fill(grid, &grid.fluid, cell, side);
                    ws.fill(grid, &grid.solid, cell, side);
                    let a = A::of(fluid, s);
                    let a8 = A8::of(&a, rho0);
                    let mut drho = F8::zero();
                    let mut n = 0u32;
                    scan(&wf, fluid, &a, support2, sx, |blk| {
                        let b = B::of(fluid, blk.j);
                        let f = blk.m.select(grad(&k, blk.r2), F8::zero());
                        let (_, vdotr) = dv_dot(&a8, &b, &blk.r);
                        drho = drho + b.m * vdotr * f;
                        if D::ON {
                            drho = drho + diff.term8(&a8, &b, &blk.r, blk.r2, f);
                        }
                        n += blk.m.count();
                    });
                    scan(&ws, solid, &a, solid_radius2, sx, |blk| {
                        if SPH_SOLID {
                            let b = B::of(solid, blk.j);
                            let f = blk.m.select(grad(&k, blk.r2), F8::zero());
                            let (_, vdotr) = dv_dot(&a8, &b, &blk.r);
                            drho = drho + b.m * vdotr * f;
                        }
                        n += blk.m.count();
                    });
                    // SAFETY: each fluid place s is in one chunk, visited once.
                    unsafe { out_fluid.continuity(s, drho.sum(), n) };
                    pairs += u64::from(n);
                }
                pairs
            })
            .sum();
        if !SPH_SOLID {
            return (fluid_pairs, 0);
        }
        let ns = solid.n;
        let solid_pairs = (0..ns.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let mut w = Rows::default();
                let mut n = 0u64;
                for s in c * CHUNK..((c + 1) * CHUNK).min(ns) {
                    w.fill(grid, &grid.fluid, solid.cell_of(s), side);
                    if w.n == 0 {
                        // SAFETY: each boundary place s is in one chunk, visited once.
                        unsafe { out_solid.solid(s, 0.0) };
                        continue;
                    }
                    let a = A::of(solid, s);
                    let a8 = A8::of(&a, rho0);
                    let mut drho = F8::zero();
                    scan(&w, fluid, &a, support2, sx, |blk| {
                        let b = B::of(fluid, blk.j);
                        let f = blk.m.select(grad(&k, blk.r2), F8::zero());
                        let (_, vdotr) = dv_dot(&a8, &b, &blk.r);
                        drho = drho + b.m * vdotr * f;
                        n += u64::from(blk.m.count());
                    });
                    // SAFETY: as above.
                    unsafe { out_solid.solid(s, drho.sum()) };
                }
                n
            })
            .sum();
        (fluid_pairs, solid_pairs)
    }};
}

/// The body of `momentum` (one per lane type).
macro_rules! momentum_body {
    ($inp:ident, $model:ident, $visc:ident, $out:ident) => {{
        let (inp, model, visc, out) = ($inp, $model, $visc, $out);
        let k = inp.kernel;
        let (grid, fluid, solid) = (inp.grid, inp.fluid, inp.solid);
        let side = grid.cell_size();
        let sx = side[0] as f32;
        let support2 = k.support2();
        let solid_radius2 = solid_radius2::<K, SPH_SOLID>(inp);
        let rho0 = inp.rho0 as f32;
        let repel = Repel::of(model);
        let eta2 = visc.eta2();
        let nf = fluid.n;
        (0..nf.div_ceil(CHUNK)).into_par_iter().for_each(|c| {
            let (mut wf, mut ws) = (Rows::default(), Rows::default());
            for s in c * CHUNK..((c + 1) * CHUNK).min(nf) {
                let cell = fluid.cell_of(s);
                wf.fill(grid, &grid.fluid, cell, side);
                ws.fill(grid, &grid.solid, cell, side);
                let a = A::of(fluid, s);
                let a8 = A8::of(&a, rho0);
                let mut acc = [F8::zero(); 3];
                let (mut bpow, mut vpow) = (F8::zero(), F8::zero());
                scan(&wf, fluid, &a, support2, sx, |blk| {
                    let b = B::of(fluid, blk.j);
                    let r = &blk.r;
                    let inv = inverses(blk.r2, F8::splat(eta2));
                    let (c, cv, dv, pv) =
                        sph_terms::<K, V, false>(&k, &visc, &a8, &b, &blk, rho0, inv);
                    for d in 0..3 {
                        acc[d] = acc[d] + r[d] * c;
                        if V::DV {
                            acc[d] = acc[d] + dv[d] * cv;
                        }
                    }
                    vpow = vpow + F8::splat(0.5) * pv;
                });
                scan(&ws, solid, &a, solid_radius2, sx, |blk| {
                    let b = B::of(solid, blk.j);
                    let (pair, pv) = solid_pair::<K, V, SPH_SOLID, REPULSE>(
                        &k, &visc, &a8, &b, &blk, rho0, eta2, &repel,
                    );
                    if SPH_SOLID {
                        vpow = vpow + pv;
                    }
                    bpow = bpow + (pair[0] * b.v[0] + pair[1] * b.v[1] + pair[2] * b.v[2]);
                    for d in 0..3 {
                        acc[d] = acc[d] + pair[d];
                    }
                });
                let acc = Vec3::new(acc[0].sum(), acc[1].sum(), acc[2].sum() - model.gravity);
                // SAFETY: each fluid place s is in one chunk, visited once.
                unsafe { out.momentum(s, acc, bpow.sum(), vpow.sum()) };
            }
        });
    }};
}

/// The body of `continuity_sym` (one per lane type): each fluid pair once, from the first
/// of the two in [`Slabs`]' order, b's half added into `out`'s fluid places; each
/// (fluid, boundary) pair once, from the fluid side, the boundary particle's Dρ/Dt added
/// into `out`'s boundary places. The slabs of one colour run in parallel (their writes do
/// not meet), the two colours one after the other, each slab's places in order: so every
/// sum is taken in one order whatever the thread count.
macro_rules! continuity_sym_body {
    ($inp:ident, $diff:ident, $out:ident) => {{
        let (inp, diff, out) = ($inp, $diff, $out);
        let k = inp.kernel;
        let (grid, fluid, solid) = (inp.grid, inp.fluid, inp.solid);
        let side = grid.cell_size();
        let sx = side[0] as f32;
        let support2 = k.support2();
        let solid_radius2 = solid_radius2::<K, SPH_SOLID>(inp);
        let rho0 = inp.rho0 as f32;
        let slabs = out.slabs;
        let axis = slabs.axis();
        let mut pairs = (0u64, 0u64);
        for colour in 0..2 {
            let (f, s) = (0..slabs.of_colour(colour))
                .into_par_iter()
                .map(|h| {
                    let (mut wf, mut ws) = (Rows::default(), Rows::default());
                    let (mut fluid_pairs, mut solid_pairs) = (0u64, 0u64);
                    slabs.for_each_cell(grid, &grid.fluid, 2 * h + colour, |cell, lo, hi| {
                        for s in lo..hi {
                            wf.fill(grid, &grid.fluid, cell, side);
                            ws.fill(grid, &grid.solid, cell, side);
                            let a = A::of(fluid, s);
                            let a8 = A8::of(&a, rho0);
                            let ma = F8::splat(a.m);
                            let ma_rho = F8::splat(a.m / (rho0 + a.dr));
                            let mut drho = F8::zero();
                            let (mut nf, mut ns) = (0u32, 0u32);
                            scan_half(&wf, fluid, &a, (s, axis), support2, sx, |blk| {
                                let b = B::of(fluid, blk.j);
                                let f = blk.m.select(grad(&k, blk.r2), F8::zero());
                                let (_, vdotr) = dv_dot(&a8, &b, &blk.r);
                                let t = vdotr * f;
                                drho = drho + b.m * t;
                                let mut to_b = ma * t;
                                if D::ON {
                                    let (to_a, g) = diff.split8(&a8, &b, &blk.r, blk.r2, f);
                                    drho = drho + to_a;
                                    to_b = to_b + ma_rho * g;
                                }
                                let n = blk.n.min(L);
                                // SAFETY: the block's places in the row are in this slab's
                                // share (`Slabs`), which no other thread reaches now.
                                unsafe { to_b.add_into(out.fluid_lanes(0, blk.j, n), n) };
                                nf += blk.m.count();
                            });
                            scan(&ws, solid, &a, solid_radius2, sx, |blk| {
                                if SPH_SOLID {
                                    let b = B::of(solid, blk.j);
                                    let f = blk.m.select(grad(&k, blk.r2), F8::zero());
                                    let (_, vdotr) = dv_dot(&a8, &b, &blk.r);
                                    let t = vdotr * f;
                                    drho = drho + b.m * t;
                                    let n = blk.n.min(L);
                                    // SAFETY: as above.
                                    unsafe { (ma * t).add_into(out.solid_lanes(blk.j, n), n) };
                                }
                                ns += blk.m.count();
                            });
                            // SAFETY: each fluid place is in one slab, visited once.
                            unsafe { out.own_drho(s, drho.sum()) };
                            fluid_pairs += 2 * u64::from(nf) + u64::from(ns);
                            if SPH_SOLID {
                                solid_pairs += u64::from(ns);
                            }
                        }
                    });
                    (fluid_pairs, solid_pairs)
                })
                .reduce(|| (0, 0), |x, y| (x.0 + y.0, x.1 + y.1));
            pairs = (pairs.0 + f, pairs.1 + s);
        }
        pairs
    }};
}

/// The body of `momentum_sym` (one per lane type): as `continuity_sym_body`, each fluid
/// pair once (b's half of the acceleration added into `out`'s fluid places, the pair's
/// viscous power counted with a); the boundary pairs from the fluid side only, as in
/// `momentum_body`.
macro_rules! momentum_sym_body {
    ($inp:ident, $model:ident, $visc:ident, $out:ident) => {{
        let (inp, model, visc, out) = ($inp, $model, $visc, $out);
        let k = inp.kernel;
        let (grid, fluid, solid) = (inp.grid, inp.fluid, inp.solid);
        let side = grid.cell_size();
        let sx = side[0] as f32;
        let support2 = k.support2();
        let solid_radius2 = solid_radius2::<K, SPH_SOLID>(inp);
        let rho0 = inp.rho0 as f32;
        let repel = Repel::of(model);
        let eta2 = visc.eta2();
        let slabs = out.slabs;
        let axis = slabs.axis();
        for colour in 0..2 {
            (0..slabs.of_colour(colour)).into_par_iter().for_each(|h| {
                let slab = 2 * h + colour;
                let (mut wf, mut ws) = (Rows::default(), Rows::default());
                let mut powers = [0.0f64; 2];
                slabs.for_each_cell(grid, &grid.fluid, slab, |cell, lo, hi| {
                    for s in lo..hi {
                        wf.fill(grid, &grid.fluid, cell, side);
                        ws.fill(grid, &grid.solid, cell, side);
                        let a = A::of(fluid, s);
                        let a8 = A8::of(&a, rho0);
                        let ma = F8::splat(a.m);
                        let mut acc = [F8::zero(); 3];
                        let (mut bpow, mut vpow) = (F8::zero(), F8::zero());
                        scan_half(&wf, fluid, &a, (s, axis), support2, sx, |blk| {
                            let b = B::of(fluid, blk.j);
                            let r = &blk.r;
                            let inv = inverses(blk.r2, F8::splat(eta2));
                            let (c, cv, dv, pv) =
                                sph_terms::<K, V, true>(&k, &visc, &a8, &b, &blk, rho0, inv);
                            let n = blk.n.min(L);
                            for d in 0..3 {
                                let mut t = r[d] * c;
                                if V::DV {
                                    t = t + dv[d] * cv;
                                }
                                acc[d] = acc[d] + t * b.m;
                                // SAFETY: as in `continuity_sym_body`.
                                unsafe {
                                    (F8::zero() - t * ma).add_into(out.fluid_lanes(d, blk.j, n), n)
                                };
                            }
                            vpow = vpow + pv * b.m;
                        });
                        scan(&ws, solid, &a, solid_radius2, sx, |blk| {
                            let b = B::of(solid, blk.j);
                            let (pair, pv) = solid_pair::<K, V, SPH_SOLID, REPULSE>(
                                &k, &visc, &a8, &b, &blk, rho0, eta2, &repel,
                            );
                            if SPH_SOLID {
                                vpow = vpow + pv;
                            }
                            bpow = bpow + (pair[0] * b.v[0] + pair[1] * b.v[1] + pair[2] * b.v[2]);
                            for d in 0..3 {
                                acc[d] = acc[d] + pair[d];
                            }
                        });
                        let acc =
                            Vec3::new(acc[0].sum(), acc[1].sum(), acc[2].sum() - model.gravity);
                        // SAFETY: each fluid place is in one slab, visited once.
                        let m = unsafe { out.own_acc(s, acc) };
                        powers[0] += m * bpow.sum();
                        powers[1] += m * vpow.sum();
                    }
                });
                // SAFETY: one slab, one entry.
                unsafe { *out.powers.at(slab) = powers };
            });
        }
    }};
}
