//! The right-hand side: continuity (3), then momentum (4), each a gather pass over a
//! particle's neighbours in cell order.
//!
//! Both passes are generic over the terms the scene enables (kernel, density diffusion,
//! viscosity model, tensile-instability control, boundary model, XSPH/shifting sums) and monomorphised per combination, so
//! a term the scene does not name leaves no branch in the pair loop (`if D::ON` and const
//! generics fold at compile time).
//!
//! Boundary particles are, by default, dynamic boundary particles (Crespo, Gómez-Gesteira &
//! Dalrymple 2007, the DualSPHysics default): their density follows the continuity equation
//! from the fluid around them (never below ρ0), their pressure the equation of state, and they
//! enter the fluid's sums like fluid particles that do not move by forces. On top, Monaghan's
//! (1994) repulsive force, the paper's boundary model, acts closer than r0 so no fluid crosses
//! a wall. Boundary particles with no fluid in the 27 cells around them do no work.

use crate::cpu::Isa;
use crate::effects::diffusion::Diffusion;
use crate::effects::tensile::Tensile;
use crate::effects::viscosity::Viscosity;
use crate::grid::{CellGrid, CellList, Window};
use crate::memory::HeapBytes;
use rayon::prelude::*;
use runup_sph::Kernel;
use runup_state::{Particles, Vec3};

/// One particle's state as the pair loop reads it on a hit, packed in cell order for
/// locality. Positions live apart ([`PackedSet::pos`]) so the candidate scan streams 24 bytes
/// a candidate, not the whole state.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Packed {
    pub vel: Vec3,
    pub rho: f64,
    /// P/ρ².
    pub p_over_rho2: f64,
    pub mass: f64,
}

/// One kind's particles in cell order: positions and the rest of the state in two arrays.
#[derive(Debug, Clone, Default)]
pub(crate) struct PackedSet {
    pub pos: Vec<Vec3>,
    pub state: Vec<Packed>,
}

impl HeapBytes for PackedSet {
    fn heap_bytes(&self) -> usize {
        self.pos.heap_bytes() + self.state.heap_bytes()
    }
}

impl HeapBytes for ListChunk {
    fn heap_bytes(&self) -> usize {
        self.start.heap_bytes() + self.index.heap_bytes() + self.f.heap_bytes()
    }
}

impl PackedSet {
    pub fn len(&self) -> usize {
        self.pos.len()
    }
}

/// What the pair loops produce for one fluid particle.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Rates {
    pub acc: Vec3,
    pub drho: f64,
    pub neighbours: u32,
    /// Power per unit mass of a delivered by moving boundary neighbours: Σ_b a_ab · v_b.
    pub boundary_power: f64,
    /// Viscous power per unit mass of a (≤ 0): ½Σ_fluid a_visc,ab·v_ab + Σ_solid a_visc,ab·v_ab
    /// (the ½ because a fluid pair is visited from both sides).
    pub visc_power: f64,
    /// Power per unit mass of a that density diffusion moves into (> 0) or out of a's
    /// internal energy: (P_a/ρ_a²) Σ_fluid D_ab, D_ab the diffusion term of Dρ_a/dt.
    pub diff_power: f64,
}

/// Sums for XSPH and shifting, computed by the continuity pass when either is enabled.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Aux {
    /// Σ_fluid 2m_b/(ρa+ρb) (v_b − v_a) W_ab (XSPH, before ε).
    pub xsph: Vec3,
    /// ∇C = Σ_b (m_b/ρ_b) ∇_a W_ab over fluid and boundary neighbours.
    pub grad_c: Vec3,
    /// ∇·r = −Σ_b (m_b/ρ_b) r_ab·∇_a W_ab (3 in the 3D bulk, 2 in 2D, lower at a free surface).
    pub div_r: f64,
    /// δ+-SPH's anti-clumping part of ∇C, Σ_b (m_b/ρ_b) R (W_ab/W(dp))⁴ ∇_a W_ab over the same
    /// neighbours as ∇C (only with [`AUX_CLUMP`]).
    pub clump: Vec3,
}

