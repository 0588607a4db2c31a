// The lane passes, written once over `FV`/`MV` and included by `avx512.rs`, `avx.rs` and
// `portable.rs`, each with its own lane types. The pass bodies are macros so that their
// closures are defined inside the functions that enable AVX-512 or AVX2 (closures take their
// defining function's target features).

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

/// A kernel's F(r) = (dW/dr)/r on lanes.
pub(crate) trait GradV: Copy + Send + Sync {
    /// F(r) from r and 1/r: lanes at or past the support give 0; at r = 0 the inner branch
    /// is taken, whatever 1/r is.
    fn gradv(&self, r: FV, inv_r: FV) -> FV;
    /// (2h)².
    fn support2(&self) -> f32;
}

impl GradV for CubicV {
    #[inline(always)]
    fn gradv(&self, r: FV, inv_r: FV) -> FV {
        let q = r * FV::splat(self.inv_h);
        let s = FV::splat(self.s);
        let inner = s * (FV::splat(-3.0) + FV::splat(2.25) * q);
        let t = FV::splat(2.0) - q;
        // 1/q = h/r.
        let outer = FV::splat(-0.75) * s * t * t * (FV::splat(self.h) * inv_r);
        let outer = q.lt(FV::splat(2.0)).select(outer, FV::zero());
        q.lt(FV::splat(1.0)).select(inner, outer)
    }
    #[inline(always)]
    fn support2(&self) -> f32 {
        self.support2
    }
}

impl GradV for WendlandV {
    #[inline(always)]
    fn gradv(&self, r: FV, _: FV) -> FV {
        let q = r * FV::splat(self.inv_h);
        let t = FV::splat(1.0) - FV::splat(0.5) * q;
        q.lt(FV::splat(2.0))
            .select(FV::splat(self.s) * t * t * t, FV::zero())
    }
    #[inline(always)]
    fn support2(&self) -> f32 {
        self.support2
    }
}

/// A density diffusion term on lanes (see [`crate::forces::Diffusion`]).
pub(crate) trait DiffV: Copy + Send + Sync {
    /// Whether the term exists.
    const ON: bool;
    /// The lanes' contributions to Dρ_a/dt.
    fn termv(&self, a: &AV, b: &B, r: &[FV; 3], r2: FV, f: FV) -> FV;
    /// The term for both of a pair: (the lanes' contributions to Dρ_a/dt, g), where b's to
    /// Dρ_b/dt is (m_a/ρ_a)·g (the term is antisymmetric but for the volume m/ρ).
    fn splitv(&self, a: &AV, b: &B, r: &[FV; 3], r2: FV, f: FV) -> (FV, FV);
}

impl DiffV for NoDiffV {
    const ON: bool = false;
    #[inline(always)]
    fn termv(&self, _: &AV, _: &B, _: &[FV; 3], _: FV, _: FV) -> FV {
        FV::zero()
    }
    #[inline(always)]
    fn splitv(&self, _: &AV, _: &B, _: &[FV; 3], _: FV, _: FV) -> (FV, FV) {
        (FV::zero(), FV::zero())
    }
}

impl DiffV for DeltaV {
    const ON: bool = true;
    #[inline(always)]
    fn termv(&self, a: &AV, b: &B, r: &[FV; 3], r2: FV, f: FV) -> FV {
        let rho_b = FV::splat(self.rho0) + b.dr;
        let dynamic = (b.dr - a.dr) - FV::splat(self.hydro) * r[2];
        FV::splat(-self.coef) * (b.m / rho_b) * dynamic * f * r2 / (r2 + FV::splat(self.eta2))
    }
    #[inline(always)]
    fn splitv(&self, a: &AV, b: &B, r: &[FV; 3], r2: FV, f: FV) -> (FV, FV) {
        let rho_b = FV::splat(self.rho0) + b.dr;
        let dynamic = (b.dr - a.dr) - FV::splat(self.hydro) * r[2];
        let g = FV::splat(self.coef) * dynamic * f * r2 / (r2 + FV::splat(self.eta2));
        (FV::zero() - (b.m / rho_b) * g, g)
    }
}

