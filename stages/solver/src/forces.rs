//! The right-hand side: continuity (3), then momentum (4) with Cleary's viscosity and the
//! boundary forces, each a gather pass over a particle's neighbours in cell order.
//!
//! Boundary particles are dynamic boundary particles (Crespo, Gómez-Gesteira & Dalrymple
//! 2007, the DualSPHysics default): their density follows the continuity equation from the
//! fluid around them (never below ρ0), their pressure the equation of state, and they enter
//! the fluid's sums like fluid particles that do not move by forces. On top, Monaghan's (1994)
//! repulsive force, the paper's boundary model, acts closer than r0 so no fluid crosses a wall.
//! Boundary particles with no fluid in the 27 cells around them do no work.

use crate::grid::CellGrid;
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
    pub fluid: bool,
}

/// What the pair loop produces for one particle.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Rates {
    pub acc: Vec3,
    pub drho: f64,
    pub neighbours: u32,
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

/// Visits every neighbour b ≠ a within the support of sorted slot `s`, in a fixed order.
#[inline(always)]
fn for_each_pair(
    grid: &CellGrid,
    packed: &[Packed],
    s: usize,
    support2: f64,
    mut f: impl FnMut(&Packed, Vec3, f64),
) {
    let a = &packed[s];
    grid.for_each_neighbour_range(grid.coords(&a.pos), |lo, hi| {
        for (k, b) in packed[lo..hi].iter().enumerate() {
            if lo + k == s {
                continue;
            }
            let r_ab = a.pos - b.pos;
            let r2 = r_ab.norm_squared();
            if r2 < support2 {
                f(b, r_ab, r2);
            }
        }
    });
}

/// Continuity, eq. (3): dρ_a/dt = Σ_b m_b (v_a − v_b)·∇_a W_ab. Fluid particles sum over all
/// neighbours; boundary particles over fluid neighbours only, and only when fluid is near.
/// Also counts each fluid particle's neighbours.
pub(crate) fn continuity(model: &PairModel, grid: &CellGrid, packed: &[Packed], out: &mut [Rates]) {
    let support2 = model.kernel.support().powi(2);
    out.par_iter_mut()
        .with_min_len(256)
        .enumerate()
        .for_each(|(s, o)| {
            let a = &packed[s];
            o.drho = 0.0;
            o.neighbours = 0;
            let (mut drho, mut n) = (0.0, 0u32);
            if a.fluid {
                for_each_pair(grid, packed, s, support2, |b, r_ab, r2| {
                    let f = model.kernel.grad_factor(r2.sqrt());
                    drho += b.mass * (a.vel - b.vel).dot(&r_ab) * f;
                    n += 1;
                });
            } else if grid.fluid_near(grid.coords(&a.pos)) {
                for_each_pair(grid, packed, s, support2, |b, r_ab, r2| {
                    if b.fluid {
                        let f = model.kernel.grad_factor(r2.sqrt());
                        drho += b.mass * (a.vel - b.vel).dot(&r_ab) * f;
                    }
                });
            }
            o.drho = drho;
            o.neighbours = n;
        });
}

/// Momentum, eq. (4) with Cleary's viscosity, plus gravity, for every fluid slot. Boundary
/// neighbours enter with their own pressure and density and the wall's velocity, and repel
/// closer than r0.
pub(crate) fn momentum(model: &PairModel, grid: &CellGrid, packed: &[Packed], out: &mut [Rates]) {
    let support2 = model.kernel.support().powi(2);
    let r02 = model.r0 * model.r0;
    let g = Vec3::new(0.0, 0.0, -model.gravity);
    out.par_iter_mut()
        .with_min_len(256)
        .enumerate()
        .for_each(|(s, o)| {
            let a = &packed[s];
            if !a.fluid {
                o.acc = Vec3::zeros();
                return;
            }
            let mut acc = Vec3::zeros();
            for_each_pair(grid, packed, s, support2, |b, r_ab, r2| {
                let f = model.kernel.grad_factor(r2.sqrt());
                let vdotr = (a.vel - b.vel).dot(&r_ab);
                let visc = model.visc * vdotr / (a.rho * b.rho * (r2 + model.eta2));
                acc -= r_ab * (b.mass * (a.p_over_rho2 + b.p_over_rho2 - visc) * f);
                if !b.fluid && r2 < r02 {
                    acc += model.repulsion(&r_ab, r2);
                }
            });
            o.acc = acc + g;
        });
}

/// Packs the state in cell order (positions, velocities, densities, P/ρ², masses).
pub(crate) fn pack(
    grid: &CellGrid,
    p: &Particles,
    pressure: impl Fn(f64) -> f64 + Sync,
    packed: &mut Vec<Packed>,
) {
    packed.clear();
    packed.par_extend(grid.order.par_iter().map(|&i| {
        let i = i as usize;
        let fluid = p.kind[i].is_fluid();
        let rho = p.rho[i];
        let pr = pressure(rho);
        Packed {
            pos: p.pos[i],
            vel: p.vel[i],
            rho,
            p_over_rho2: pr / (rho * rho),
            mass: p.mass[i],
            fluid,
        }
    }));
}
