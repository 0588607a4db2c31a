//! The scheduler of the symmetric passes: [`Slabs`] in two colours, each place's sum taken in one order whatever the thread count.

use super::*;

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
    pub(super) axis: usize,
    /// Slab k is layers `bounds[k]..bounds[k + 1]` along the axis.
    pub(super) bounds: Vec<u32>,
    pub(super) dims: [usize; 3],
    /// The fluid particles in each layer along y and z (storage reused).
    pub(super) layers: [Vec<usize>; 2],
    /// [`Slabs::run`]'s schedule (storage reused).
    pub(super) ready: Ready,
}

/// [`Slabs::run`]'s schedule: the queue of slabs ready to run (slab + 1; 0: not yet
/// published) and, for each odd slab, how many of its even neighbours are still to run.
#[derive(Debug, Default)]
pub(super) struct Ready {
    pub(super) queue: Vec<AtomicU32>,
    pub(super) pending: Vec<AtomicU8>,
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
    pub(super) fn run(&self, f: impl Fn(usize) + Sync) {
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
    pub(super) fn axis(&self) -> usize {
        self.axis
    }

    /// Calls `f(c, lo, hi)` for each cell c of slab `k` with places `lo..hi` of `list`
    /// (lo < hi), in place order: one range of cells per layer along z when the slabs are
    /// along y, one in all when along z.
    #[inline(always)]
    pub(super) fn for_each_cell(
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
