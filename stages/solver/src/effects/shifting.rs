//! δ+-SPH's particle shifting (`[solver.shifting] form = "sun"`, Sun, Colagrossi, Marrone &
//! Zhang 2017, CMAME 315), from the continuity pass's ∇C and ∇·r sums.

use crate::forces::Aux;
use crate::forces::PackedSet;
use crate::grid::CellGrid;
use rayon::prelude::*;
use runup_state::Vec3;

/// δ+-SPH's shifting (`form = "sun"`, Sun et al. 2017) with the parameters in force.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SunShift {
    /// A h V [m²/s]: δv = −A h V ∇C in the bulk.
    pub speed: f64,
    /// ∇·r below which a particle is on the free surface (no shift).
    pub surface: f64,
    /// ∇·r below which a particle is in the surface region (tangential shift only).
    pub region: f64,
    /// The largest |δv| [m/s].
    pub max_speed: f64,
    /// (2h)²: the neighbours whose ∇C smooths the surface normal.
    pub support2: f64,
}

impl SunShift {
    /// The shifting velocity of every packed fluid slot, from the continuity pass's sums: ∇C
    /// plus its anti-clumping part (`Aux::clump`, R (W_ab/W(dp))⁴ added to 1 in ∇C's pair
    /// weight, summed by the continuity pass; zero with `anti_clumping = 0`).
    /// Written into `out` (by packed slot; its storage reused from step to step).
    pub(crate) fn drift(
        &self,
        grid: &CellGrid,
        fluid: &PackedSet,
        aux: &[Aux],
        out: &mut Vec<Vec3>,
    ) {
        let pos = &fluid.pos[..];
        out.clear();
        out.par_extend((0..aux.len()).into_par_iter().map(|s| {
            let x = &aux[s];
            if x.div_r < self.surface {
                return Vec3::zeros();
            }
            let g = x.grad_c + x.clump;
            let d = g * -self.speed;
            let d = if x.div_r < self.region {
                self.along_surface(d, Self::normal(grid, pos, aux, s, self.support2))
            } else {
                d
            };
            let m = d.norm();
            if m > self.max_speed {
                d * (self.max_speed / m)
            } else {
                d
            }
        }));
    }

    /// (I − n⊗n) d: the part of `d` along the surface of outward normal `n` (a unit vector,
    /// or zero where no normal is defined, which leaves `d` as it is).
    fn along_surface(&self, d: Vec3, n: Vec3) -> Vec3 {
        d - n * n.dot(&d)
    }

    /// Outward unit normal of the concentration field at packed slot `s`, smoothed over its
    /// fluid neighbours: n ∝ −Σ_b V_b ∇C_b (1 − r²/(2h)²)² (V_b taken equal, the weight any
    /// smooth one of compact support, since only the direction counts), or zero if the sum
    /// vanishes. The particle's own ∇C alone would not do: δv ∝ −∇C is parallel to it, so
    /// the projection would remove the whole shift; the smoothed field keeps the surface's
    /// direction and leaves the particle's disorder-driven part of ∇C along the surface.
    fn normal(grid: &CellGrid, pos: &[Vec3], aux: &[Aux], s: usize, support2: f64) -> Vec3 {
        let a = &pos[s];
        let mut g = Vec3::zeros();
        grid.for_each_range(&grid.fluid, grid.coords(a), |lo, hi| {
            for (k, b) in pos[lo..hi].iter().enumerate() {
                let r2 = (a - b).norm_squared();
                if r2 < support2 {
                    let w = 1.0 - r2 / support2;
                    g += aux[lo + k].grad_c * (w * w);
                }
            }
        });
        let m = g.norm();
        if m > 0.0 {
            g * (-1.0 / m)
        } else {
            g
        }
    }
}
