//! The right-hand side: continuity (3), then momentum (4), each a gather pass over a
//! particle's neighbours in cell order.
//!
//! Both passes are generic over the terms the scene enables (kernel, density diffusion,
//! viscosity model, boundary model, XSPH/shifting sums) and monomorphised per combination, so
//! a term the scene does not name leaves no branch in the pair loop (`if D::ON` and const
//! generics fold at compile time).
//!
//! Boundary particles are, by default, dynamic boundary particles (Crespo, Gómez-Gesteira &
//! Dalrymple 2007, the DualSPHysics default): their density follows the continuity equation
//! from the fluid around them (never below ρ0), their pressure the equation of state, and they
//! enter the fluid's sums like fluid particles that do not move by forces. On top, Monaghan's
//! (1994) repulsive force, the paper's boundary model, acts closer than r0 so no fluid crosses
//! a wall. Boundary particles with no fluid in the 27 cells around them do no work.

use crate::grid::{CellGrid, CellList};
use crate::kernel::Kernel;
use rayon::prelude::*;
use runup_state::{Particles, Vec3};

/// One particle's state as the pair loop reads it, packed in cell order for locality.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Packed {
    pub pos: Vec3,
    pub vel: Vec3,
    pub rho: f64,
    /// P/ρ².
    pub p_over_rho2: f64,
    pub mass: f64,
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
}

/// Marks a boundary neighbour in [`Neighbour::index`].
pub(crate) const SOLID: u32 = 1 << 31;

/// A neighbour found by the continuity pass, reused by the momentum pass (same positions).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Neighbour {
    /// Index into the packed fluid array, or into the packed boundary array if `SOLID` is set.
    pub index: u32,
    /// F(r) = (dW/dr)/r.
    pub f: f64,
}

/// A density diffusion term of the continuity equation (fluid–fluid pairs).
pub(crate) trait Diffusion: Copy + Send + Sync {
    /// Whether the term exists (folds the call away when not).
    const ON: bool;
    /// The pair's contribution to Dρ_a/dt.
    fn term(&self, a: &Packed, b: &Packed, r2: f64, f: f64) -> f64;
}

/// No density diffusion (the paper).
#[derive(Debug, Clone, Copy)]
pub(crate) struct NoDiffusion;

impl Diffusion for NoDiffusion {
    const ON: bool = false;
    #[inline(always)]
    fn term(&self, _: &Packed, _: &Packed, _: f64, _: f64) -> f64 {
        0.0
    }
}

/// Molteni & Colagrossi (2009): 2δhc_s Σ (m_b/ρ_b)(ρ_b − ρ_a)(−r_ab·∇W)/(r² + η²).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Molteni {
    /// 2δhc_s.
    pub coef: f64,
    pub eta2: f64,
}

impl Diffusion for Molteni {
    const ON: bool = true;
    #[inline(always)]
    fn term(&self, a: &Packed, b: &Packed, r2: f64, f: f64) -> f64 {
        -self.coef * (b.mass / b.rho) * (b.rho - a.rho) * f * r2 / (r2 + self.eta2)
    }
}

/// Fourtakas et al. (2019): Molteni's term on the dynamic density difference
/// (ρ_b − ρ_a) − ρ0 g (z_a − z_b)/c_s² (the hydrostatic difference, linearised Tait).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Fourtakas {
    pub coef: f64,
    pub eta2: f64,
    /// ρ0 g / c_s².
    pub hydro: f64,
}

impl Diffusion for Fourtakas {
    const ON: bool = true;
    #[inline(always)]
    fn term(&self, a: &Packed, b: &Packed, r2: f64, f: f64) -> f64 {
        let dynamic = (b.rho - a.rho) - self.hydro * (a.pos.z - b.pos.z);
        -self.coef * (b.mass / b.rho) * dynamic * f * r2 / (r2 + self.eta2)
    }
}

/// A viscosity term of the momentum equation.
pub(crate) trait Viscosity: Copy + Send + Sync {
    /// The viscous acceleration of a due to b and its power a_visc · v_ab (≤ 0).
    fn pair(&self, a: &Packed, b: &Packed, r_ab: &Vec3, r2: f64, vdotr: f64, f: f64)
        -> (Vec3, f64);
}

/// Cleary's term of eq. (4) for a uniform μ: ξ·2μ (v_ab·r_ab)/(ρaρb(r² + η²)) · r_ab F.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Cleary {
    /// ξ · 4μaμb/(μa+μb) = ξ·2μ.
    pub k: f64,
    pub eta2: f64,
}

impl Viscosity for Cleary {
    #[inline(always)]
    fn pair(
        &self,
        a: &Packed,
        b: &Packed,
        r_ab: &Vec3,
        r2: f64,
        vdotr: f64,
        f: f64,
    ) -> (Vec3, f64) {
        let s = b.mass * self.k * vdotr / (a.rho * b.rho * (r2 + self.eta2)) * f;
        (r_ab * s, s * vdotr)
    }
}

