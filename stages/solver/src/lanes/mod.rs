//! The pair passes in f32, eight candidates at a time (`solver.pair_precision = "f32"`).
//!
//! Positions stay f64 in the particle state. The passes read a copy of each kind's packed
//! particles in f32, structure of arrays ([`LaneSet`]): a position as its cell's x
//! coordinate and its offset from its cell's corner, so a pair's separation
//! r_ab = (cell_a − cell_b)·side + (offset_a − offset_b) keeps about seven significant digits
//! of r whatever the size of the domain (offsets are smaller than a cell); the density as
//! ρ − ρ0 too, so density differences keep theirs. A fluid particle scans each row of its
//! window (one contiguous range of cells along x) eight slots at a time: separations, r², the
//! support test, the kernel, the velocity and pressure terms are computed for eight
//! candidates at once; candidates outside the support (or past the row, or the particle
//! itself) contribute an exact zero, and a block with no candidate inside stops at the test.
//! Each sum is kept in eight lanes and added in f64 in lane order at the end, so a particle's
//! result depends only on its rows' contents: the same for any thread count. (On several
//! ranks a row near a cut holds only the halo's part of its cells, so a hit may land in
//! another lane: the same to within f32 rounding, not always bitwise.)
//!
//! On one rank the lanes are packed straight from the particle arrays ([`LaneSet::pack_from`]);
//! on several, from the packed f64 sets the halo exchange works on.
//!
//! The arithmetic is written once (`passes.rs`) and compiled twice: with AVX2 intrinsics
//! ([`avx`], picked at run time on x86-64-v3) and with plain arrays ([`portable`], any CPU,
//! or `RUNUP_BASELINE_CPU=1`). Both do the same IEEE operations (add, subtract, multiply,
//! divide, square root, compare; no fused multiply–add, no approximate reciprocal) in the
//! same order, so they give the same bits.
//!
//! No neighbour lists are kept: the momentum pass scans again, so this path holds no
//! per-pair memory. Supported: both kernels, every density diffusion, viscosity and boundary
//! model; XSPH, shifting and the tensile control need the f64 passes (refused by
//! [`crate::SolverConfig::validate`]).

use crate::forces::{Artificial, Cleary, Fourtakas, Laminar, Molteni, PackedSet, PairModel};
use crate::forces::{Rates, Scatter, CHUNK};
use crate::grid::{CellGrid, CellList};
use crate::kernel::{CubicSpline, WendlandC2};
use crate::{HeapBytes, SlotAcc};
use rayon::prelude::*;
use runup_state::{Particles, Vec3};

#[cfg(target_arch = "x86_64")]
pub(crate) mod avx;
pub(crate) mod portable;

/// Lanes per block.
pub(crate) const L: usize = 8;

/// One kind's packed particles in f32 lanes (structure of arrays, padded by [`L`]).
#[derive(Debug, Clone, Default)]
pub(crate) struct LaneSet {
    n: usize,
    /// The cell's linear index (not padded).
    cell: Vec<u32>,
    /// The cell's x coordinate.
    cx: Vec<f32>,
    /// Offset from the cell's corner \[m\].
    ox: Vec<f32>,
    oy: Vec<f32>,
    oz: Vec<f32>,
    vx: Vec<f32>,
    vy: Vec<f32>,
    vz: Vec<f32>,
    /// ρ − ρ0.
    dr: Vec<f32>,
    /// P/ρ².
    pr: Vec<f32>,
    m: Vec<f32>,
    /// 1/ρ.
    inv_rho: Vec<f32>,
    /// The boundary list's sort count ([`CellGrid::solid_sorts`]) when these lanes were last
    /// packed whole by [`LaneSet::pack_boundary`], and the lane slots of the moving (piston)
    /// particles then.
    whole: Option<(u64, Vec<u32>)>,
}

impl HeapBytes for LaneSet {
    fn heap_bytes(&self) -> usize {
        let f32s: usize = self.lanes().iter().map(|v| v.heap_bytes()).sum();
        let moving = self.whole.as_ref().map_or(0, |(_, m)| m.heap_bytes());
        self.cell.heap_bytes() + f32s + moving
    }
}

