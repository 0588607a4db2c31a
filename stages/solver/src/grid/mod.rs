//! Cell-linked lists with dense cells, built by counting sort each step.
//!
//! Cells are cubes of side ≥ radius/reach, numbered x-fastest, so the 2·reach + 1 cells of a
//! row (x−reach ..= x+reach) are one contiguous range of a sorted order: a particle's
//! candidates are (2·reach + 1)² ranges, not (2·reach + 1)³ cells. With reach 2 (cells of half
//! the support) the candidates fill (5/6)³ ≈ 58% of the volume that reach 1 scans, for 25
//! ranges instead of 9. Fluid and boundary particles are sorted into separate lists, so a
//! boundary particle scans only fluid candidates and a fluid particle scans each kind once.

use crate::memory::HeapBytes;
use runup_state::Vec3;

/// One kind's particles sorted by cell (stable: within a cell by slot, so the order is
/// deterministic whatever the thread count).
///
/// The cells' ranges of `order` are kept in 2 bytes a cell: cells are grouped in segments of
/// 2^`shift` consecutive cells, each segment's first place is kept as a u32, and each cell's
/// end as a u16 offset from it. Segments are 64 cells unless one holds more than 65,535
/// particles; then they shrink until none does.
#[derive(Debug, Clone, Default)]
pub struct CellList {
    /// Cell c ends at place `base[c >> shift] + end[c]` of `order`.
    end: Vec<u16>,
    /// Each segment's first place, and the count after the last.
    base: Vec<u32>,
    /// log2 of the cells per segment.
    shift: u32,
    /// Particle slots in cell order.
    pub order: Vec<u32>,
    /// Bit c clear: no particle of the list within the grid's reach of cell c (in cells,
    /// along each axis; set: there may be one), so a window can be known empty without
    /// reading the ends.
    near: Vec<u64>,
    /// The occupied cells' bits, then the dilation's other buffer (storage reused).
    scratch: Vec<u64>,
}

/// Bits p..p + 64 of the bitset `v` as one word (zero outside it).
#[inline(always)]
fn bits_at(v: &[u64], p: i64) -> u64 {
    let word = |i: i64| {
        if i >= 0 && (i as usize) < v.len() {
            v[i as usize]
        } else {
            0
        }
    };
    let (q, r) = (p.div_euclid(64), p.rem_euclid(64) as u32);
    if r == 0 {
        word(q)
    } else {
        (word(q) >> r) | (word(q + 1) << (64 - r))
    }
}

/// log2 of the cells per segment of a [`CellList`] (when no segment overflows).
const SEGMENT_SHIFT: u32 = 6;

impl HeapBytes for CellList {
    fn heap_bytes(&self) -> usize {
        self.end.heap_bytes()
            + self.base.heap_bytes()
            + self.order.heap_bytes()
            + self.near.heap_bytes()
            + self.scratch.heap_bytes()
    }
}

impl HeapBytes for CellGrid {
    fn heap_bytes(&self) -> usize {
        self.fluid.heap_bytes()
            + self.solid.heap_bytes()
            + self.cell_of.heap_bytes()
            + self.is_fluid.heap_bytes()
    }
}

impl CellList {
    /// The place in `order` after cell c's last particle.
    #[inline(always)]
    pub fn end(&self, c: usize) -> usize {
        let e = self.end[c];
        // SAFETY: `base` has ⌈end.len() / 2^shift⌉ + 1 entries (`build`), and c < end.len().
        let b = unsafe { *self.base.get_unchecked(c >> self.shift) };
        b as usize + e as usize
    }

    /// The place in `order` of cell c's first particle.
    #[inline(always)]
    pub fn start(&self, c: usize) -> usize {
        if c == 0 {
            0
        } else {
            self.end(c - 1)
        }
    }

