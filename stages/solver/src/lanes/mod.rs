//! The pair passes in f32, [`L`] = 16 candidates at a time (`solver.pair_precision = "f32"`).
//!
//! Positions stay f64 in the particle state. The passes read a copy of each kind's packed
//! particles in f32, structure of arrays ([`LaneSet`]): a position as its cell's x
//! coordinate and its offset from its cell's corner, so a pair's separation
//! r_ab = (cell_a − cell_b)·side + (offset_a − offset_b) keeps about seven significant digits
//! of r whatever the size of the domain (offsets are smaller than a cell); the density as
//! ρ − ρ0 too, so density differences keep theirs. A fluid particle scans each row of its
//! window (one contiguous range of cells along x) sixteen slots at a time: separations, r², the
//! support test, the kernel, the velocity and pressure terms are computed for sixteen
//! candidates at once; candidates outside the support (or past the row, or the particle
//! itself) contribute an exact zero, and a block with no candidate inside stops at the test.
//! Each sum is kept in sixteen lanes and added in f64 in lane order at the end, so a particle's
//! result depends only on its rows' contents: the same for any thread count. (On several
//! ranks a row near a cut holds only the halo's part of its cells, so a hit may land in
//! another lane: the same to within f32 rounding, not always bitwise.)
//!
//! On one rank the lanes are packed straight from the particle arrays ([`LaneSet::pack_from`]),
//! and each pair is evaluated once for both particles ([`continuity_sym`], [`momentum_sym`]):
//! a particle scans the half of its window ahead of it, keeps its own terms in lanes as
//! above and adds the other particle's sixteen at a time into f32 sums by place ([`Recv`]),
//! slab by slab in two colours ([`Slabs`]) so that each sum is taken in one order whatever
//! the thread count; the boundary particles' Dρ/Dt come from the same scans. On several
//! ranks the lanes are packed from the packed f64 sets the halo exchange works on, and each
//! particle sums all its pairs itself ([`continuity`], [`momentum`]).
//!
//! The arithmetic is written once (`passes.rs`) and compiled three times: with AVX-512
//! intrinsics ([`avx512`], one `zmm` register a block, picked at run time on x86-64-v4 unless
//! `RUNUP_NO_AVX512=1`), with AVX2 intrinsics ([`avx`], two `ymm` registers a block, on
//! x86-64-v3) and with plain arrays ([`portable`], any CPU, or `RUNUP_BASELINE_CPU=1`). All
//! do the same IEEE operations (add, subtract, multiply, divide, square root, compare; no
//! fused multiply–add, no approximate reciprocal) on the same 16-lane blocks in the same
//! order, so they give the same bits. Sixteen lanes, not eight, because the AVX-512 copy
//! then scans and computes a block in one register: on `f32_paper` a step takes 0.068 s
//! there against 0.094 s for eight-lane AVX2 blocks (1 thread), while the AVX2 copy of the
//! sixteen-lane blocks is as fast as the eight-lane one was.
//!
//! No neighbour lists are kept: the momentum pass scans again, so this path holds no
//! per-pair memory. Supported: both kernels, every density diffusion, viscosity and boundary
//! model; XSPH, shifting and the tensile control need the f64 passes (refused by
//! [`crate::SolverConfig::validate`]).

use crate::forces::{Artificial, Cleary, Fourtakas, Laminar, Molteni, PackedSet, PairModel};
use crate::forces::{Rates, Scatter};
use crate::grid::{CellGrid, CellList};
use crate::kernel::{CubicSpline, WendlandC2};
use crate::memory::HeapBytes;
use crate::slots::SlotAcc;
use rayon::prelude::*;
use runup_state::{Particles, Vec3};
use std::sync::atomic::{AtomicU32, AtomicU8};

#[cfg(target_arch = "x86_64")]
pub(crate) mod avx;
#[cfg(target_arch = "x86_64")]
pub(crate) mod avx512;
pub(crate) mod portable;

/// Lanes per block: one AVX-512 register, two AVX2 registers.
pub(crate) const L: usize = 16;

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
    /// By place, whether the slot's Dρ/Dt may be non-zero ([`LaneSet::finish_solid`] wrote
    /// a non-zero one last time); empty after a whole pack (every place then counts as
    /// live), since the places then map to other slots.
    live: Vec<bool>,
}

impl HeapBytes for LaneSet {
    fn heap_bytes(&self) -> usize {
        let f32s: usize = self.lanes().iter().map(|v| v.heap_bytes()).sum();
        let moving = self.whole.as_ref().map_or(0, |(_, m)| m.heap_bytes());
        self.cell.heap_bytes() + f32s + moving + self.live.heap_bytes()
    }
}