impl LaneSet {
    /// Copies `set` (in cell order on `grid`): positions, masses and the state.
    pub fn pack(&mut self, grid: &CellGrid, set: &PackedSet, rho0: f64) {
        self.positions(grid, set.len(), |s| set.pos[s], |s| set.state[s].mass);
        self.refresh(set, rho0);
    }

    /// Packs the slots `order` (one kind in cell order on `grid`) straight from the particle
    /// arrays, with the values the packed f64 set would hold (P/ρ² from `pressure`).
    pub fn pack_from(
        &mut self,
        grid: &CellGrid,
        order: &[u32],
        p: &Particles,
        pressure: impl Fn(f64) -> f64 + Sync,
        rho0: f64,
    ) {
        let at = |s: usize| order[s] as usize;
        self.positions(grid, order.len(), |s| p.pos[at(s)], |s| p.mass[at(s)]);
        self.resize_state();
        self.state_mut().enumerate().for_each(|(s, st)| {
            let i = at(s);
            let rho = p.rho[i];
            write_state(st, &p.vel[i], rho, pressure(rho) / (rho * rho), rho0);
        });
    }

    /// Packs the boundary kind (`order`, as [`LaneSet::pack_from`] takes it), packing again
    /// only its moving (piston) particles while the boundary list keeps its order since the
    /// last whole pack. That needs the fixed particles' lanes to hold what a whole pack would
    /// give: their positions never change, and their densities change only through
    /// [`LaneSet::advance_solid`], which writes the values the slots get after the step. So
    /// `incremental` may be set only where nothing else changes a boundary particle's density
    /// (the leapfrog: the two-evaluation schemes step the densities outside the lanes).
    #[allow(clippy::too_many_arguments)]
    pub fn pack_boundary(
        &mut self,
        grid: &CellGrid,
        order: &[u32],
        p: &Particles,
        pressure: impl Fn(f64) -> f64 + Sync,
        rho0: f64,
        incremental: bool,
    ) {
        let sorts = grid.solid_sorts();
        let kept = matches!(&self.whole, Some((at, _)) if *at == sorts && self.n == order.len());
        if incremental && kept {
            if let Some((_, moving)) = self.whole.take() {
                let (origin, side) = (grid.origin(), grid.cell_size());
                let [cx, ox, oy, oz, m, vx, vy, vz, dr, pr, inv_rho] = [
                    &mut self.cx,
                    &mut self.ox,
                    &mut self.oy,
                    &mut self.oz,
                    &mut self.m,
                    &mut self.vx,
                    &mut self.vy,
                    &mut self.vz,
                    &mut self.dr,
                    &mut self.pr,
                    &mut self.inv_rho,
                ]
                .map(|v| Scatter::new(v));
                let cells = Scatter::new(&mut self.cell);
                moving.par_iter().for_each(|&s| {
                    let s = s as usize;
                    let i = order[s] as usize;
                    let (c, off, cell) = place(grid, origin, side, &p.pos[i]);
                    let rho = p.rho[i];
                    // SAFETY: `moving` lists each lane place once.
                    unsafe {
                        *cx.at(s) = c;
                        (*ox.at(s), *oy.at(s), *oz.at(s)) = (off[0], off[1], off[2]);
                        *cells.at(s) = cell;
                        *m.at(s) = p.mass[i] as f32;
                        let st = StateMut {
                            vx: vx.at(s),
                            vy: vy.at(s),
                            vz: vz.at(s),
                            dr: dr.at(s),
                            pr: pr.at(s),
                            inv_rho: inv_rho.at(s),
                        };
                        write_state(st, &p.vel[i], rho, pressure(rho) / (rho * rho), rho0);
                    }
                });
                self.whole = Some((sorts, moving));
                return;
            }
        }
        self.pack_from(grid, order, p, pressure, rho0);
        self.whole = Some((sorts, crate::forces::moving_places(order, &p.kind)));
    }

