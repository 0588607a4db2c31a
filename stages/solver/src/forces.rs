//! The right-hand side: continuity (3), then momentum (4) with Cleary's viscosity and the
//! boundary forces, each a gather pass over a particle's neighbours in cell order.
//!
//! Boundary particles are dynamic boundary particles (Crespo, Gómez-Gesteira & Dalrymple
//! 2007, the DualSPHysics default): their density follows the continuity equation from the
//! fluid around them (never below ρ0), their pressure the equation of state, and they enter
//! the fluid's sums like fluid particles that do not move by forces. On top, Monaghan's (1994)
//! repulsive force, the paper's boundary model, acts closer than r0 so no fluid crosses a wall.
//! Boundary particles with no fluid in the 27 cells around them do no work.

use crate::grid::{CellGrid, CellList};
use crate::kernel::CubicSpline;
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
    /// Viscous power per unit mass of a (≤ 0): ½Σ_fluid a_visc,ab · v_ab + Σ_solid a_visc,ab · v_ab
    /// (the ½ because the fluid pair is visited from both sides).
    pub visc_power: f64,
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

/// Constants of the pair terms.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PairModel {
    pub kernel: CubicSpline,
    /// ξ · 4μaμb/(μa+μb) = ξ·2μ for a uniform μ.
    pub visc: f64,
    /// η².
    pub eta2: f64,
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

/// Visits every particle b of `list` (packed in its cell order) within the support of `a`,
/// skipping slot `skip` of that list (the particle itself), in a fixed order.
#[inline(always)]
fn for_each_in(
    grid: &CellGrid,
    list: &CellList,
    packed: &[Packed],
    a: &Packed,
    skip: usize,
    support2: f64,
    mut f: impl FnMut(usize, &Packed, Vec3, f64),
) {
    grid.for_each_range(list, grid.coords(&a.pos), |lo, hi| {
        for (k, b) in packed[lo..hi].iter().enumerate() {
            if lo + k == skip {
                continue;
            }
            let r_ab = a.pos - b.pos;
            let r2 = r_ab.norm_squared();
            if r2 < support2 {
                f(lo + k, b, r_ab, r2);
            }
        }
    });
}

/// Continuity, eq. (3): dρ_a/dt = Σ_b m_b (v_a − v_b)·∇_a W_ab for every fluid particle
/// (over fluid and boundary neighbours; also counts them) and every boundary particle with
/// fluid near (over fluid neighbours). `fluid`/`solid` are packed in their lists' cell order.
pub(crate) fn continuity(
    model: &PairModel,
    grid: &CellGrid,
    fluid: &[Packed],
    solid: &[Packed],
    out_fluid: &mut [Rates],
    out_solid: &mut [f64],
    lists: &mut [Vec<Neighbour>],
) {
    let support2 = model.kernel.support().powi(2);
    let k = model.kernel;
    out_fluid
        .par_iter_mut()
        .zip(lists.par_iter_mut())
        .with_min_len(128)
        .enumerate()
        .for_each(|(s, (o, list))| {
            let a = &fluid[s];
            let mut drho = 0.0;
            list.clear();
            for (kind, l, packed, skip) in [
                (0u32, &grid.fluid, fluid, s),
                (SOLID, &grid.solid, solid, usize::MAX),
            ] {
                for_each_in(grid, l, packed, a, skip, support2, |j, b, r_ab, r2| {
                    let f = k.grad_factor(r2.sqrt());
                    drho += b.mass * (a.vel - b.vel).dot(&r_ab) * f;
                    list.push(Neighbour {
                        index: j as u32 | kind,
                        f,
                    });
                });
            }
            o.drho = drho;
            o.neighbours = list.len() as u32;
        });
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

/// Momentum, eq. (4) with Cleary's viscosity, plus gravity, for every fluid particle.
/// Boundary neighbours enter with their own pressure and density and the wall's velocity,
/// and repel closer than r0.
pub(crate) fn momentum(
    model: &PairModel,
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
                let is_solid = nb.index & SOLID != 0;
                let j = (nb.index & !SOLID) as usize;
                let b = if is_solid { &solid[j] } else { &fluid[j] };
                let r_ab = a.pos - b.pos;
                let r2 = r_ab.norm_squared();
                let vdotr = (a.vel - b.vel).dot(&r_ab);
                let visc = model.visc * vdotr / (a.rho * b.rho * (r2 + model.eta2));
                let mut pair = -r_ab * (b.mass * (a.p_over_rho2 + b.p_over_rho2 - visc) * nb.f);
                // Power of the viscous pair force along the relative velocity (≤ 0).
                let pv = b.mass * visc * nb.f * vdotr;
                if is_solid {
                    if r2 < r02 {
                        pair += model.repulsion(&r_ab, r2);
                    }
                    boundary_power += pair.dot(&b.vel);
                    visc_power += pv;
                } else {
                    visc_power += 0.5 * pv;
                }
                acc += pair;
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
