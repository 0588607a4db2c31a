//! The lane passes' inputs ([`LaneIn`]): the grid, both kinds' lanes, the kernel and the pair model.

use super::*;

/// Inputs of both lane passes.
pub(crate) struct LaneIn<'a, K> {
    pub kernel: K,
    pub grid: &'a CellGrid,
    pub fluid: &'a LaneSet,
    pub solid: &'a LaneSet,
    pub rho0: f64,
    /// r0² (boundary neighbours of the repulsive-only model are taken within r0 only).
    pub r02: f64,
    /// The widest copy of the passes to run (the solver's `solver.simd`).
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    pub isa: Isa,
}

impl<'a, K> LaneIn<'a, K> {
    /// The inputs: `lanes` holds the fluid and the boundary lanes; `r0` is the repulsion's
    /// radius; `isa` the widest copy of the passes to run.
    pub fn new(
        kernel: K,
        grid: &'a CellGrid,
        lanes: &'a (LaneSet, LaneSet),
        rho0: f64,
        r0: f64,
        isa: Isa,
    ) -> Self {
        Self {
            kernel,
            grid,
            fluid: &lanes.0,
            solid: &lanes.1,
            rho0,
            r02: r0 * r0,
            isa,
        }
    }
}