/// Monaghan's artificial viscosity, approaching pairs only:
/// Π = −α c_s h (v_ab·r_ab)/((r² + η²) ρ̄), a = −m_b Π ∇W.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Artificial {
    /// α c_s h.
    pub ach: f64,
    pub eta2: f64,
}

impl Viscosity for Artificial {
    #[inline(always)]
    fn pair(
        &self,
        a: &Packed,
        b: &Packed,
        r_ab: &Vec3,
        r2: f64,
        vdotr: f64,
        f: f64,
    ) -> (Vec3, f64) {
        if vdotr < 0.0 {
            let pi = -self.ach * vdotr / ((r2 + self.eta2) * 0.5 * (a.rho + b.rho));
            let s = -b.mass * pi * f;
            (r_ab * s, s * vdotr)
        } else {
            (Vec3::zeros(), 0.0)
        }
    }
}

/// Laminar viscosity (Lo & Shao 2002): m_b 4ν r²F/((ρa+ρb)(r² + η²)) v_ab.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Laminar {
    /// 4ν.
    pub four_nu: f64,
    pub eta2: f64,
}

impl Viscosity for Laminar {
    #[inline(always)]
    fn pair(&self, a: &Packed, b: &Packed, _: &Vec3, r2: f64, _: f64, f: f64) -> (Vec3, f64) {
        let vab = a.vel - b.vel;
        let s = b.mass * self.four_nu * r2 * f / ((a.rho + b.rho) * (r2 + self.eta2));
        (vab * s, s * vab.norm_squared())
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

/// Visits every particle b of `list` (packed in its cell order) within `radius2` of `a`,
/// skipping slot `skip` of that list (the particle itself), in a fixed order.
#[inline(always)]
fn for_each_in(
    grid: &CellGrid,
    list: &CellList,
    packed: &[Packed],
    a: &Packed,
    skip: usize,
    radius2: f64,
    mut f: impl FnMut(usize, &Packed, Vec3, f64),
) {
    grid.for_each_range(list, grid.coords(&a.pos), |lo, hi| {
        for (k, b) in packed[lo..hi].iter().enumerate() {
            if lo + k == skip {
                continue;
            }
            let r_ab = a.pos - b.pos;
            let r2 = r_ab.norm_squared();
            if r2 < radius2 {
                f(lo + k, b, r_ab, r2);
            }
        }
    });
}

/// Inputs of the continuity pass.
pub(crate) struct ContinuityIn<'a, K, D> {
    pub kernel: K,
    pub diffusion: D,
    pub grid: &'a CellGrid,
    pub fluid: &'a [Packed],
    pub solid: &'a [Packed],
    /// r0² (boundary neighbours of the repulsive model are listed within r0 only).
    pub r02: f64,
}

/// Continuity, eq. (3): dρ_a/dt = Σ_b m_b (v_a − v_b)·∇_a W_ab (+ diffusion) for every fluid
/// particle and, with dynamic boundaries (`SPH_SOLID`), every boundary particle with fluid
/// near (over fluid neighbours). Records each fluid particle's neighbour list for the
/// momentum pass, and with `AUX` the XSPH and shifting sums.
pub(crate) fn continuity<K: Kernel, D: Diffusion, const SPH_SOLID: bool, const AUX: bool>(
    inp: &ContinuityIn<'_, K, D>,
    out_fluid: &mut [Rates],
    out_solid: &mut [f64],
    aux: &mut [Aux],
    lists: &mut [Vec<Neighbour>],
) {
    let support2 = inp.kernel.support().powi(2);
    let (k, diff, grid, fluid, solid) = (inp.kernel, inp.diffusion, inp.grid, inp.fluid, inp.solid);
    let solid_radius2 = if SPH_SOLID {
        support2
    } else {
        inp.r02.min(support2)
    };
    let row = |s: usize, o: &mut Rates, list: &mut Vec<Neighbour>| -> Aux {
        let a = &fluid[s];
        let mut drho = 0.0;
        let mut ax = Aux::default();
        list.clear();
        for_each_in(
            grid,
            &grid.fluid,
            fluid,
            a,
            s,
            support2,
            |j, b, r_ab, r2| {
                let r = r2.sqrt();
                let f = k.grad_factor(r);
                drho += b.mass * (a.vel - b.vel).dot(&r_ab) * f;
                if D::ON {
                    drho += diff.term(a, b, r2, f);
                }
                if AUX {
                    let vol = b.mass / b.rho;
                    ax.xsph += (b.vel - a.vel) * (2.0 * b.mass / (a.rho + b.rho) * k.w(r));
                    ax.grad_c += r_ab * (vol * f);
                    ax.div_r -= vol * r2 * f;
                }
                list.push(Neighbour { index: j as u32, f });
            },
        );
        for_each_in(
            grid,
            &grid.solid,
            solid,
            a,
            usize::MAX,
            solid_radius2,
            |j, b, r_ab, r2| {
                let f = k.grad_factor(r2.sqrt());
                if SPH_SOLID {
                    drho += b.mass * (a.vel - b.vel).dot(&r_ab) * f;
                    if AUX {
                        let vol = b.mass / b.rho;
                        ax.grad_c += r_ab * (vol * f);
                        ax.div_r -= vol * r2 * f;
                    }
                }
                list.push(Neighbour {
                    index: j as u32 | SOLID,
                    f,
                });
            },
        );
        o.drho = drho;
        o.neighbours = list.len() as u32;
        ax
    };
    if AUX {
        out_fluid
            .par_iter_mut()
            .zip(lists.par_iter_mut())
            .zip(aux.par_iter_mut())
            .with_min_len(128)
            .enumerate()
            .for_each(|(s, ((o, list), x))| *x = row(s, o, list));
    } else {
        out_fluid
            .par_iter_mut()
            .zip(lists.par_iter_mut())
            .with_min_len(128)
            .enumerate()
            .for_each(|(s, (o, list))| {
                row(s, o, list);
            });
    }
    if !SPH_SOLID {
        return;
    }
    out_solid
        .par_iter_mut()
        .with_min_len(256)
        .enumerate()
        .for_each(|(s, o)| {
            let a = &solid[s];
            let mut drho = 0.0;
            for_each_in(
                grid,
                &grid.fluid,
                fluid,
                a,
                usize::MAX,
                support2,
                |_, b, r_ab, r2| {
                    drho += b.mass * (a.vel - b.vel).dot(&r_ab) * k.grad_factor(r2.sqrt());
                },
            );
            *o = drho;
        });
}

/// Momentum, eq. (4) with the scene's viscosity, plus gravity, for every fluid particle.
/// With dynamic boundaries (`SPH_SOLID`) boundary neighbours enter with their own pressure
/// and density and the wall's velocity; with `REPULSE` they repel closer than r0.
pub(crate) fn momentum<V: Viscosity, const SPH_SOLID: bool, const REPULSE: bool>(
    model: &PairModel,
    visc: V,
    fluid: &[Packed],
    solid: &[Packed],
    lists: &[Vec<Neighbour>],
    out: &mut [Rates],
) {
    let r02 = model.r0 * model.r0;
    let g = Vec3::new(0.0, 0.0, -model.gravity);
    out.par_iter_mut()
        .zip(lists.par_iter())
        .with_min_len(128)
        .enumerate()
        .for_each(|(s, (o, list))| {
            let a = &fluid[s];
            let mut acc = Vec3::zeros();
            let (mut boundary_power, mut visc_power) = (0.0, 0.0);
            for nb in list {
                let j = (nb.index & !SOLID) as usize;
                if nb.index & SOLID == 0 {
                    let b = &fluid[j];
                    let r_ab = a.pos - b.pos;
                    let r2 = r_ab.norm_squared();
                    let vdotr = (a.vel - b.vel).dot(&r_ab);
                    let (av, pv) = visc.pair(a, b, &r_ab, r2, vdotr, nb.f);
                    acc += av - r_ab * (b.mass * (a.p_over_rho2 + b.p_over_rho2) * nb.f);
                    visc_power += 0.5 * pv;
                } else {
                    let b = &solid[j];
                    let r_ab = a.pos - b.pos;
                    let r2 = r_ab.norm_squared();
                    let mut pair = Vec3::zeros();
                    if SPH_SOLID {
                        let vdotr = (a.vel - b.vel).dot(&r_ab);
                        let (av, pv) = visc.pair(a, b, &r_ab, r2, vdotr, nb.f);
                        pair = av - r_ab * (b.mass * (a.p_over_rho2 + b.p_over_rho2) * nb.f);
                        visc_power += pv;
                    }
                    if REPULSE && r2 < r02 {
                        pair += model.repulsion(&r_ab, r2);
                    }
                    boundary_power += pair.dot(&b.vel);
                    acc += pair;
                }
            }
            o.acc = acc + g;
            o.boundary_power = boundary_power;
            o.visc_power = visc_power;
        });
}

/// Packs the particles of `list` in its cell order (positions, velocities, densities, P/ρ²,
/// masses).
pub(crate) fn pack(
    list: &CellList,
    p: &Particles,
    pressure: impl Fn(f64) -> f64 + Sync,
    packed: &mut Vec<Packed>,
) {
    packed.clear();
    packed.par_extend(list.order.par_iter().map(|&i| {
        let i = i as usize;
        let rho = p.rho[i];
        Packed {
            pos: p.pos[i],
            vel: p.vel[i],
            rho,
            p_over_rho2: pressure(rho) / (rho * rho),
            mass: p.mass[i],
        }
    }));
}