/// The continuity pass computes no [`Aux`] sums.
pub(crate) const AUX_NONE: u8 = 0;
/// The continuity pass computes ∇·r only (the tensile control).
pub(crate) const AUX_DIV_R: u8 = 1;
/// The continuity pass computes the XSPH, ∇C and ∇·r sums (XSPH, shifting).
pub(crate) const AUX_ALL: u8 = 2;
/// As [`AUX_ALL`], plus δ+-SPH's anti-clumping sum (`form = "sun"` shifting).
pub(crate) const AUX_CLUMP: u8 = 3;

/// Marks a boundary neighbour in a [`ListChunk`] index.
pub(crate) const SOLID: u32 = 1 << 31;

/// Fluid particles per [`ListChunk`] (the unit of parallel work of both passes).
pub(crate) const CHUNK: usize = 512;

/// The neighbours the continuity pass found for `CHUNK` consecutive fluid particles (packed
/// slots), kept for the momentum pass: flat arrays reused from step to step, so the step loop
/// does not allocate once they have grown.
#[derive(Debug, Clone, Default)]
pub(crate) struct ListChunk {
    /// `start[k]..start[k + 1]` indexes `index` and `f` for the chunk's k-th particle.
    start: Vec<u32>,
    /// Packed fluid slot, or packed boundary slot with `SOLID` set.
    index: Vec<u32>,
    /// F(r) = (dW/dr)/r of the pair.
    f: Vec<f64>,
}

impl ListChunk {
    fn clear(&mut self) {
        self.start.clear();
        self.start.push(0);
        self.index.clear();
        self.f.clear();
    }

    #[inline(always)]
    fn push(&mut self, index: u32, f: f64) {
        self.index.push(index);
        self.f.push(f);
    }

    fn end_particle(&mut self) {
        self.start.push(self.index.len() as u32);
    }
}

/// Monaghan's (1994) repulsive boundary force and gravity.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PairModel {
    /// Boundary repulsion radius r0 and strength D, exponents p1 > p2.
    pub r0: f64,
    pub strength: f64,
    pub p1: i32,
    pub p2: i32,
    pub gravity: f64,
    /// The factor on the viscous term of (fluid, boundary) pairs (1: as between fluid).
    pub wall_viscosity: f64,
}

impl PairModel {
    /// Monaghan's repulsive boundary acceleration on a fluid particle at offset `r` (r < r0).
    #[inline(always)]
    fn repulsion(&self, r_ab: &Vec3, r2: f64) -> Vec3 {
        let r = r2.sqrt();
        let x = self.r0 / r;
        r_ab * (self.strength * (x.powi(self.p1) - x.powi(self.p2)) / r2)
    }
}

/// Visits every particle b in the ranges of window `w` (positions `pos`, in cell order)
/// within `radius2` of `a`, skipping slot `skip` (the particle itself), in a fixed order:
/// `f(b's slot, r_ab, r²)`.
#[inline(always)]
fn for_each_in(
    w: &Window,
    pos: &[Vec3],
    a: &Vec3,
    skip: usize,
    radius2: f64,
    mut f: impl FnMut(usize, Vec3, f64),
) {
    for &(lo, hi) in w.ranges() {
        let (lo, hi) = (lo as usize, hi as usize);
        for (k, b) in pos[lo..hi].iter().enumerate() {
            let r_ab = a - b;
            let r2 = r_ab.norm_squared();
            if r2 < radius2 && lo + k != skip {
                f(lo + k, r_ab, r2);
            }
        }
    }
}