    /// The velocities, densities and P/ρ² of a fluid kind after the continuity pass, straight
    /// from the particle arrays (`order` as packed; `acc` and `drho` by slot): ρ + dt·Dρ/Dt
    /// and v + a·`half_dt`, as the packed f64 set computes them.
    #[allow(clippy::too_many_arguments)]
    pub fn advance_fluid(
        &mut self,
        order: &[u32],
        p: &Particles,
        acc: &SlotAcc,
        drho: &[f64],
        dt: f64,
        half_dt: f64,
        pressure: impl Fn(f64) -> f64 + Sync,
        rho0: f64,
    ) {
        self.state_mut().enumerate().for_each(|(s, st)| {
            let i = order[s] as usize;
            let rho = p.rho[i] + dt * drho[i];
            let vel = p.vel[i] + acc[i] * half_dt;
            write_state(st, &vel, rho, pressure(rho) / (rho * rho), rho0);
        });
    }

    /// The densities and P/ρ² of a boundary kind after the continuity pass: ρ + dt·Dρ/Dt
    /// (`drho` by slot), floored at ρ0, where Dρ/Dt ≠ 0 (as the packed f64 set computes
    /// them).
    pub fn advance_solid(
        &mut self,
        order: &[u32],
        p: &Particles,
        drho: &[f64],
        dt: f64,
        pressure: impl Fn(f64) -> f64 + Sync,
        rho0: f64,
    ) {
        self.state_mut().enumerate().for_each(|(s, st)| {
            let i = order[s] as usize;
            let d = drho[i];
            if d != 0.0 {
                let rho = (p.rho[i] + dt * d).max(rho0);
                write_state(st, &p.vel[i], rho, pressure(rho) / (rho * rho), rho0);
            }
        });
    }

    /// Fills the positions (cell x and offsets), the cells and the masses of `n` particles.
    fn positions(
        &mut self,
        grid: &CellGrid,
        n: usize,
        pos: impl Fn(usize) -> Vec3 + Sync,
        mass: impl Fn(usize) -> f64 + Sync,
    ) {
        assert!(
            n < i32::MAX as usize - L,
            "too many particles for 32-bit lane slots"
        );
        self.n = n;
        for v in [
            &mut self.cx,
            &mut self.ox,
            &mut self.oy,
            &mut self.oz,
            &mut self.m,
        ] {
            // Every slot below n is written below; only the padding needs its zeros.
            v.resize(n + L, 0.0);
            v[n..].fill(0.0);
        }
        self.cell.resize(n, 0);
        // Any change of the positions ends what pack_boundary kept.
        self.whole = None;
        let (origin, side) = (grid.origin(), grid.cell_size());
        self.cx[..n]
            .par_iter_mut()
            .zip(self.ox[..n].par_iter_mut())
            .zip(self.oy[..n].par_iter_mut())
            .zip(self.oz[..n].par_iter_mut())
            .zip(self.cell.par_iter_mut())
            .zip(self.m[..n].par_iter_mut())
            .enumerate()
            .for_each(|(s, (((((cx, ox), oy), oz), cell), m))| {
                let off;
                (*cx, off, *cell) = place(grid, origin, side, &pos(s));
                (*ox, *oy, *oz) = (off[0], off[1], off[2]);
                *m = mass(s) as f32;
            });
    }

    /// Sizes the state arrays for the particles and the padding.
    fn resize_state(&mut self) {
        let n = self.n;
        for v in [
            &mut self.vx,
            &mut self.vy,
            &mut self.vz,
            &mut self.dr,
            &mut self.pr,
        ] {
            v.resize(n + L, 0.0);
            v[n..].fill(0.0);
        }
        self.inv_rho.resize(n + L, 1.0);
        // The padding is the same whatever the slots held before (particles removed).
        self.inv_rho[n..].fill(1.0);
    }