    /// Sorts the slots whose `member` entry is `want` by `cell_of` (a stable counting sort).
    ///
    /// The counts go to `end[c]` (and each segment's to `base`); an exclusive prefix sum
    /// within each segment leaves `end[c]` at cell c's first place, the cursor the scatter
    /// moves on to the cell's end. Only the slots between the first and the last member are
    /// visited (the fluid is the slots' tail on one rank, the boundary their head).
    fn build(
        &mut self,
        cell_of: &[u32],
        (dims, reach): ([usize; 3], usize),
        member: &[bool],
        want: bool,
    ) {
        let ncell = dims[0] * dims[1] * dims[2];
        use rayon::prelude::*;
        // Serial: rayon's position_first is far slower here than a plain scan.
        let lo = member
            .iter()
            .position(|&m| m == want)
            .unwrap_or(member.len());
        let hi = member
            .iter()
            .rposition(|&m| m == want)
            .map_or(lo, |i| i + 1);
        let members = || (lo..hi).filter(|&slot| member[slot] == want);
        self.end.resize(ncell, 0);
        self.scratch.clear();
        self.scratch.resize(ncell.div_ceil(64), 0);
        let mut shift = SEGMENT_SHIFT;
        loop {
            self.shift = shift;
            self.end.par_iter_mut().for_each(|e| *e = 0);
            self.base.clear();
            self.base.resize(ncell.div_ceil(1 << shift) + 1, 0);
            for slot in members() {
                let c = cell_of[slot] as usize;
                // Wraps only where the segment's count (checked below) overflows too.
                self.end[c] = self.end[c].wrapping_add(1);
                self.base[(c >> shift) + 1] += 1;
                self.scratch[c >> 6] |= 1 << (c & 63);
            }
            if self.base.iter().all(|&n| n <= u32::from(u16::MAX)) {
                break;
            }
            assert!(
                shift > 0,
                "one cell holds more than {} particles: the particles collapsed",
                u16::MAX
            );
            shift -= 1;
        }
        let mut total = 0;
        for b in &mut self.base {
            total += *b;
            *b = total;
        }
        self.end.par_chunks_mut(1 << shift).for_each(|segment| {
            let mut place = 0u16;
            for e in segment {
                (*e, place) = (place, place + *e);
            }
        });
        self.order.resize(total as usize, 0);
        for slot in members() {
            let c = cell_of[slot] as usize;
            let k = &mut self.end[c];
            self.order[self.base[c >> shift] as usize + *k as usize] = slot as u32;
            *k += 1;
        }
        self.dilate(dims, reach);
    }

    /// `near` from the occupied cells' bits (in `scratch`): their dilation by `reach` cells
    /// along x, then y, then z, as shifts of the linear bit index by multiples of 1,
    /// nx and nx·ny. A shift also carries bits across a row's or a plane's end: cells
    /// marked near that are not (a window then read and found empty), never the reverse.
    fn dilate(&mut self, dims: [usize; 3], reach: usize) {
        use rayon::prelude::*;
        let (mut a, mut b) = (
            std::mem::take(&mut self.scratch),
            std::mem::take(&mut self.near),
        );
        for step in [1, dims[0], dims[0] * dims[1]] {
            b.resize(a.len(), 0);
            b.par_iter_mut().enumerate().for_each(|(w, out)| {
                let mut bits = a[w];
                for k in 1..=reach as i64 {
                    let s = k * step as i64;
                    bits |= bits_at(&a, 64 * w as i64 + s) | bits_at(&a, 64 * w as i64 - s);
                }
                *out = bits;
            });
            std::mem::swap(&mut a, &mut b);
        }
        self.near = a;
        self.scratch = b;
    }

    /// Whether a particle of the list may lie within the grid's reach of cell `c` (false:
    /// certainly none; the windows of [`CellGrid::for_each_range`] are empty there).
    #[inline(always)]
    pub fn near(&self, c: usize) -> bool {
        (self.near[c >> 6] >> (c & 63)) & 1 != 0
    }

    /// Whether this list is what [`CellList::build`] would sort now from `cell_of` for the
    /// slots whose `fluid` entry is false: the same slots, each within its cell's range, in
    /// slot order within a cell.
    fn sorts_boundary(&self, cell_of: &[u32], fluid: &[bool]) -> bool {
        use rayon::prelude::*;
        let n = self.order.len();
        n == fluid.par_iter().filter(|&&f| !f).count()
            && (0..n).into_par_iter().all(|k| {
                let slot = self.order[k] as usize;
                if slot >= fluid.len() || fluid[slot] {
                    return false;
                }
                let c = cell_of[slot] as usize;
                let first = self.start(c);
                (first..self.end(c)).contains(&k)
                    && (k == first || (self.order[k - 1] as usize) < slot)
            })
    }
}

/// The most cells a window scans along each axis (reach ≤ 3).
const MAX_ROWS: usize = 49;

/// The non-empty ranges of one list that a particle of one cell scans
/// ([`CellGrid::window_into`]), cached: consecutive particles in cell order share it.
#[derive(Debug, Clone, Copy)]
pub struct Window {
    cell: usize,
    n: usize,
    ranges: [(u32, u32); MAX_ROWS],
}

impl Default for Window {
    fn default() -> Self {
        Self {
            cell: usize::MAX,
            n: 0,
            ranges: [(0, 0); MAX_ROWS],
        }
    }
}

impl Window {
    /// The ranges, in scan order.
    #[inline(always)]
    pub fn ranges(&self) -> &[(u32, u32)] {
        &self.ranges[..self.n]
    }

    /// Whether the window holds no particle.
    #[inline(always)]
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }
}