/// Inputs of both passes.
pub(crate) struct PassIn<'a, K> {
    pub kernel: K,
    pub grid: &'a CellGrid,
    pub fluid: &'a PackedSet,
    pub solid: &'a PackedSet,
    /// r0² (boundary neighbours of the repulsive-only model are taken within r0 only).
    pub r02: f64,
    /// δ+-SPH's anti-clumping R and W(dp) (read with [`AUX_CLUMP`] only).
    pub clump: [f64; 2],
    /// The widest copy of the passes to run (the solver's `solver.simd`).
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    pub isa: Isa,
}

impl<K: Kernel> PassIn<'_, K> {
    /// The radius² within which boundary particles are a fluid particle's neighbours.
    fn solid_radius2<const SPH_SOLID: bool>(&self) -> f64 {
        let support2 = self.kernel.support().powi(2);
        if SPH_SOLID {
            support2
        } else {
            self.r02.min(support2)
        }
    }
}

/// The body of [`continuity`], expanded twice (baseline and x86-64-v3 code).
macro_rules! continuity_body {
    ($inp:ident, $diff:ident, $out_fluid:ident, $out_solid:ident, $aux:ident, $lists:ident) => {{
        let (inp, diff, out_fluid, out_solid, aux, lists) =
            ($inp, $diff, $out_fluid, $out_solid, $aux, $lists);
        let support2 = inp.kernel.support().powi(2);
        let (k, grid, fluid, solid) = (inp.kernel, inp.grid, inp.fluid, inp.solid);
        let solid_radius2 = inp.solid_radius2::<SPH_SOLID>();
        let row = |s: usize,
                   o: &mut Rates,
                   mut list: Option<&mut ListChunk>,
                   (wf, ws): (&mut Window, &mut Window)|
         -> Aux {
            let (ap, a) = (&fluid.pos[s], &fluid.state[s]);
            let cell = grid.coords(ap);
            grid.window_into(&grid.fluid, cell, wf);
            grid.window_into(&grid.solid, cell, ws);
            let (mut drho, mut diffused) = (0.0, 0.0);
            let mut ax = Aux::default();
            let mut n = 0u32;
            for_each_in(wf, &fluid.pos, ap, s, support2, |j, r_ab, r2| {
                let b = &fluid.state[j];
                let r = r2.sqrt();
                let f = k.grad_factor(r);
                drho += b.mass * (a.vel - b.vel).dot(&r_ab) * f;
                if D::ON {
                    let t = diff.term(a, b, &r_ab, r2, f);
                    drho += t;
                    diffused += t;
                }
                if AUX != AUX_NONE {
                    let vol = b.mass / b.rho;
                    if AUX >= AUX_ALL {
                        let w = k.w(r);
                        ax.xsph += (b.vel - a.vel) * (2.0 * b.mass / (a.rho + b.rho) * w);
                        ax.grad_c += r_ab * (vol * f);
                        if AUX == AUX_CLUMP {
                            let q = (w / inp.clump[1]).powi(4);
                            ax.clump += r_ab * (vol * inp.clump[0] * q * f);
                        }
                    }
                    ax.div_r -= vol * r2 * f;
                }
                if let Some(l) = list.as_deref_mut() {
                    l.push(j as u32, f);
                }
                n += 1;
            });
            for_each_in(
                ws,
                &solid.pos,
                ap,
                usize::MAX,
                solid_radius2,
                |j, r_ab, r2| {
                    let f = k.grad_factor(r2.sqrt());
                    if SPH_SOLID {
                        let b = &solid.state[j];
                        drho += b.mass * (a.vel - b.vel).dot(&r_ab) * f;
                        if AUX != AUX_NONE {
                            let vol = b.mass / b.rho;
                            if AUX >= AUX_ALL {
                                ax.grad_c += r_ab * (vol * f);
                                if AUX == AUX_CLUMP {
                                    let q = (k.w(r2.sqrt()) / inp.clump[1]).powi(4);
                                    ax.clump += r_ab * (vol * inp.clump[0] * q * f);
                                }
                            }
                            ax.div_r -= vol * r2 * f;
                        }
                    }
                    if let Some(l) = list.as_deref_mut() {
                        l.push(j as u32 | SOLID, f);
                    }
                    n += 1;
                },
            );
            if let Some(l) = list {
                l.end_particle();
            }
            o.drho = drho;
            o.diff_power = a.p_over_rho2 * diffused;
            o.neighbours = n;
            ax
        };
        // One task per chunk of CHUNK particles (with or without its list chunk).
        let chunk =
            |c: usize, out: &mut [Rates], aux: &mut [Aux], mut list: Option<&mut ListChunk>| {
                if let Some(l) = list.as_deref_mut() {
                    l.clear();
                }
                let (mut wf, mut ws) = (Window::default(), Window::default());
                for (k, o) in out.iter_mut().enumerate() {
                    let x = row(c * CHUNK + k, o, list.as_deref_mut(), (&mut wf, &mut ws));
                    if AUX != AUX_NONE {
                        aux[k] = x;
                    }
                }
            };
        let out = out_fluid.par_chunks_mut(CHUNK);
        match (lists, AUX != AUX_NONE) {
            (Some(lists), true) => out
                .zip(lists.par_iter_mut())
                .zip(aux.par_chunks_mut(CHUNK))
                .enumerate()
                .for_each(|(c, ((out, l), x))| chunk(c, out, x, Some(l))),
            (Some(lists), false) => out
                .zip(lists.par_iter_mut())
                .enumerate()
                .for_each(|(c, (out, l))| chunk(c, out, &mut [], Some(l))),
            (None, true) => out
                .zip(aux.par_chunks_mut(CHUNK))
                .enumerate()
                .for_each(|(c, (out, x))| chunk(c, out, x, None)),
            (None, false) => out
                .enumerate()
                .for_each(|(c, out)| chunk(c, out, &mut [], None)),
        }
        if !SPH_SOLID {
            return 0;
        }
        // In chunks: boundary particles in cell order share their cell's window, and most
        // cells have no fluid near, so most particles stop at the window's emptiness.
        out_solid
            .par_chunks_mut(CHUNK)
            .enumerate()
            .map(|(c, out)| {
                let mut w = Window::default();
                let mut n = 0u64;
                for (kk, o) in out.iter_mut().enumerate() {
                    let s = c * CHUNK + kk;
                    let (ap, a) = (&solid.pos[s], &solid.state[s]);
                    grid.window_into(&grid.fluid, grid.coords(ap), &mut w);
                    let mut drho = 0.0;
                    for_each_in(&w, &fluid.pos, ap, usize::MAX, support2, |j, r_ab, r2| {
                        let b = &fluid.state[j];
                        drho += b.mass * (a.vel - b.vel).dot(&r_ab) * k.grad_factor(r2.sqrt());
                        n += 1;
                    });
                    *o = drho;
                }
                n
            })
            .sum()
    }};
}