    /// The particles' state lanes, in parallel.
    fn state_mut(&mut self) -> impl IndexedParallelIterator<Item = StateMut<'_>> {
        let n = self.n;
        self.vx[..n]
            .par_iter_mut()
            .zip(self.vy[..n].par_iter_mut())
            .zip(self.vz[..n].par_iter_mut())
            .zip(self.dr[..n].par_iter_mut())
            .zip(self.pr[..n].par_iter_mut())
            .zip(self.inv_rho[..n].par_iter_mut())
            .map(|(((((vx, vy), vz), dr), pr), inv_rho)| StateMut {
                vx,
                vy,
                vz,
                dr,
                pr,
                inv_rho,
            })
    }

    /// The linear cell index of place `s`.
    #[inline(always)]
    fn cell_of(&self, s: usize) -> usize {
        self.cell[s] as usize
    }

    /// Copies the velocities, densities and P/ρ² of `set` again (after they changed).
    pub fn refresh(&mut self, set: &PackedSet, rho0: f64) {
        assert_eq!(set.len(), self.n, "refresh of a packed set of another size");
        self.resize_state();
        self.state_mut()
            .zip(set.state.par_iter())
            .for_each(|(st, s)| write_state(st, &s.vel, s.rho, s.p_over_rho2, rho0));
    }

    /// Panics unless every array holds the particles and [`L`] lanes of padding: what makes
    /// an eight-lane load from any slot below the particle count in bounds.
    fn check(&self) {
        let n = self.n + L;
        for v in self.lanes() {
            assert_eq!(v.len(), n, "lane arrays out of step with the packed set");
        }
    }

    /// The f32 arrays (padded by [`L`]).
    fn lanes(&self) -> [&Vec<f32>; 11] {
        [
            &self.cx,
            &self.ox,
            &self.oy,
            &self.oz,
            &self.vx,
            &self.vy,
            &self.vz,
            &self.dr,
            &self.pr,
            &self.m,
            &self.inv_rho,
        ]
    }
}

/// A position as its lanes hold it: the cell's x coordinate, the offset from the cell's
/// corner, and the cell's linear index.
#[inline(always)]
fn place(grid: &CellGrid, origin: Vec3, side: [f64; 3], p: &Vec3) -> (f32, [f32; 3], u32) {
    let c = grid.coords(p);
    let off = |k: usize| (p[k] - origin[k] - c[k] as f64 * side[k]) as f32;
    (c[0] as f32, [off(0), off(1), off(2)], grid.index(c) as u32)
}

/// One particle's state lanes, borrowed.
struct StateMut<'a> {
    vx: &'a mut f32,
    vy: &'a mut f32,
    vz: &'a mut f32,
    dr: &'a mut f32,
    pr: &'a mut f32,
    inv_rho: &'a mut f32,
}

/// Writes a particle's velocity, ρ − ρ0, P/ρ² and 1/ρ in f32.
#[inline(always)]
fn write_state(st: StateMut<'_>, vel: &Vec3, rho: f64, p_over_rho2: f64, rho0: f64) {
    (*st.vx, *st.vy, *st.vz) = (vel.x as f32, vel.y as f32, vel.z as f32);
    *st.dr = (rho - rho0) as f32;
    *st.pr = p_over_rho2 as f32;
    *st.inv_rho = (1.0 / rho) as f32;
}

/// The most rows a window has (reach ≤ 3).
const MAX_ROWS: usize = 49;

/// One cell's rows of one list: (lo, hi, r_y and r_z of the particle's cell corner relative
/// to the row's), cached for the particles of a cell, which follow each other.
#[derive(Clone, Copy)]
struct Rows {
    cell: usize,
    n: usize,
    rows: [(u32, u32, f32, f32); MAX_ROWS],
}

impl Default for Rows {
    fn default() -> Self {
        Self {
            cell: usize::MAX,
            n: 0,
            rows: [(0, 0, 0.0, 0.0); MAX_ROWS],
        }
    }
}

impl Rows {
    /// The rows of `list` around linear cell `cell`, unless these are already that cell's
    /// (consecutive places share cells: the cell's coordinates, two integer divisions, are
    /// worked out only on a change), or none where [`CellList::near`] says the window is
    /// empty.
    #[inline(always)]
    fn fill(&mut self, grid: &CellGrid, list: &CellList, cell: usize, side: [f64; 3]) {
        if cell == self.cell {
            return;
        }
        self.cell = cell;
        if !list.near(cell) {
            self.n = 0;
            return;
        }
        let c = grid.coords_of(cell);
        let mut n = 0;
        let rows = &mut self.rows;
        grid.for_each_row(list, c, |lo, hi, y, z| {
            let dy = ((c[1] as f64 - y as f64) * side[1]) as f32;
            let dz = ((c[2] as f64 - z as f64) * side[2]) as f32;
            rows[n] = (lo as u32, hi as u32, dy, dz);
            n += 1;
        });
        self.n = n;
    }