/// Dense cell grid over a fixed box with a fluid list and a boundary list.
#[derive(Debug, Clone, Default)]
pub struct CellGrid {
    origin: Vec3,
    inv_cell: [f64; 3],
    dims: [usize; 3],
    reach: usize,
    /// Fluid particles by cell.
    pub fluid: CellList,
    /// Boundary (fixed and piston) particles by cell.
    pub solid: CellList,
    cell_of: Vec<u32>,
    is_fluid: Vec<bool>,
    solid_built: bool,
    solid_sorts: u64,
}

impl CellGrid {
    /// A grid covering [min, max] with cells of side at least `cell` (neighbours within `cell`
    /// are in the 27 cells around a particle's).
    pub fn new(min: Vec3, max: Vec3, cell: f64) -> Self {
        Self::with_reach(min, max, cell, 1)
    }

    /// A grid covering [min, max] for neighbours within `radius`, with cells of side at least
    /// `radius / reach`, so the neighbours are within `reach` cells along each axis (`reach`
    /// is taken in 1..=3).
    pub fn with_reach(min: Vec3, max: Vec3, radius: f64, reach: usize) -> Self {
        let reach = reach.clamp(1, 3);
        let cell = radius / reach as f64;
        let dims = [0, 1, 2].map(|c| (((max[c] - min[c]) / cell).floor() as usize).max(1));
        dims[0]
            .checked_mul(dims[1])
            .and_then(|n| n.checked_mul(dims[2]))
            .filter(|&n| n < u32::MAX as usize)
            .expect("cell grid too large: the domain is too big for the smoothing length");
        // Stretch the cells so the grid spans the box exactly (each side stays ≥ `cell`).
        let inv_cell = [0, 1, 2].map(|c| 1.0 / ((max[c] - min[c]) / dims[c] as f64).max(cell));
        Self {
            origin: min,
            inv_cell,
            dims,
            reach,
            ..Self::default()
        }
    }

    /// Cells along each axis.
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// Cells along each axis within which neighbours lie.
    pub fn reach(&self) -> usize {
        self.reach
    }

