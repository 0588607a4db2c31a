//! The extrapolated wall (`solver.boundary.model = "adami"`): Adami, Hu & Adams (2012),
//! J. Comput. Phys. 231, 7057, eq. 27. Each evaluation, every boundary particle takes the
//! pressure of the fluid around it, Shepard-interpolated, plus the hydrostatic (and, on a
//! moving paddle, inertial) head between them:
//!
//! p_w = [Σ_f p_f W_wf + (g − a_w)·Σ_f ρ_f (r_w − r_f) W_wf] / Σ_f W_wf,
//!
//! floored at zero (no suction holding water to a wall), and the density of that pressure.
//! Where no fluid is within the support, ρ0. The wall then holds the fluid at the spacing the
//! fluid keeps among itself, with no compression layer and no repulsion: no standoff, which is
//! what lets a thin sheet run up a beach.

use crate::grid::CellGrid;
use rayon::prelude::*;
use runup_sph::Kernel;
use runup_sph::Tait;
use runup_state::Vec3;

/// One fluid particle as the extrapolation reads it: position, density, pressure.
pub(crate) type FluidState = (Vec3, f64, f64);

/// The densities of the boundary particles by place of `grid.solid` (`wall(s)`: position and
/// acceleration of place s), from the fluid by place of `grid.fluid` (`fluid(f)`).
/// Each a gather in cell order: the same for any thread count.
pub(crate) fn wall_densities<K: Kernel>(
    kernel: K,
    grid: &CellGrid,
    eos: Tait,
    gravity: f64,
    wall: impl Fn(usize) -> (Vec3, Vec3) + Sync,
    fluid: impl Fn(usize) -> FluidState + Sync,
) -> Vec<f64> {
    let support2 = kernel.support().powi(2);
    let g = Vec3::new(0.0, 0.0, -gravity);
    (0..grid.solid.order.len())
        .into_par_iter()
        .map(|s| {
            let (w, a) = wall(s);
            let head = g - a;
            let (mut num, mut den) = (0.0, 0.0);
            grid.for_each_range(&grid.fluid, grid.coords(&w), |lo, hi| {
                for f in lo..hi {
                    let (x, rho, p) = fluid(f);
                    let r = w - x;
                    let r2 = r.norm_squared();
                    if r2 < support2 {
                        let wk = kernel.w(r2.sqrt());
                        num += (p + rho * head.dot(&r)) * wk;
                        den += wk;
                    }
                }
            });
            if den > 0.0 {
                eos.density((num / den).max(0.0))
            } else {
                eos.rho0
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use runup_sph::CubicSpline;

    /// Under a still, hydrostatic fluid the wall takes the pressure the fluid would have at
    /// the wall's depth (exact for a linear field with a symmetric neighbourhood).
    #[test]
    fn hydrostatic_head_below_the_fluid() {
        let dp = 0.01;
        let (g, rho0) = (9.81, 1000.0);
        let eos = Tait::new(rho0, 7.0, 20.0);
        let top = 0.2;
        let mut fluid = Vec::new();
        for k in 0..20 {
            for i in -10..=10 {
                let x = Vec3::new(i as f64 * dp, 0.0, (k as f64 + 0.5) * dp);
                let p = rho0 * g * (top - x.z);
                fluid.push((x, eos.density(p), p));
            }
        }
        let wall = [
            Vec3::new(0.0, 0.0, -0.5 * dp),
            Vec3::new(0.0, 0.0, -1.5 * dp),
        ];
        let mut grid = CellGrid::with_reach(
            Vec3::new(-0.2, -0.01, -0.05),
            Vec3::new(0.2, 0.01, 0.3),
            0.026,
            2,
        );
        let pos: Vec<Vec3> = wall
            .iter()
            .copied()
            .chain(fluid.iter().map(|f| f.0))
            .collect();
        grid.build(&pos, |i| i >= wall.len());
        let k = CubicSpline::with_dimensions(1.3 * dp, 2);
        let fl = &grid.fluid.order;
        let so = &grid.solid.order;
        let rho = wall_densities(
            k,
            &grid,
            eos,
            g,
            |s| (pos[so[s] as usize], Vec3::zeros()),
            |f| fluid[fl[f] as usize - wall.len()],
        );
        for (s, &r) in rho.iter().enumerate() {
            let z = pos[so[s] as usize].z;
            let exact = rho0 * g * (top - z);
            let got = eos.pressure(r);
            assert!(
                (got - exact).abs() < 1e-3 * exact,
                "wall at z = {z}: {got} Pa, hydrostatic {exact} Pa"
            );
        }
    }
}