    #[inline(always)]
    fn rows(&self) -> &[(u32, u32, f32, f32)] {
        &self.rows[..self.n]
    }
}

/// The cubic spline's constants in f32.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Cubic8 {
    h: f32,
    inv_h: f32,
    /// σ/h².
    s: f32,
    support2: f32,
}

impl Cubic8 {
    pub fn of(k: &CubicSpline) -> Self {
        let (inv_h, sigma) = k.params();
        Self {
            h: (1.0 / inv_h) as f32,
            inv_h: inv_h as f32,
            s: (sigma * inv_h * inv_h) as f32,
            support2: (4.0 / (inv_h * inv_h)) as f32,
        }
    }
}

/// Wendland C2's constants in f32 (F = −5σ(1 − q/2)³/h²).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Wendland8 {
    inv_h: f32,
    /// −5σ/h².
    s: f32,
    support2: f32,
}

impl Wendland8 {
    pub fn of(k: &WendlandC2) -> Self {
        let (inv_h, sigma) = k.params();
        Self {
            inv_h: inv_h as f32,
            s: (-5.0 * sigma * inv_h * inv_h) as f32,
            support2: (4.0 / (inv_h * inv_h)) as f32,
        }
    }
}

/// No density diffusion.
#[derive(Debug, Clone, Copy)]
pub(crate) struct NoDiff8;

/// Molteni & Colagrossi's term, and Fourtakas' with `hydro` ≠ 0, in f32.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Delta8 {
    coef: f32,
    eta2: f32,
    hydro: f32,
    rho0: f32,
}

impl Delta8 {
    pub fn molteni(d: &Molteni, rho0: f64) -> Self {
        Self {
            coef: d.coef as f32,
            eta2: d.eta2 as f32,
            hydro: 0.0,
            rho0: rho0 as f32,
        }
    }
    pub fn fourtakas(d: &Fourtakas, rho0: f64) -> Self {
        Self {
            coef: d.coef as f32,
            eta2: d.eta2 as f32,
            hydro: d.hydro as f32,
            rho0: rho0 as f32,
        }
    }
}

/// Cleary's term in f32.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Cleary8 {
    k: f32,
    eta2: f32,
}

impl Cleary8 {
    pub fn of(v: &Cleary) -> Self {
        Self {
            k: v.k as f32,
            eta2: v.eta2 as f32,
        }
    }
}

/// Monaghan's artificial viscosity in f32 (approaching pairs).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Artificial8 {
    ach: f32,
    eta2: f32,
}

impl Artificial8 {
    pub fn of(v: &Artificial) -> Self {
        Self {
            ach: v.ach as f32,
            eta2: v.eta2 as f32,
        }
    }
}

/// Laminar viscosity in f32.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Laminar8 {
    four_nu: f32,
    eta2: f32,
}

impl Laminar8 {
    pub fn of(v: &Laminar) -> Self {
        Self {
            four_nu: v.four_nu as f32,
            eta2: v.eta2 as f32,
        }
    }
}

/// Inputs of both lane passes.
pub(crate) struct LaneIn<'a, K> {
    pub kernel: K,
    pub grid: &'a CellGrid,
    pub fluid: &'a LaneSet,
    pub solid: &'a LaneSet,
    pub rho0: f64,
    /// r0² (boundary neighbours of the repulsive-only model are taken within r0 only).
    pub r02: f64,
}