    #[cfg(test)]
    fn ncell(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    /// Integer cell coordinates of a position (clamped into the grid).
    #[inline]
    pub fn coords(&self, p: &Vec3) -> [usize; 3] {
        // Clamped into [0, dims − 1] first (a NaN to 0), so truncating is flooring and the
        // value fits: one conversion instruction, not the saturating `as` (19 instructions
        // a coordinate, 2.6% of a `f32_paper` step), no libm call, no closure.
        let c = |c: usize| {
            let f = ((p[c] - self.origin[c]) * self.inv_cell[c])
                .max(0.0)
                .min((self.dims[c] - 1) as f64);
            // SAFETY: f is finite and in [0, dims − 1] (dims < 2³² cells in all).
            unsafe { f.to_int_unchecked::<u32>() as usize }
        };
        [c(0), c(1), c(2)]
    }

    /// Linear index of cell coordinates.
    #[inline]
    pub fn index(&self, i: [usize; 3]) -> usize {
        i[0] + self.dims[0] * (i[1] + self.dims[1] * i[2])
    }

    /// Cell coordinates of a linear cell index (the inverse of [`CellGrid::index`]).
    #[inline]
    pub fn coords_of(&self, index: usize) -> [usize; 3] {
        let (x, yz) = (index % self.dims[0], index / self.dims[0]);
        [x, yz % self.dims[1], yz / self.dims[1]]
    }

    /// Sorts the particle slots by cell into the fluid and boundary lists (O(N + cells)).
    ///
    /// The boundary list is sorted again only when it would change: when it no longer lists
    /// exactly the boundary slots, each in its new cell's range (checked against the new
    /// cells, so no copy of the last build's is kept). Fixed walls never move,
    /// so between changes of the slots (particles removed, ranks' migrations) only a moving
    /// boundary particle crossing into another cell re-sorts them.
    pub fn build(&mut self, pos: &[Vec3], is_fluid: impl Fn(usize) -> bool + Sync) {
        self.build_fixed(pos, is_fluid, |_| false);
    }

    /// As [`CellGrid::build`], where the caller knows that the slots for which `fixed` holds
    /// are boundary particles that have not moved, in the same slots, since the last build
    /// whenever the slot count is unchanged (fixed walls on one rank, where only removals
    /// change the slots and they shorten them). Their cells are then kept rather than
    /// computed again, and the boundary list is kept unless a boundary particle that is not
    /// fixed changed cell: O(fluid + moving) work instead of O(all slots) for the boundary.
    /// The lists are the same as [`CellGrid::build`]'s.
    pub fn build_fixed(
        &mut self,
        pos: &[Vec3],
        is_fluid: impl Fn(usize) -> bool + Sync,
        fixed: impl Fn(usize) -> bool + Sync,
    ) {
        use rayon::prelude::*;
        use std::sync::atomic::{AtomicBool, Ordering::Relaxed};
        let keep = self.solid_built && self.cell_of.len() == pos.len();
        let mut cell_of = std::mem::take(&mut self.cell_of);
        let mut fluid = std::mem::take(&mut self.is_fluid);
        cell_of.resize(pos.len(), 0);
        fluid.resize(pos.len(), false);
        // Whether a boundary particle whose cell was computed again changed cell.
        let moved = AtomicBool::new(false);
        cell_of
            .par_iter_mut()
            .zip(fluid.par_iter_mut())
            .zip(pos.par_iter())
            .enumerate()
            .for_each(|(i, ((c, f), p))| {
                *f = is_fluid(i);
                if keep && !*f && fixed(i) {
                    return;
                }
                let new = self.index(self.coords(p)) as u32;
                if keep && !*f && new != *c {
                    moved.store(true, Relaxed);
                }
                *c = new;
            });
        let n = (self.dims, self.reach);
        self.fluid.build(&cell_of, n, &fluid, true);
        let kept = if keep {
            // The same slots, the fixed ones in their cells: the list holds unless a moving
            // one changed cell or the boundary count changed.
            !moved.into_inner()
                && self.solid.order.len() == fluid.par_iter().filter(|&&f| !f).count()
        } else {
            self.solid_built && self.solid.sorts_boundary(&cell_of, &fluid)
        };
        if !kept {
            self.solid.build(&cell_of, n, &fluid, false);
            self.solid_built = true;
            self.solid_sorts += 1;
        }
        self.cell_of = cell_of;
        self.is_fluid = fluid;
    }

    /// The linear cell index of particle slot `slot` at the last build.
    #[inline(always)]
    pub fn cell_of_slot(&self, slot: usize) -> usize {
        self.cell_of[slot] as usize
    }

    /// How many times [`CellGrid::build`] sorted the boundary list.
    pub fn solid_sorts(&self) -> u64 {
        self.solid_sorts
    }

    /// Calls `f(lo, hi)` for the (2·reach + 1)² contiguous ranges of `list.order` around cell
    /// `i` (rows along x), in a fixed order.
    #[inline(always)]
    pub fn for_each_range(&self, list: &CellList, i: [usize; 3], mut f: impl FnMut(usize, usize)) {
        self.for_each_row(list, i, |lo, hi, _, _| f(lo, hi));
    }

    /// As [`CellGrid::for_each_range`], also passing each row's cell y and z coordinates:
    /// `f(lo, hi, y, z)`.
    #[inline(always)]
    pub fn for_each_row(
        &self,
        list: &CellList,
        i: [usize; 3],
        mut f: impl FnMut(usize, usize, usize, usize),
    ) {
        let r = self.reach;
        let x0 = i[0].saturating_sub(r);
        let x1 = (i[0] + r).min(self.dims[0] - 1);
        for z in i[2].saturating_sub(r)..=(i[2] + r).min(self.dims[2] - 1) {
            for y in i[1].saturating_sub(r)..=(i[1] + r).min(self.dims[1] - 1) {
                let a = list.start(self.index([x0, y, z]));
                let b = list.end(self.index([x1, y, z]));
                if b > a {
                    f(a, b, y, z);
                }
            }
        }
    }

    /// The grid's lower corner.
    pub fn origin(&self) -> Vec3 {
        self.origin
    }

    /// The side of a cell along each axis (at least the requested cell size; stretched so
    /// the grid spans its box exactly).
    pub fn cell_size(&self) -> [f64; 3] {
        self.inv_cell.map(|c| 1.0 / c)
    }

    /// Fills `w` with the ranges of `list` around cell coordinates `i` (as
    /// [`CellGrid::for_each_range`] visits them), unless `w` already holds that cell's.
    /// Particles in cell order share their cell's window, so most calls return at once.
    #[inline(always)]
    pub fn window_into(&self, list: &CellList, i: [usize; 3], w: &mut Window) {
        let cell = self.index(i);
        if w.cell == cell {
            return;
        }
        w.cell = cell;
        w.n = 0;
        if !list.near(cell) {
            return;
        }
        let mut n = 0;
        self.for_each_range(list, i, |lo, hi| {
            w.ranges[n] = (lo as u32, hi as u32);
            n += 1;
        });
        w.n = n;
    }

    /// Whether any fluid particle lies in the cells scanned around cell `i`.
    #[inline]
    pub fn fluid_near(&self, i: [usize; 3]) -> bool {
        let mut any = false;
        self.for_each_range(&self.fluid, i, |_, _| any = true);
        any
    }
}

#[cfg(test)]
pub(crate) mod tests;