/// Continuity, eq. (3): dρ_a/dt = Σ_b m_b (v_a − v_b)·∇_a W_ab (+ diffusion) for every fluid
/// particle and, with dynamic boundaries (`SPH_SOLID`), every boundary particle with fluid
/// near (over fluid neighbours). Counts each fluid particle's neighbours, and computes the
/// [`Aux`] sums `AUX` names (`AUX_DIV_R`: ∇·r only, for the tensile control; `AUX_ALL`: the
/// XSPH and shifting sums too). Returns the number of (boundary, fluid) pairs the
/// boundary particles summed over.
pub(crate) fn continuity<K: Kernel, D: Diffusion, const SPH_SOLID: bool, const AUX: u8>(
    inp: &PassIn<'_, K>,
    diff: D,
    out_fluid: &mut [Rates],
    out_solid: &mut [f64],
    aux: &mut [Aux],
    lists: Option<&mut [ListChunk]>,
) -> u64 {
    #[cfg(target_arch = "x86_64")]
    if inp.isa.v3() {
        // SAFETY: the CPU has the features continuity_v3 is compiled for (`Isa::v3` checks).
        return unsafe {
            continuity_v3::<K, D, SPH_SOLID, AUX>(inp, diff, out_fluid, out_solid, aux, lists)
        };
    }
    continuity_body!(inp, diff, out_fluid, out_solid, aux, lists)
}