impl LaneSet {
    /// Copies `set` (in cell order on `grid`): positions, masses and the state.
    pub fn pack(&mut self, grid: &CellGrid, set: &PackedSet, rho0: f64) {
        self.positions(grid, set.len(), |s| set.pos[s], |s| set.state[s].mass, true);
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
        // One rank: the symmetric passes walk the cells, so no cell per place is kept.
        self.positions(
            grid,
            order.len(),
            |s| p.pos[at(s)],
            |s| p.mass[at(s)],
            false,
        );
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
                let cells = (!self.cell.is_empty()).then(|| Scatter::new(&mut self.cell));
                moving.par_iter().for_each(|&s| {
                    let s = s as usize;
                    let i = order[s] as usize;
                    let (c, off, cell) = place(grid, origin, side, &p.pos[i]);
                    let rho = p.rho[i];
                    // SAFETY: `moving` lists each lane place once.
                    unsafe {
                        *cx.at(s) = c;
                        (*ox.at(s), *oy.at(s), *oz.at(s)) = (off[0], off[1], off[2]);
                        if let Some(cells) = &cells {
                            *cells.at(s) = cell;
                        }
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

    /// The boundary places' Dρ/Dt from the symmetric continuity pass (`recv`, by place,
    /// left zero) into the slots' `drho`, and where it is not zero and `dt` is not, their new
    /// densities (ρ + dt·Dρ/Dt, at least ρ0, with the pressure from `pressure`) into these
    /// lanes and the slots' `rho` and `pres` at once: one pass over the places for what
    /// the momentum pass reads and what the step keeps. A place whose Dρ/Dt is zero now and
    /// was zero when last written (most walls have no fluid near) leaves its slot alone, so
    /// the slots, which are not in cell order, are reached only near the fluid. The velocity
    /// lanes are left as packed: a boundary particle's velocity changes only by the piston's
    /// motion, which [`LaneSet::pack_boundary`] packs again before each evaluation.
    pub fn finish_solid(
        &mut self,
        order: &[u32],
        recv: &mut [f32],
        (drho, rho, pres): (&mut [f64], &mut [f64], &mut [f64]),
        dt: f64,
        pressure: impl Fn(f64) -> f64 + Sync,
        rho0: f64,
    ) {
        assert!(
            order.len() == self.n && recv.len() == self.n,
            "boundary lanes out of step"
        );
        let mut live = std::mem::take(&mut self.live);
        if live.len() != self.n {
            live.clear();
            live.resize(self.n, true);
        }
        let (drho, rho, pres) = (Scatter::new(drho), Scatter::new(rho), Scatter::new(pres));
        self.state_mut()
            .zip(recv.par_iter_mut().zip(live.par_iter_mut()))
            .enumerate()
            .for_each(|(s, (st, (v, live)))| {
                let d = f64::from(std::mem::take(v));
                if d == 0.0 && !*live {
                    return;
                }
                *live = d != 0.0;
                let i = order[s] as usize;
                // SAFETY: the order lists each slot once.
                unsafe {
                    *drho.at(i) = d;
                    if d != 0.0 && dt != 0.0 {
                        let r = (*rho.at(i) + dt * d).max(rho0);
                        let p = pressure(r);
                        (*rho.at(i), *pres.at(i)) = (r, p);
                        write_density(st, r, p / (r * r), rho0);
                    }
                }
            });
        self.live = live;
    }

    /// The extrapolated wall's densities (`rho` by place, [`crate::adami`]) into the lanes and
    /// the slots, with Dρ/Dt zero (nothing steps them) and the lanes' own rates dropped.
    pub fn set_solid(
        &mut self,
        order: &[u32],
        recv: &mut [f32],
        rho: &[f64],
        (drho, rho_slot, pres): (&mut [f64], &mut [f64], &mut [f64]),
        pressure: impl Fn(f64) -> f64 + Sync,
        rho0: f64,
    ) {
        assert!(
            order.len() == self.n && recv.len() == self.n && rho.len() == self.n,
            "boundary lanes out of step"
        );
        recv.fill(0.0);
        let (drho, rho_slot, pres) = (
            Scatter::new(drho),
            Scatter::new(rho_slot),
            Scatter::new(pres),
        );
        self.state_mut()
            .zip(rho.par_iter())
            .enumerate()
            .for_each(|(s, (st, &r))| {
                let i = order[s] as usize;
                let p = pressure(r);
                // SAFETY: the order lists each slot once.
                unsafe {
                    (*drho.at(i), *rho_slot.at(i), *pres.at(i)) = (0.0, r, p);
                }
                write_density(st, r, p / (r * r), rho0);
            });
    }

    /// Fills the positions (cell x and offsets), the masses and (with `cells`; else none
    /// are kept) the cells of `n` particles.
    fn positions(
        &mut self,
        grid: &CellGrid,
        n: usize,
        pos: impl Fn(usize) -> Vec3 + Sync,
        mass: impl Fn(usize) -> f64 + Sync,
        cells: bool,
    ) {
        assert!(
            n < i32::MAX as usize - L,
            "too many particles for 32-bit lane slots"
        );
        self.n = n;
        // The places now map to other slots.
        self.live.clear();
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
        // Any change of the positions ends what pack_boundary kept.
        self.whole = None;
        let (origin, side) = (grid.origin(), grid.cell_size());
        self.cx[..n]
            .par_iter_mut()
            .zip(self.ox[..n].par_iter_mut())
            .zip(self.oy[..n].par_iter_mut())
            .zip(self.oz[..n].par_iter_mut())
            .zip(self.m[..n].par_iter_mut())
            .enumerate()
            .for_each(|(s, ((((cx, ox), oy), oz), m))| {
                let off;
                (*cx, off, _) = place(grid, origin, side, &pos(s));
                (*ox, *oy, *oz) = (off[0], off[1], off[2]);
                *m = mass(s) as f32;
            });
        if cells {
            self.cell.resize(n, 0);
            self.cell
                .par_iter_mut()
                .enumerate()
                .for_each(|(s, c)| *c = grid.index(grid.coords(&pos(s))) as u32);
        } else if !self.cell.is_empty() {
            self.cell = Vec::new();
        }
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
    /// an [`L`]-lane load from any slot below the particle count in bounds.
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
    write_density(st, rho, p_over_rho2, rho0);
}

/// The density part of [`write_state`] (the velocity lanes left as they are).
#[inline(always)]
fn write_density(st: StateMut<'_>, rho: f64, p_over_rho2: f64, rho0: f64) {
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
pub(crate) struct CubicV {
    h: f32,
    inv_h: f32,
    /// σ/h².
    s: f32,
    support2: f32,
}

impl CubicV {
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
pub(crate) struct WendlandV {
    inv_h: f32,
    /// −5σ/h².
    s: f32,
    support2: f32,
}

impl WendlandV {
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
pub(crate) struct NoDiffV;

/// Molteni & Colagrossi's term, and Fourtakas' with `hydro` ≠ 0, in f32.
#[derive(Debug, Clone, Copy)]
pub(crate) struct DeltaV {
    coef: f32,
    eta2: f32,
    hydro: f32,
    rho0: f32,
}

impl DeltaV {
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
pub(crate) struct ClearyV {
    k: f32,
    eta2: f32,
}

impl ClearyV {
    pub fn of(v: &Cleary) -> Self {
        Self {
            k: v.k as f32,
            eta2: v.eta2 as f32,
        }
    }
}

/// Monaghan's artificial viscosity in f32 (approaching pairs).
#[derive(Debug, Clone, Copy)]
pub(crate) struct ArtificialV {
    ach: f32,
    eta2: f32,
}

impl ArtificialV {
    pub fn of(v: &Artificial) -> Self {
        Self {
            ach: v.ach as f32,
            eta2: v.eta2 as f32,
        }
    }
}

/// Laminar viscosity in f32.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LaminarV {
    four_nu: f32,
    eta2: f32,
}

impl LaminarV {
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

/// A kernel every copy of the passes takes.
#[cfg(target_arch = "x86_64")]
pub(crate) trait GradV: avx512::GradV + avx::GradV + portable::GradV {}
#[cfg(target_arch = "x86_64")]
impl<T: avx512::GradV + avx::GradV + portable::GradV> GradV for T {}
/// A density diffusion every copy of the passes takes.
#[cfg(target_arch = "x86_64")]
pub(crate) trait DiffV: avx512::DiffV + avx::DiffV + portable::DiffV {}
#[cfg(target_arch = "x86_64")]
impl<T: avx512::DiffV + avx::DiffV + portable::DiffV> DiffV for T {}
/// A viscosity every copy of the passes takes.
#[cfg(target_arch = "x86_64")]
pub(crate) trait ViscV: avx512::ViscV + avx::ViscV + portable::ViscV {}
#[cfg(target_arch = "x86_64")]
impl<T: avx512::ViscV + avx::ViscV + portable::ViscV> ViscV for T {}

#[cfg(not(target_arch = "x86_64"))]
pub(crate) use portable::{DiffV, GradV, ViscV};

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

/// Slabs of cell layers, the unit of work of the symmetric passes on one rank
/// ([`continuity_sym`], [`momentum_sym`]), in two colours (even and odd slabs).
///
/// Each fluid pair is taken once, by the first of the two in this order: by layer along
/// the slabs' axis, then by place (cell order). A fluid particle then adds into the fluid
/// particles within reach of its layer ahead of it, and into the boundary particles within
/// reach on both sides: a slab's writes stay within its own layers and `reach` layers on
/// either side. Every slab but the last is 2·reach layers thick at least, so two slabs of
/// one colour never write the same place, and each place's sum is taken in one order (the
/// first colour's slabs, then the second's, each slab's places in order) whatever the
/// thread count. [`Slabs::run`] keeps that order without a barrier between the colours.
///
/// The axis is y or z, whichever more layers of fluid span, and the slabs are cut where
/// they hold about 1/[`Slabs::TARGET`] of the fluid each (so the two colours' shares of
/// work are about even): both from the cell lists alone. (`f32_paper`'s fluid spans few
/// layers: 26 slabs of two layers. With a barrier between the colours, 13 slabs a colour
/// left a thread idle for up to a slab's time twice a pass.)
#[derive(Debug, Clone, Default)]
pub(crate) struct Slabs {
    axis: usize,
    /// Slab k is layers `bounds[k]..bounds[k + 1]` along the axis.
    bounds: Vec<u32>,
    dims: [usize; 3],
    /// The fluid particles in each layer along y and z (storage reused).
    layers: [Vec<usize>; 2],
    /// [`Slabs::run`]'s schedule (storage reused).
    ready: Ready,
}

/// [`Slabs::run`]'s schedule: the queue of slabs ready to run (slab + 1; 0: not yet
/// published) and, for each odd slab, how many of its even neighbours are still to run.
#[derive(Debug, Default)]
struct Ready {
    queue: Vec<AtomicU32>,
    pending: Vec<AtomicU8>,
}

impl Clone for Ready {
    /// Storage only: a clone starts empty ([`Slabs::plan`] sizes it).
    fn clone(&self) -> Self {
        Self::default()
    }
}

impl HeapBytes for Slabs {
    fn heap_bytes(&self) -> usize {
        self.bounds.heap_bytes()
            + self.layers.iter().map(|v| v.heap_bytes()).sum::<usize>()
            + self.ready.queue.capacity() * 4
            + self.ready.pending.capacity()
    }
}

impl Slabs {
    /// How many slabs the cuts aim at.
    pub const TARGET: usize = 64;

    /// Cuts the slabs for the fluid list of `grid`.
    pub fn plan(&mut self, grid: &CellGrid) {
        let dims = grid.dims();
        let [nx, ny, nz] = dims;
        let reach = grid.reach();
        let list = &grid.fluid;
        let [ly, lz] = &mut self.layers;
        for (v, n) in [(&mut *ly, ny), (&mut *lz, nz)] {
            v.clear();
            v.resize(n, 0);
        }
        for (z, lz) in lz.iter_mut().enumerate() {
            for (y, ly) in ly.iter_mut().enumerate() {
                let n = list.end(grid.index([nx - 1, y, z])) - list.start(grid.index([0, y, z]));
                *ly += n;
                *lz += n;
            }
        }
        let span = |v: &[usize]| {
            let first = v.iter().position(|&n| n > 0);
            let last = v.iter().rposition(|&n| n > 0);
            first.zip(last).map_or(0, |(a, b)| b + 1 - a)
        };
        self.axis = if span(ly) >= span(lz) { 1 } else { 2 };
        self.dims = dims;
        let counts = &self.layers[self.axis - 1];
        let target = (list.order.len() / Self::TARGET).max(1);
        self.bounds.clear();
        self.bounds.push(0);
        let (mut start, mut acc) = (0, 0);
        for (l, &n) in counts.iter().enumerate() {
            acc += n;
            if l + 1 - start >= 2 * reach && acc >= target && l + 1 < counts.len() {
                self.bounds.push(l as u32 + 1);
                (start, acc) = (l + 1, 0);
            }
        }
        self.bounds.push(counts.len() as u32);
        let n = self.count();
        let r = &mut self.ready;
        r.queue.truncate(n);
        r.queue.resize_with(n, AtomicU32::default);
        r.pending.truncate(n);
        r.pending.resize_with(n, AtomicU8::default);
    }

    /// Runs `f(k)` for every slab k on the current rayon pool, each odd slab only after
    /// both its even neighbours (`f` of two even slabs, or of two odd ones, never writes
    /// the same place; `f` of adjacent slabs may). So every place's sum is taken in the
    /// order of two colours run one after the other (even slabs, then odd), bitwise, with
    /// no barrier between the colours: an odd slab starts as soon as its neighbours are
    /// done. The workers claim places of a queue in order, the even slabs first; a worker
    /// whose place is not yet published waits for a slab that another worker is running,
    /// so the schedule never deadlocks.
    fn run(&self, f: impl Fn(usize) + Sync) {
        use std::sync::atomic::{AtomicUsize, Ordering::*};
        let n = self.count();
        let r = &self.ready;
        assert!(
            r.queue.len() == n && r.pending.len() == n,
            "slabs not planned"
        );
        let evens = n.div_ceil(2);
        for (i, q) in r.queue.iter().enumerate() {
            q.store(if i < evens { 2 * i as u32 + 1 } else { 0 }, Relaxed);
        }
        for (k, p) in r.pending.iter().enumerate() {
            p.store(
                if k % 2 == 1 {
                    1 + u8::from(k + 1 < n)
                } else {
                    0
                },
                Relaxed,
            );
        }
        let (head, tail) = (AtomicUsize::new(0), AtomicUsize::new(evens));
        let workers = rayon::current_num_threads().clamp(1, n.max(1));
        (0..workers).into_par_iter().for_each(|_| loop {
            let i = head.fetch_add(1, Relaxed);
            if i >= n {
                break;
            }
            let mut spins = 0u32;
            let k = loop {
                // Acquire: the even neighbours' writes happen before this slab runs.
                let v = r.queue[i].load(Acquire);
                if v != 0 {
                    break v as usize - 1;
                }
                spins += 1;
                if spins < 1 << 10 {
                    std::hint::spin_loop();
                } else {
                    std::thread::yield_now();
                }
            };
            f(k);
            if k % 2 == 0 {
                for o in [k.wrapping_sub(1), k + 1] {
                    if o < n && r.pending[o].fetch_sub(1, AcqRel) == 1 {
                        let at = tail.fetch_add(1, Relaxed);
                        r.queue[at].store(o as u32 + 1, Release);
                    }
                }
            }
        });
    }

    /// How many.
    pub fn count(&self) -> usize {
        self.bounds.len() - 1
    }

    /// The axis (1: y, 2: z).
    fn axis(&self) -> usize {
        self.axis
    }

    /// Calls `f(c, lo, hi)` for each cell c of slab `k` with places `lo..hi` of `list`
    /// (lo < hi), in place order: one range of cells per layer along z when the slabs are
    /// along y, one in all when along z.
    #[inline(always)]
    fn for_each_cell(
        &self,
        grid: &CellGrid,
        list: &CellList,
        k: usize,
        mut f: impl FnMut(usize, usize, usize),
    ) {
        let (lo, hi) = (self.bounds[k] as usize, self.bounds[k + 1] as usize);
        let mut cells = |c0: usize, c1: usize| {
            let mut a = list.start(c0);
            if a == list.end(c1 - 1) {
                return;
            }
            for c in c0..c1 {
                let b = list.end(c);
                if b > a {
                    f(c, a, b);
                }
                a = b;
            }
        };
        if self.axis == 2 {
            cells(grid.index([0, 0, lo]), grid.index([0, 0, hi]));
        } else {
            for z in 0..self.dims[2] {
                cells(grid.index([0, lo, z]), grid.index([0, hi, z]));
            }
        }
    }
}

/// What the symmetric passes add into by place for the second particle of each pair (f32):
/// in the continuity pass one fluid array and one boundary array (Dρ/Dt), in the momentum
/// pass three fluid arrays (the acceleration), one after the other in one buffer, each
/// padded by [`L`]. All zero between passes: the continuity pass's finish takes the fluid
/// array, and [`LaneSet::finish_solid`] (run before the momentum pass, whose arrays overlap
/// it) the boundary one.
#[derive(Debug, Clone, Default)]
pub(crate) struct Recv {
    buf: Vec<f32>,
    /// The fluid and the boundary places the buffer is cut for.
    n: (usize, usize),
    /// This evaluation's slabs.
    slabs: Slabs,
}

impl HeapBytes for Recv {
    fn heap_bytes(&self) -> usize {
        self.buf.heap_bytes() + self.slabs.heap_bytes()
    }
}

impl Recv {
    /// Cuts the slabs for the cell lists of `grid` (once per evaluation, before the
    /// passes); returns how many.
    pub fn plan(&mut self, grid: &CellGrid) -> usize {
        self.slabs.plan(grid);
        self.slabs.count()
    }

    /// The boundary places' Dρ/Dt as the continuity pass left them (zero outside a
    /// continuity pass with dynamic boundaries, and to be left zero).
    pub fn solid_mut(&mut self) -> &mut [f32] {
        let (nf, ns) = self.n;
        &mut self.buf[nf + L..nf + L + ns]
    }

    /// Sized for `nf` fluid and `ns` boundary places (zeroed where the size changes).
    fn fit(&mut self, nf: usize, ns: usize) {
        if self.n != (nf, ns) {
            self.n = (nf, ns);
            self.buf.clear();
            self.buf.resize((3 * (nf + L)).max(nf + ns + 2 * L), 0.0);
        }
    }

    /// The arrays of the momentum pass (`momentum`) or of the continuity pass: three fluid
    /// ones, or one fluid and one boundary one.
    fn arrays(
        buf: &mut [f32],
        (nf, ns): (usize, usize),
        momentum: bool,
    ) -> ([&mut [f32]; 3], &mut [f32]) {
        let (a, rest) = buf.split_at_mut(nf + L);
        if momentum {
            let (b, rest) = rest.split_at_mut(nf + L);
            ([a, b, &mut rest[..nf + L]], &mut [])
        } else {
            ([a, &mut [], &mut []], &mut rest[..ns + L])
        }
    }
}

/// The symmetric passes' output on one rank: Dρ/Dt and the acceleration straight into the
/// slots (`order[s]` for fluid place s, `solid_order[s]` for boundary place s), the powers
/// (times the mass) summed by slab ([`Slabs`]; the slabs' sums then added in slab order).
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
    /// (boundary power, viscous power) by slab.
    pub powers: Scatter<'a, [f64; 2]>,
    /// [`Recv`]'s arrays.
    recv: [Scatter<'a, f32>; 3],
    recv_solid: Scatter<'a, f32>,
    /// The slabs, as [`Recv::plan`] cut them.
    slabs: &'a Slabs,
}

impl<'a> Slots<'a> {
    /// Writes into `drho` and `acc` (by slot) and `powers` (one entry per slab), with
    /// `recv` for the second particles' halves, for the momentum pass (`momentum`) or the
    /// continuity pass.
    pub fn new(
        (order, solid_order): (&'a [u32], &'a [u32]),
        drho: &'a mut [f64],
        acc: &'a mut SlotAcc,
        mass: &'a [f64],
        powers: &'a mut [[f64; 2]],
        (recv, momentum): (&'a mut Recv, bool),
    ) -> Self {
        let (head, acc) = acc.tail_mut();
        recv.fit(order.len(), solid_order.len());
        let Recv { buf, n, slabs } = recv;
        let ([x, y, z], solid) = Recv::arrays(buf, *n, momentum);
        Self {
            order,
            solid_order,
            drho: Scatter::new(drho),
            acc: Scatter::new(acc),
            head,
            mass,
            powers: Scatter::new(powers),
            recv: [Scatter::new(x), Scatter::new(y), Scatter::new(z)],
            recv_solid: Scatter::new(solid),
            slabs,
        }
    }

    /// Fluid places `j..j + n` of [`Recv`]'s array `d`.
    ///
    /// # Safety
    /// No other thread reaches these places while the pointer is used.
    #[inline(always)]
    unsafe fn fluid_lanes(&self, d: usize, j: usize, n: usize) -> *mut f32 {
        // SAFETY: the caller's guarantee.
        unsafe { self.recv[d].lanes(j, n) }
    }

    /// Boundary places `j..j + n` of [`Recv`]'s array.
    ///
    /// # Safety
    /// As [`Slots::fluid_lanes`].
    #[inline(always)]
    unsafe fn solid_lanes(&self, j: usize, n: usize) -> *mut f32 {
        // SAFETY: the caller's guarantee.
        unsafe { self.recv_solid.lanes(j, n) }
    }

    /// Fluid place `s`'s own sum of Dρ/Dt (its half of its pairs).
    ///
    /// # Safety
    /// Called at most once per place and pass.
    #[inline(always)]
    unsafe fn own_drho(&self, s: usize, drho: f64) {
        // SAFETY: the order lists each slot once, and place s comes once (the contract).
        unsafe { *self.drho.at(self.order[s] as usize) = drho };
    }

    /// Fluid place `s`'s own sum of the acceleration; returns its mass.
    ///
    /// # Safety
    /// As [`Slots::own_drho`].
    #[inline(always)]
    unsafe fn own_acc(&self, s: usize, acc: Vec3) -> f64 {
        let i = self.order[s] as usize;
        // SAFETY: as above (fluid slots are never in the head).
        unsafe { *self.acc.at(i - self.head) = acc };
        self.mass[i]
    }

    /// Adds the second particles' halves of Dρ/Dt into the fluid slots, leaving [`Recv`]'s
    /// fluid array zero. The boundary particles' sums stay in [`Recv`] for
    /// [`LaneSet::finish_solid`].
    fn finish_continuity(&self) {
        // SAFETY: each place once, and the order lists each slot once.
        (0..self.order.len()).into_par_iter().for_each(|s| unsafe {
            let v = std::mem::take(self.recv[0].at(s));
            *self.drho.at(self.order[s] as usize) += f64::from(v);
        });
    }

    /// Adds the second particles' halves of the acceleration into the fluid slots, leaving
    /// [`Recv`] zero.
    fn finish_momentum(&self) {
        // SAFETY: each place once, and the order lists each slot once.
        (0..self.order.len()).into_par_iter().for_each(|s| unsafe {
            let [x, y, z] = [0, 1, 2].map(|d| f64::from(std::mem::take(self.recv[d].at(s))));
            *self.acc.at(self.order[s] as usize - self.head) += Vec3::new(x, y, z);
        });
    }
}

/// [`continuity`] on one rank, each pair once ([`Slabs`]): the fluid rates into `out`'s
/// slots, the boundary particles' (with `SPH_SOLID`) left in [`Recv`] by place for
/// [`LaneSet::finish_solid`], which must run before the momentum pass.
/// Returns the numbers of (fluid, neighbour) and of (boundary, fluid) pairs.
pub(crate) fn continuity_sym<K: GradV, D: DiffV, const SPH_SOLID: bool>(
    inp: &LaneIn<'_, K>,
    diff: D,
    out: &Slots<'_>,
) -> (u64, u64) {
    inp.fluid.check();
    inp.solid.check();
    out.check(inp);
    let pairs = 'pass: {
        #[cfg(target_arch = "x86_64")]
        if crate::forces::x86_v4() {
            // SAFETY: the CPU has AVX-512, AVX2 and FMA (checked by x86_v4).
            break 'pass unsafe { avx512::continuity_sym::<K, D, SPH_SOLID>(inp, diff, out) };
        }
        #[cfg(target_arch = "x86_64")]
        if crate::forces::x86_v3() {
            // SAFETY: the CPU has AVX2 and FMA (checked by x86_v3).
            break 'pass unsafe { avx::continuity_sym::<K, D, SPH_SOLID>(inp, diff, out) };
        }
        portable::continuity_sym::<K, D, SPH_SOLID>(inp, diff, out)
    };
    out.finish_continuity();
    pairs
}

/// [`momentum`] on one rank, each fluid pair once ([`Slabs`]): the accelerations into
/// `out`'s slots.
pub(crate) fn momentum_sym<K: GradV, V: ViscV, const SPH_SOLID: bool, const REPULSE: bool>(
    inp: &LaneIn<'_, K>,
    model: &PairModel,
    visc: V,
    out: &Slots<'_>,
) {
    inp.fluid.check();
    inp.solid.check();
    out.check(inp);
    'pass: {
        #[cfg(target_arch = "x86_64")]
        if crate::forces::x86_v4() {
            // SAFETY: the CPU has AVX-512, AVX2 and FMA (checked by x86_v4).
            unsafe { avx512::momentum_sym::<K, V, SPH_SOLID, REPULSE>(inp, model, visc, out) };
            break 'pass;
        }
        #[cfg(target_arch = "x86_64")]
        if crate::forces::x86_v3() {
            // SAFETY: the CPU has AVX2 and FMA (checked by x86_v3).
            unsafe { avx::momentum_sym::<K, V, SPH_SOLID, REPULSE>(inp, model, visc, out) };
            break 'pass;
        }
        portable::momentum_sym::<K, V, SPH_SOLID, REPULSE>(inp, model, visc, out)
    }
    out.finish_momentum();
}

impl Slots<'_> {
    /// Panics unless the lanes hold the orders' places and the powers one entry per slab.
    fn check<K>(&self, inp: &LaneIn<'_, K>) {
        assert_eq!(inp.fluid.n, self.order.len(), "fluid lanes out of step");
        assert_eq!(
            inp.solid.n,
            self.solid_order.len(),
            "boundary lanes out of step"
        );
        assert_eq!(self.powers.len(), self.slabs.count(), "powers by slab");
        assert_eq!(self.slabs.dims, inp.grid.dims(), "slabs of another grid");
    }
}

/// The continuity pass on lanes (see [`crate::forces::continuity`]; no
/// [`crate::forces::Aux`] sums, no lists). Returns the numbers of (fluid, neighbour) pairs
/// and of (boundary, fluid) pairs.
pub(crate) fn continuity<K: GradV, D: DiffV, O: Sink, S: SolidSink, const SPH_SOLID: bool>(
    inp: &LaneIn<'_, K>,
    diff: D,
    out_fluid: &O,
    out_solid: &S,
) -> (u64, u64) {
    inp.fluid.check();
    inp.solid.check();
    #[cfg(target_arch = "x86_64")]
    if crate::forces::x86_v4() {
        // SAFETY: the CPU has AVX-512, AVX2 and FMA (checked by x86_v4).
        return unsafe {
            avx512::continuity::<K, D, O, S, SPH_SOLID>(inp, diff, out_fluid, out_solid)
        };
    }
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
pub(crate) fn momentum<K: GradV, V: ViscV, O: Sink, const SPH_SOLID: bool, const REPULSE: bool>(
    inp: &LaneIn<'_, K>,
    model: &PairModel,
    visc: V,
    out: &O,
) {
    inp.fluid.check();
    inp.solid.check();
    #[cfg(target_arch = "x86_64")]
    if crate::forces::x86_v4() {
        // SAFETY: the CPU has AVX-512, AVX2 and FMA (checked by x86_v4).
        return unsafe { avx512::momentum::<K, V, O, SPH_SOLID, REPULSE>(inp, model, visc, out) };
    }
    #[cfg(target_arch = "x86_64")]
    if crate::forces::x86_v3() {
        // SAFETY: the CPU has AVX2 and FMA (checked by x86_v3).
        return unsafe { avx::momentum::<K, V, O, SPH_SOLID, REPULSE>(inp, model, visc, out) };
    }
    portable::momentum::<K, V, O, SPH_SOLID, REPULSE>(inp, model, visc, out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::tests::scattered_in as spread;

    /// [`Slabs::run`] runs every slab once, and an odd slab only after both its even
    /// neighbours have finished (so adjacent slabs, which may write the same places, never
    /// overlap and always run even first), on any number of threads. The even slabs take
    /// unequal times, so a schedule that waited for one neighbour only would show.
    #[test]
    fn slabs_run_each_once_odd_ones_after_their_even_neighbours() {
        use std::sync::atomic::{AtomicUsize, Ordering::SeqCst};
        let max = Vec3::new(3.0, 2.0, 4.0);
        let pts = spread(5000, Vec3::new(3.0, 2.0, 0.7));
        let mut g = CellGrid::with_reach(Vec3::zeros(), max, 0.1, 1);
        g.build(&pts, |_| true);
        let mut slabs = Slabs::default();
        slabs.plan(&g);
        let n = slabs.count();
        assert!(n >= 8, "too few slabs to test: {n}");
        for threads in [1, 2, 3, 4] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let clock = AtomicUsize::new(0);
            let events = || (0..n).map(|_| AtomicUsize::new(0)).collect::<Vec<_>>();
            let (runs, start, end) = (events(), events(), events());
            pool.install(|| {
                slabs.run(|k| {
                    runs[k].fetch_add(1, SeqCst);
                    start[k].store(clock.fetch_add(1, SeqCst), SeqCst);
                    // Even slabs 0, 4, 8, ... take longest, so their odd neighbours' other
                    // neighbour is done first.
                    let ms = if k % 4 == 0 { 20 } else { 2 };
                    std::thread::sleep(std::time::Duration::from_millis(ms));
                    end[k].store(clock.fetch_add(1, SeqCst), SeqCst);
                })
            });
            for k in 0..n {
                assert_eq!(runs[k].load(SeqCst), 1, "slab {k} on {threads} threads");
                if k % 2 == 1 {
                    for e in [k - 1, k + 1].into_iter().filter(|&e| e < n) {
                        assert!(
                            end[e].load(SeqCst) < start[k].load(SeqCst),
                            "odd slab {k} started before slab {e} ended ({threads} threads)"
                        );
                    }
                }
            }
        }
    }

    /// What makes the symmetric passes race-free and complete: the slabs cover the axis'
    /// layers in order, every slab but the last is 2·reach layers thick at least (so two
    /// slabs of one colour are that far apart), and the slabs' cells list each fluid place
    /// once, in place order. The axis is the one the fluid spans more layers of.
    #[test]
    fn slabs_cover_the_fluid_once_and_keep_one_colour_apart() {
        let max = Vec3::new(3.0, 2.0, 4.0);
        for (fluid_size, axis) in [(Vec3::new(3.0, 2.0, 0.7), 1), (Vec3::new(3.0, 0.4, 4.0), 2)] {
            let mut pts = spread(5000, fluid_size);
            pts.extend(spread(3000, max));
            for reach in [1, 2, 3] {
                let mut g = CellGrid::with_reach(Vec3::zeros(), max, 0.3, reach);
                g.build(&pts, |i| i < 5000);
                let mut slabs = Slabs::default();
                slabs.plan(&g);
                assert_eq!(slabs.axis(), axis, "reach {reach}");
                let b = &slabs.bounds;
                assert_eq!(b[0], 0);
                assert_eq!(*b.last().unwrap() as usize, g.dims()[axis]);
                assert!(slabs.count() > 2, "too few slabs to test: {b:?}");
                for k in 0..slabs.count() {
                    let thick = (b[k + 1] - b[k]) as usize;
                    assert!(thick >= 1);
                    if k + 1 < slabs.count() {
                        assert!(thick >= 2 * reach, "slab {k} of {b:?} at reach {reach}");
                    }
                }
                let mut seen = vec![0u32; g.fluid.order.len()];
                for k in 0..slabs.count() {
                    let mut last = None;
                    slabs.for_each_cell(&g, &g.fluid, k, |c, lo, hi| {
                        assert!(lo < hi && last.is_none_or(|l| l <= lo));
                        assert_eq!((g.fluid.start(c), g.fluid.end(c)), (lo, hi));
                        for s in lo..hi {
                            let layer = g.coords(&pts[g.fluid.order[s] as usize])[axis];
                            assert!((b[k] as usize..b[k + 1] as usize).contains(&layer));
                            seen[s] += 1;
                        }
                        last = Some(hi);
                    });
                }
                assert!(seen.iter().all(|&n| n == 1), "a place missed or seen twice");
            }
        }
    }
}