impl<'a, K> LaneIn<'a, K> {
    /// The inputs: `lanes` holds the fluid and the boundary lanes; `r0` is the repulsion's
    /// radius.
    pub fn new(
        kernel: K,
        grid: &'a CellGrid,
        lanes: &'a (LaneSet, LaneSet),
        rho0: f64,
        r0: f64,
    ) -> Self {
        Self {
            kernel,
            grid,
            fluid: &lanes.0,
            solid: &lanes.1,
            rho0,
            r02: r0 * r0,
        }
    }
}

/// A kernel both copies of the passes take.
#[cfg(target_arch = "x86_64")]
pub(crate) trait Grad8: avx::Grad8 + portable::Grad8 {}
#[cfg(target_arch = "x86_64")]
impl<T: avx::Grad8 + portable::Grad8> Grad8 for T {}
/// A density diffusion both copies of the passes take.
#[cfg(target_arch = "x86_64")]
pub(crate) trait Diff8: avx::Diff8 + portable::Diff8 {}
#[cfg(target_arch = "x86_64")]
impl<T: avx::Diff8 + portable::Diff8> Diff8 for T {}
/// A viscosity both copies of the passes take.
#[cfg(target_arch = "x86_64")]
pub(crate) trait Visc8: avx::Visc8 + portable::Visc8 {}
#[cfg(target_arch = "x86_64")]
impl<T: avx::Visc8 + portable::Visc8> Visc8 for T {}

#[cfg(not(target_arch = "x86_64"))]
pub(crate) use portable::{Diff8, Grad8, Visc8};

/// Where the lane passes put a fluid particle's rates (by its place in the packed order).
pub(crate) trait Sink: Sync {
    /// Dρ/Dt of place `s` and its neighbour count.
    ///
    /// # Safety
    /// Called at most once per place and pass.
    unsafe fn continuity(&self, s: usize, drho: f64, neighbours: u32);
    /// The acceleration of place `s` and its powers per unit mass (boundary, viscous).
    ///
    /// # Safety
    /// Called at most once per place and pass, and for the places of one chunk of
    /// [`CHUNK`] by one thread, in increasing order.
    unsafe fn momentum(&self, s: usize, acc: Vec3, boundary_power: f64, visc_power: f64);
}

/// Where the continuity pass puts the boundary particles' Dρ/Dt.
pub(crate) trait SolidSink: Sync {
    /// Dρ/Dt of boundary place `s`.
    ///
    /// # Safety
    /// Called at most once per place and pass.
    unsafe fn solid(&self, s: usize, drho: f64);
}

/// By place, as the packed f64 sets use them.
impl SolidSink for Scatter<'_, f64> {
    #[inline(always)]
    unsafe fn solid(&self, s: usize, drho: f64) {
        // SAFETY: place s once (the contract).
        unsafe { *self.at(s) = drho };
    }
}

/// Rates by place, as the packed f64 sets use them.
impl Sink for Scatter<'_, Rates> {
    #[inline(always)]
    unsafe fn continuity(&self, s: usize, drho: f64, neighbours: u32) {
        // SAFETY: place s once (the contract).
        let o = unsafe { self.at(s) };
        o.drho = drho;
        o.neighbours = neighbours;
    }
    #[inline(always)]
    unsafe fn momentum(&self, s: usize, acc: Vec3, boundary_power: f64, visc_power: f64) {
        // SAFETY: place s once (the contract).
        let o = unsafe { self.at(s) };
        o.acc = acc;
        o.boundary_power = boundary_power;
        o.visc_power = visc_power;
    }
}

/// Rates straight into the particle slots (one rank): Dρ/Dt and the acceleration at slot
/// `order[s]` (a boundary particle's Dρ/Dt at `solid_order[s]`), the powers (times the
/// mass) summed in place order within each chunk of [`CHUNK`] places (the chunks' sums then
/// added in chunk order); the neighbour counts only summed (the continuity pass returns the
/// sum).
pub(crate) struct Slots<'a> {
    /// The packed fluid order (place → slot).
    pub order: &'a [u32],
    /// The packed boundary order (place → slot).
    pub solid_order: &'a [u32],
    /// Dρ/Dt by slot.
    pub drho: Scatter<'a, f64>,
    /// The acceleration by slot, from slot `head` on.
    pub acc: Scatter<'a, Vec3>,
    /// The first slot `acc` stores.
    pub head: usize,
    /// The masses by slot.
    pub mass: &'a [f64],
    /// (boundary power, viscous power) by chunk of places, zero before the pass.
    pub powers: Scatter<'a, [f64; 2]>,
}