/// [`continuity`] compiled for x86-64-v3 (AVX2, FMA): the same operations in the same order,
/// so the same bits; only the instructions differ.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt,sse4.1,sse4.2")]
unsafe fn continuity_v3<K: Kernel, D: Diffusion, const SPH_SOLID: bool, const AUX: u8>(
    inp: &PassIn<'_, K>,
    diff: D,
    out_fluid: &mut [Rates],
    out_solid: &mut [f64],
    aux: &mut [Aux],
    lists: Option<&mut [ListChunk]>,
) -> u64 {
    continuity_body!(inp, diff, out_fluid, out_solid, aux, lists)
}

/// The body of [`momentum`], expanded twice (baseline and x86-64-v3 code).
macro_rules! momentum_body {
    ($inp:ident, $model:ident, $visc:ident, $tensile:ident, $lists:ident, $out:ident) => {{
        let (inp, model, visc, tensile, lists, out) = ($inp, $model, $visc, $tensile, $lists, $out);
        let support2 = inp.kernel.support().powi(2);
        let (k, grid, fluid, solid) = (inp.kernel, inp.grid, inp.fluid, inp.solid);
        let solid_radius2 = inp.solid_radius2::<SPH_SOLID>();
        let r02 = model.r0 * model.r0;
        let g = Vec3::new(0.0, 0.0, -model.gravity);
        // The pair terms, shared by both ways of finding the neighbours.
        // `pa`: a's own pressure term (P_a/ρ_a², or what the tensile control makes of it).
        let fluid_pair = |a: &Packed, pa: f64, b: &Packed, r_ab: Vec3, f: f64| -> (Vec3, f64) {
            let vdotr = (a.vel - b.vel).dot(&r_ab);
            let (av, pv) = visc.pair(a, b, &r_ab, r_ab.norm_squared(), vdotr, f);
            (av - r_ab * (b.mass * (pa + b.p_over_rho2) * f), 0.5 * pv)
        };
        let solid_pair =
            |a: &Packed, pa: f64, b: &Packed, r_ab: Vec3, r2: f64, f: f64| -> (Vec3, f64) {
                let mut pair = Vec3::zeros();
                let mut pv = 0.0;
                if SPH_SOLID {
                    let vdotr = (a.vel - b.vel).dot(&r_ab);
                    let (av, p) = visc.pair(a, b, &r_ab, r2, vdotr, f);
                    let wf = model.wall_viscosity;
                    pair = av * wf - r_ab * (b.mass * (pa + b.p_over_rho2) * f);
                    pv = p * wf;
                }
                if REPULSE && r2 < r02 {
                    pair += model.repulsion(&r_ab, r2);
                }
                (pair, pv)
            };
        let finish = |o: &mut Rates, acc: Vec3, boundary_power: f64, visc_power: f64| {
            o.acc = acc + g;
            o.boundary_power = boundary_power;
            o.visc_power = visc_power;
        };
        match lists {
            Some(lists) => out
                .par_chunks_mut(CHUNK)
                .zip(lists.par_iter())
                .enumerate()
                .for_each(|(c, (out, l))| {
                    for (kk, o) in out.iter_mut().enumerate() {
                        let s = c * CHUNK + kk;
                        let (ap, a) = (&fluid.pos[s], &fluid.state[s]);
                        let pa = tensile.own(a, s);
                        let mut acc = Vec3::zeros();
                        let (mut boundary_power, mut visc_power) = (0.0, 0.0);
                        let range = l.start[kk] as usize..l.start[kk + 1] as usize;
                        for (&idx, &f) in l.index[range.clone()].iter().zip(&l.f[range]) {
                            let j = (idx & !SOLID) as usize;
                            if idx & SOLID == 0 {
                                let (da, pv) =
                                    fluid_pair(a, pa, &fluid.state[j], ap - fluid.pos[j], f);
                                acc += da;
                                visc_power += pv;
                            } else {
                                let b = &solid.state[j];
                                let r_ab = ap - solid.pos[j];
                                let (pair, pv) = solid_pair(a, pa, b, r_ab, r_ab.norm_squared(), f);
                                boundary_power += pair.dot(&b.vel);
                                visc_power += pv;
                                acc += pair;
                            }
                        }
                        finish(o, acc, boundary_power, visc_power);
                    }
                }),
            None => out.par_chunks_mut(CHUNK).enumerate().for_each(|(c, out)| {
                let (mut wf, mut ws) = (Window::default(), Window::default());
                for (kk, o) in out.iter_mut().enumerate() {
                    let s = c * CHUNK + kk;
                    let (ap, a) = (&fluid.pos[s], &fluid.state[s]);
                    let cell = grid.coords(ap);
                    grid.window_into(&grid.fluid, cell, &mut wf);
                    grid.window_into(&grid.solid, cell, &mut ws);
                    let pa = tensile.own(a, s);
                    let mut acc = Vec3::zeros();
                    let (mut boundary_power, mut visc_power) = (0.0, 0.0);
                    for_each_in(&wf, &fluid.pos, ap, s, support2, |j, r_ab, r2| {
                        let f = k.grad_factor(r2.sqrt());
                        let (da, pv) = fluid_pair(a, pa, &fluid.state[j], r_ab, f);
                        acc += da;
                        visc_power += pv;
                    });
                    for_each_in(
                        &ws,
                        &solid.pos,
                        ap,
                        usize::MAX,
                        solid_radius2,
                        |j, r_ab, r2| {
                            let b = &solid.state[j];
                            let f = if SPH_SOLID {
                                k.grad_factor(r2.sqrt())
                            } else {
                                0.0
                            };
                            let (pair, pv) = solid_pair(a, pa, b, r_ab, r2, f);
                            boundary_power += pair.dot(&b.vel);
                            visc_power += pv;
                            acc += pair;
                        },
                    );
                    finish(o, acc, boundary_power, visc_power);
                }
            }),
        }
    }};
}

