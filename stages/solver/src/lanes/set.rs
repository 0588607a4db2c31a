//! One kind's packed particles in f32 lanes ([`LaneSet`]): packing, finishing, the state lanes.

use super::*;

/// One kind's packed particles in f32 lanes (structure of arrays, padded by [`L`]).
#[derive(Debug, Clone, Default)]
pub(crate) struct LaneSet {
    pub(super) n: usize,
    /// The cell's linear index (not padded).
    pub(super) cell: Vec<u32>,
    /// The cell's x coordinate.
    pub(super) cx: Vec<f32>,
    /// Offset from the cell's corner \[m\].
    pub(super) ox: Vec<f32>,
    pub(super) oy: Vec<f32>,
    pub(super) oz: Vec<f32>,
    pub(super) vx: Vec<f32>,
    pub(super) vy: Vec<f32>,
    pub(super) vz: Vec<f32>,
    /// ρ − ρ0.
    pub(super) dr: Vec<f32>,
    /// P/ρ².
    pub(super) pr: Vec<f32>,
    pub(super) m: Vec<f32>,
    /// 1/ρ.
    pub(super) inv_rho: Vec<f32>,
    /// The boundary list's sort count ([`CellGrid::solid_sorts`]) when these lanes were last
    /// packed whole by [`LaneSet::pack_boundary`], and the lane slots of the moving (piston)
    /// particles then.
    pub(super) whole: Option<(u64, Vec<u32>)>,
    /// By place, whether the slot's Dρ/Dt may be non-zero ([`LaneSet::finish_solid`] wrote
    /// a non-zero one last time); empty after a whole pack (every place then counts as
    /// live), since the places then map to other slots.
    pub(super) live: Vec<bool>,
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

    /// The extrapolated wall's densities (`rho` by place, [`crate::effects::adami`]) into the lanes and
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
    pub(super) fn positions(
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
    pub(super) fn resize_state(&mut self) {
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
    pub(super) fn state_mut(&mut self) -> impl IndexedParallelIterator<Item = StateMut<'_>> {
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
    pub(super) fn cell_of(&self, s: usize) -> usize {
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
    pub(super) fn check(&self) {
        let n = self.n + L;
        for v in self.lanes() {
            assert_eq!(v.len(), n, "lane arrays out of step with the packed set");
        }
    }

    /// The f32 arrays (padded by [`L`]).
    pub(super) fn lanes(&self) -> [&Vec<f32>; 11] {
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
pub(super) fn place(
    grid: &CellGrid,
    origin: Vec3,
    side: [f64; 3],
    p: &Vec3,
) -> (f32, [f32; 3], u32) {
    let c = grid.coords(p);
    let off = |k: usize| (p[k] - origin[k] - c[k] as f64 * side[k]) as f32;
    (c[0] as f32, [off(0), off(1), off(2)], grid.index(c) as u32)
}

/// One particle's state lanes, borrowed.
pub(super) struct StateMut<'a> {
    pub(super) vx: &'a mut f32,
    pub(super) vy: &'a mut f32,
    pub(super) vz: &'a mut f32,
    pub(super) dr: &'a mut f32,
    pub(super) pr: &'a mut f32,
    pub(super) inv_rho: &'a mut f32,
}

/// Writes a particle's velocity, ρ − ρ0, P/ρ² and 1/ρ in f32.
#[inline(always)]
pub(super) fn write_state(st: StateMut<'_>, vel: &Vec3, rho: f64, p_over_rho2: f64, rho0: f64) {
    (*st.vx, *st.vy, *st.vz) = (vel.x as f32, vel.y as f32, vel.z as f32);
    write_density(st, rho, p_over_rho2, rho0);
}

/// The density part of [`write_state`] (the velocity lanes left as they are).
#[inline(always)]
pub(super) fn write_density(st: StateMut<'_>, rho: f64, p_over_rho2: f64, rho0: f64) {
    *st.dr = (rho - rho0) as f32;
    *st.pr = p_over_rho2 as f32;
    *st.inv_rho = (1.0 / rho) as f32;
}