/// What a pair's viscous term reads, per lane.
pub(crate) struct PairV<'a> {
    a: &'a AV,
    b: &'a B,
    /// ρ_b.
    rho_b: FV,
    /// v_a − v_b.
    dv: [FV; 3],
    r2: FV,
    /// (v_a − v_b)·r_ab.
    vdotr: FV,
    /// F(r).
    f: FV,
    /// 1/(r² + η²).
    inv_e: FV,
}

/// A viscosity term on lanes (see [`crate::forces::Viscosity`]), as coefficients of r_ab and
/// (with `DV`) of v_ab, so the momentum pass adds them to the pressure term's coefficient.
pub(crate) trait ViscV: Copy + Send + Sync {
    /// Whether the term has a v_ab part (laminar viscosity).
    const DV: bool;
    /// η² \[m²\] of the term's 1/(r² + η²).
    fn eta2(&self) -> f32;
    /// (c_r, c_v, power): the viscous acceleration of a is c_r r_ab + c_v v_ab and its power
    /// a_visc · v_ab, per lane.
    fn pairv(&self, p: &PairV<'_>) -> (FV, FV, FV);
    /// [`ViscV::pairv`] per unit mass of b (the same for a and b: m_b is the only factor
    /// of a's not symmetric in the pair).
    fn unitv(&self, p: &PairV<'_>) -> (FV, FV, FV);
}

impl ViscV for ClearyV {
    const DV: bool = false;
    #[inline(always)]
    fn eta2(&self) -> f32 {
        self.eta2
    }
    #[inline(always)]
    fn pairv(&self, p: &PairV<'_>) -> (FV, FV, FV) {
        let s =
            p.b.m * FV::splat(self.k) * p.vdotr * (p.a.inv_rho * p.b.inv_rho * p.inv_e) * p.f;
        (s, FV::zero(), s * p.vdotr)
    }
    #[inline(always)]
    fn unitv(&self, p: &PairV<'_>) -> (FV, FV, FV) {
        let s = FV::splat(self.k) * p.vdotr * (p.a.inv_rho * p.b.inv_rho * p.inv_e) * p.f;
        (s, FV::zero(), s * p.vdotr)
    }
}

impl ViscV for ArtificialV {
    const DV: bool = false;
    #[inline(always)]
    fn eta2(&self) -> f32 {
        self.eta2
    }
    #[inline(always)]
    fn pairv(&self, p: &PairV<'_>) -> (FV, FV, FV) {
        let pi = FV::zero()
            - FV::splat(self.ach) * p.vdotr * p.inv_e / (FV::splat(0.5) * (p.a.rho + p.rho_b));
        let s = FV::zero() - p.b.m * pi * p.f;
        let s = p.vdotr.lt(FV::zero()).select(s, FV::zero());
        (s, FV::zero(), s * p.vdotr)
    }
    #[inline(always)]
    fn unitv(&self, p: &PairV<'_>) -> (FV, FV, FV) {
        let pi = FV::zero()
            - FV::splat(self.ach) * p.vdotr * p.inv_e / (FV::splat(0.5) * (p.a.rho + p.rho_b));
        let s = FV::zero() - pi * p.f;
        let s = p.vdotr.lt(FV::zero()).select(s, FV::zero());
        (s, FV::zero(), s * p.vdotr)
    }
}

impl ViscV for LaminarV {
    const DV: bool = true;
    #[inline(always)]
    fn eta2(&self) -> f32 {
        self.eta2
    }
    #[inline(always)]
    fn pairv(&self, p: &PairV<'_>) -> (FV, FV, FV) {
        let s = p.b.m * FV::splat(self.four_nu) * p.r2 * p.f * p.inv_e / (p.a.rho + p.rho_b);
        let dv = &p.dv;
        let dv2 = dv[0] * dv[0] + dv[1] * dv[1] + dv[2] * dv[2];
        (FV::zero(), s, s * dv2)
    }
    #[inline(always)]
    fn unitv(&self, p: &PairV<'_>) -> (FV, FV, FV) {
        let s = FV::splat(self.four_nu) * p.r2 * p.f * p.inv_e / (p.a.rho + p.rho_b);
        let dv = &p.dv;
        let dv2 = dv[0] * dv[0] + dv[1] * dv[1] + dv[2] * dv[2];
        (FV::zero(), s, s * dv2)
    }
}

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
                    let av = AV::of(&a, rho0);
                    let mut drho = FV::zero();
                    let mut n = 0u32;
                    scan(&wf, fluid, &a, support2, sx, |blk| {
                        let b = B::of(fluid, blk.j);
                        let f = blk.m.select(grad(&k, blk.r2), FV::zero());
                        let (_, vdotr) = dv_dot(&av, &b, &blk.r);
                        drho = drho + b.m * vdotr * f;
                        if D::ON {
                            drho = drho + diff.termv(&av, &b, &blk.r, blk.r2, f);
                        }
                        n += blk.m.count();
                    });
                    scan(&ws, solid, &a, solid_radius2, sx, |blk| {
                        if SPH_SOLID {
                            let b = B::of(solid, blk.j);
                            let f = blk.m.select(grad(&k, blk.r2), FV::zero());
                            let (_, vdotr) = dv_dot(&av, &b, &blk.r);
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
                    let av = AV::of(&a, rho0);
                    let mut drho = FV::zero();
                    scan(&w, fluid, &a, support2, sx, |blk| {
                        let b = B::of(fluid, blk.j);
                        let f = blk.m.select(grad(&k, blk.r2), FV::zero());
                        let (_, vdotr) = dv_dot(&av, &b, &blk.r);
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
                let av = AV::of(&a, rho0);
                let mut acc = [FV::zero(); 3];
                let (mut bpow, mut vpow) = (FV::zero(), FV::zero());
                scan(&wf, fluid, &a, support2, sx, |blk| {
                    let b = B::of(fluid, blk.j);
                    let r = &blk.r;
                    let inv = inverses(blk.r2, FV::splat(eta2));
                    let (c, cv, dv, pv) =
                        sph_terms::<K, V, false>(&k, &visc, &av, &b, &blk, rho0, inv, FV::splat(1.0));
                    for d in 0..3 {
                        acc[d] = acc[d] + r[d] * c;
                        if V::DV {
                            acc[d] = acc[d] + dv[d] * cv;
                        }
                    }
                    vpow = vpow + FV::splat(0.5) * pv;
                });
                scan(&ws, solid, &a, solid_radius2, sx, |blk| {
                    let b = B::of(solid, blk.j);
                    let (pair, pv) = solid_pair::<K, V, SPH_SOLID, REPULSE>(
                        &k, &visc, &av, &b, &blk, rho0, eta2, &repel,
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
/// into `out`'s boundary places. The slabs run in parallel in [`Slabs::run`]'s order (two
/// slabs that write the same place never at once, and always the even one first), each
/// slab's places in order: so every sum is taken in one order whatever the thread count.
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
        use std::sync::atomic::{AtomicU64, Ordering::Relaxed};
        let counts = (AtomicU64::new(0), AtomicU64::new(0));
        slabs.run(|slab| {
            let (mut wf, mut ws) = (Rows::default(), Rows::default());
            let (mut fluid_pairs, mut solid_pairs) = (0u64, 0u64);
            slabs.for_each_cell(grid, &grid.fluid, slab, |cell, lo, hi| {
                for s in lo..hi {
                    wf.fill(grid, &grid.fluid, cell, side);
                    ws.fill(grid, &grid.solid, cell, side);
                    let a = A::of(fluid, s);
                    let av = AV::of(&a, rho0);
                    let ma = FV::splat(a.m);
                    let ma_rho = FV::splat(a.m / (rho0 + a.dr));
                    let mut drho = FV::zero();
                    let (mut nf, mut ns) = (0u32, 0u32);
                    scan_half(&wf, fluid, &a, (s, axis), support2, sx, |blk| {
                        let b = B::of(fluid, blk.j);
                        let f = blk.m.select(grad(&k, blk.r2), FV::zero());
                        let (_, vdotr) = dv_dot(&av, &b, &blk.r);
                        let t = vdotr * f;
                        drho = drho + b.m * t;
                        let mut to_b = ma * t;
                        if D::ON {
                            let (to_a, g) = diff.splitv(&av, &b, &blk.r, blk.r2, f);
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
                            let f = blk.m.select(grad(&k, blk.r2), FV::zero());
                            let (_, vdotr) = dv_dot(&av, &b, &blk.r);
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
            // Integers: the order of the adds does not matter.
            counts.0.fetch_add(fluid_pairs, Relaxed);
            counts.1.fetch_add(solid_pairs, Relaxed);
        });
        (counts.0.into_inner(), counts.1.into_inner())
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
        slabs.run(|slab| {
            let (mut wf, mut ws) = (Rows::default(), Rows::default());
            let mut powers = [0.0f64; 2];
            slabs.for_each_cell(grid, &grid.fluid, slab, |cell, lo, hi| {
                for s in lo..hi {
                    wf.fill(grid, &grid.fluid, cell, side);
                    ws.fill(grid, &grid.solid, cell, side);
                    let a = A::of(fluid, s);
                    let av = AV::of(&a, rho0);
                    let ma = FV::splat(a.m);
                    let mut acc = [FV::zero(); 3];
                    let (mut bpow, mut vpow) = (FV::zero(), FV::zero());
                    scan_half(&wf, fluid, &a, (s, axis), support2, sx, |blk| {
                        let b = B::of(fluid, blk.j);
                        let r = &blk.r;
                        let inv = inverses(blk.r2, FV::splat(eta2));
                        let (c, cv, dv, pv) =
                            sph_terms::<K, V, true>(&k, &visc, &av, &b, &blk, rho0, inv, FV::splat(1.0));
                        let n = blk.n.min(L);
                        for d in 0..3 {
                            let mut t = r[d] * c;
                            if V::DV {
                                t = t + dv[d] * cv;
                            }
                            acc[d] = acc[d] + t * b.m;
                            // SAFETY: as in `continuity_sym_body`.
                            unsafe {
                                (FV::zero() - t * ma).add_into(out.fluid_lanes(d, blk.j, n), n)
                            };
                        }
                        vpow = vpow + pv * b.m;
                    });
                    scan(&ws, solid, &a, solid_radius2, sx, |blk| {
                        let b = B::of(solid, blk.j);
                        let (pair, pv) = solid_pair::<K, V, SPH_SOLID, REPULSE>(
                            &k, &visc, &av, &b, &blk, rho0, eta2, &repel,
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
    }};
}

/// The four passes' entry points for a lane type whose intrinsics need `$features`
/// (`$cpu` says what the caller guarantees), for `avx.rs` and `avx512.rs`.
#[allow(unused_macros)]
macro_rules! simd_entry_points {
    ($features:literal, $cpu:literal) => {
        /// The continuity pass (see [`super::continuity`]).
        ///
        /// # Safety
        #[doc = $cpu]
        #[target_feature(enable = $features)]
        pub(crate) unsafe fn continuity<
            K: GradV,
            D: DiffV,
            O: Sink,
            S: SolidSink,
            const SPH_SOLID: bool,
        >(
            inp: &LaneIn<'_, K>,
            diff: D,
            out_fluid: &O,
            out_solid: &S,
        ) -> (u64, u64) {
            continuity_body!(inp, diff, out_fluid, out_solid)
        }

        /// The momentum pass (see [`super::momentum`]).
        ///
        /// # Safety
        #[doc = $cpu]
        #[target_feature(enable = $features)]
        pub(crate) unsafe fn momentum<
            K: GradV,
            V: ViscV,
            O: Sink,
            const SPH_SOLID: bool,
            const REPULSE: bool,
        >(
            inp: &LaneIn<'_, K>,
            model: &PairModel,
            visc: V,
            out: &O,
        ) {
            momentum_body!(inp, model, visc, out)
        }

        /// The symmetric continuity pass (see [`super::continuity_sym`]).
        ///
        /// # Safety
        #[doc = $cpu]
        #[target_feature(enable = $features)]
        pub(crate) unsafe fn continuity_sym<K: GradV, D: DiffV, const SPH_SOLID: bool>(
            inp: &LaneIn<'_, K>,
            diff: D,
            out: &Slots<'_>,
        ) -> (u64, u64) {
            continuity_sym_body!(inp, diff, out)
        }

        /// The symmetric momentum pass (see [`super::momentum_sym`]).
        ///
        /// # Safety
        #[doc = $cpu]
        #[target_feature(enable = $features)]
        pub(crate) unsafe fn momentum_sym<
            K: GradV,
            V: ViscV,
            const SPH_SOLID: bool,
            const REPULSE: bool,
        >(
            inp: &LaneIn<'_, K>,
            model: &PairModel,
            visc: V,
            out: &Slots<'_>,
        ) {
            momentum_sym_body!(inp, model, visc, out)
        }
    };
}