/// Momentum, eq. (4) with the scene's viscosity and tensile-instability control, plus
/// gravity, for every fluid particle. With dynamic boundaries (`SPH_SOLID`) boundary
/// neighbours enter with their own pressure and density and the wall's velocity; with
/// `REPULSE` they repel closer than r0. Without `lists` the neighbours are found again.
pub(crate) fn momentum<
    K: Kernel,
    V: Viscosity,
    T: Tensile,
    const SPH_SOLID: bool,
    const REPULSE: bool,
>(
    inp: &PassIn<'_, K>,
    model: &PairModel,
    visc: V,
    tensile: T,
    lists: Option<&[ListChunk]>,
    out: &mut [Rates],
) {
    #[cfg(target_arch = "x86_64")]
    if inp.isa.v3() {
        // SAFETY: the CPU has the features momentum_v3 is compiled for (`Isa::v3` checks).
        return unsafe {
            momentum_v3::<K, V, T, SPH_SOLID, REPULSE>(inp, model, visc, tensile, lists, out)
        };
    }
    momentum_body!(inp, model, visc, tensile, lists, out)
}

/// [`momentum`] compiled for x86-64-v3 (AVX2, FMA): same operations, same bits.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt,sse4.1,sse4.2")]
unsafe fn momentum_v3<
    K: Kernel,
    V: Viscosity,
    T: Tensile,
    const SPH_SOLID: bool,
    const REPULSE: bool,