impl<'a> Slots<'a> {
    /// Writes into `drho` and `acc` (by slot) and adds into `powers` (by chunk of places
    /// of `order`, one entry per chunk, zero to start with).
    pub fn new(
        (order, solid_order): (&'a [u32], &'a [u32]),
        drho: &'a mut [f64],
        acc: &'a mut SlotAcc,
        mass: &'a [f64],
        powers: &'a mut [[f64; 2]],
    ) -> Self {
        let (head, acc) = acc.tail_mut();
        assert_eq!(powers.len(), order.len().div_ceil(CHUNK));
        Self {
            order,
            solid_order,
            drho: Scatter::new(drho),
            acc: Scatter::new(acc),
            head,
            mass,
            powers: Scatter::new(powers),
        }
    }
}

impl Sink for Slots<'_> {
    #[inline(always)]
    unsafe fn continuity(&self, s: usize, drho: f64, _: u32) {
        // SAFETY: the order lists each slot once, and place s comes once (the contract).
        unsafe { *self.drho.at(self.order[s] as usize) = drho };
    }
    #[inline(always)]
    unsafe fn momentum(&self, s: usize, acc: Vec3, boundary_power: f64, visc_power: f64) {
        let i = self.order[s] as usize;
        let m = self.mass[i];
        // SAFETY: as above (fluid slots are never in the head); a chunk's places come from
        // one thread, one after the other (the contract), so its sums are not shared.
        unsafe {
            *self.acc.at(i - self.head) = acc;
            let p = self.powers.at(s / CHUNK);
            p[0] += m * boundary_power;
            p[1] += m * visc_power;
        }
    }
}

impl SolidSink for Slots<'_> {
    #[inline(always)]
    unsafe fn solid(&self, s: usize, drho: f64) {
        // SAFETY: the boundary order lists each slot once (none of them fluid), and place s
        // comes once (the contract).
        unsafe { *self.drho.at(self.solid_order[s] as usize) = drho };
    }
}

/// The continuity pass on lanes (see [`crate::forces::continuity`]; no
/// [`crate::forces::Aux`] sums, no lists). Returns the numbers of (fluid, neighbour) pairs
/// and of (boundary, fluid) pairs.
pub(crate) fn continuity<K: Grad8, D: Diff8, O: Sink, S: SolidSink, const SPH_SOLID: bool>(
    inp: &LaneIn<'_, K>,
    diff: D,
    out_fluid: &O,
    out_solid: &S,
) -> (u64, u64) {
    inp.fluid.check();
    inp.solid.check();
    #[cfg(target_arch = "x86_64")]
    if crate::forces::x86_v3() {
        // SAFETY: the CPU has AVX2 and FMA (checked by x86_v3).
        return unsafe {
            avx::continuity::<K, D, O, S, SPH_SOLID>(inp, diff, out_fluid, out_solid)
        };
    }
    portable::continuity::<K, D, O, S, SPH_SOLID>(inp, diff, out_fluid, out_solid)
}

/// The momentum pass on lanes (see [`crate::forces::momentum`]; no tensile control, the
/// neighbours found again).
pub(crate) fn momentum<K: Grad8, V: Visc8, O: Sink, const SPH_SOLID: bool, const REPULSE: bool>(
    inp: &LaneIn<'_, K>,
    model: &PairModel,
    visc: V,
    out: &O,
) {
    inp.fluid.check();
    inp.solid.check();
    #[cfg(target_arch = "x86_64")]
    if crate::forces::x86_v3() {
        // SAFETY: the CPU has AVX2 and FMA (checked by x86_v3).
        return unsafe { avx::momentum::<K, V, O, SPH_SOLID, REPULSE>(inp, model, visc, out) };
    }
    portable::momentum::<K, V, O, SPH_SOLID, REPULSE>(inp, model, visc, out)
}