>(
    inp: &PassIn<'_, K>,
    model: &PairModel,
    visc: V,
    tensile: T,
    lists: Option<&[ListChunk]>,
    out: &mut [Rates],
) {
    momentum_body!(inp, model, visc, tensile, lists, out)
}

/// Packs the particles of `list` in its cell order (positions apart; velocities, densities,
/// P/ρ², masses).
pub(crate) fn pack(
    list: &CellList,
    p: &Particles,
    pressure: impl Fn(f64) -> f64 + Sync,
    packed: &mut PackedSet,
) {
    packed.pos.clear();
    packed
        .pos
        .par_extend(list.order.par_iter().map(|&i| p.pos[i as usize]));
    packed.state.clear();
    packed.state.par_extend(
        list.order
            .par_iter()
            .map(|&i| packed_state(p, i as usize, &pressure)),
    );
}

/// The places in `order` (a boundary list's cell order) of its moving (piston) particles:
/// the only ones a kept boundary pack packs again.
pub(crate) fn moving_places(order: &[u32], kind: &[runup_state::Kind]) -> Vec<u32> {
    (0..order.len() as u32)
        .filter(|&s| kind[order[s as usize] as usize] != runup_state::Kind::Boundary)
        .collect()
}

/// Packs again only the places `at` of a set packed from `order` (as [`pack`] packs them).
pub(crate) fn repack(
    order: &[u32],
    p: &Particles,
    pressure: impl Fn(f64) -> f64,
    packed: &mut PackedSet,
    at: &[u32],
) {
    for &s in at {
        let (s, i) = (s as usize, order[s as usize] as usize);
        packed.pos[s] = p.pos[i];
        packed.state[s] = packed_state(p, i, &pressure);
    }
}

/// Slot `i`'s packed state.
#[inline]
fn packed_state(p: &Particles, i: usize, pressure: &impl Fn(f64) -> f64) -> Packed {
    let rho = p.rho[i];
    Packed {
        vel: p.vel[i],
        rho,
        p_over_rho2: pressure(rho) / (rho * rho),
        mass: p.mass[i],
    }
}

/// A slice that several threads write at distinct places (a permutation's targets: the
/// slots of a cell list's order, each listed once).
pub(crate) struct Scatter<'a, T> {
    ptr: *mut T,
    len: usize,
    _slice: std::marker::PhantomData<&'a mut [T]>,
}

// SAFETY: `at`'s contract keeps the threads to distinct elements, and `T: Send` lets a
// value be moved into the slice from another thread.
unsafe impl<T: Send> Sync for Scatter<'_, T> {}

impl<'a, T> Scatter<'a, T> {
    /// Borrows `v` for distinct writes.
    pub fn new(v: &'a mut [T]) -> Self {
        Self {
            ptr: v.as_mut_ptr(),
            len: v.len(),
            _slice: std::marker::PhantomData,
        }
    }

    /// Place `i` (bounds-checked), to read or write.
    ///
    /// # Safety
    /// No other call reaches place `i` while this `Scatter` lives.
    #[inline(always)]
    #[allow(clippy::mut_from_ref)] // distinct places: the contract
    pub unsafe fn at(&self, i: usize) -> &mut T {
        assert!(i < self.len, "scatter out of bounds");
        // SAFETY: in bounds (checked); no other call reaches place i (the contract).
        unsafe { &mut *self.ptr.add(i) }
    }

    /// Places `i..i + n` (bounds-checked), to read or write through the pointer.
    ///
    /// # Safety
    /// No other call reaches these places while the pointer is used.
    #[inline(always)]
    pub unsafe fn lanes(&self, i: usize, n: usize) -> *mut T {
        assert!(i + n <= self.len, "scatter out of bounds");
        // SAFETY: in bounds (checked).
        unsafe { self.ptr.add(i) }
    }

    /// The slice's length.
    pub fn len(&self) -> usize {
        self.len
    }
}
