//! Where the lane passes put their rates: [`Sink`]s, [`Recv`] (the second halves of pairs by place) and [`Slots`] (one rank, straight into the slots).

use super::*;

/// Where the lane passes put a fluid particle's rates (by its place in the packed order).
pub(crate) trait Sink: Sync {
    /// Dρ/Dt of place `s`, its neighbour count and its density diffusion's power per unit
    /// mass ([`Rates::diff_power`]).
    ///
    /// # Safety
    /// Called at most once per place and pass.
    unsafe fn continuity(&self, s: usize, drho: f64, neighbours: u32, diff_power: f64);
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
    unsafe fn continuity(&self, s: usize, drho: f64, neighbours: u32, diff_power: f64) {
        // SAFETY: place s once (the contract).
        let o = unsafe { self.at(s) };
        o.drho = drho;
        o.neighbours = neighbours;
        o.diff_power = diff_power;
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

/// What the symmetric passes add into by place for the second particle of each pair (f32):
/// in the continuity pass one fluid array and one boundary array (Dρ/Dt), in the momentum
/// pass three fluid arrays (the acceleration), one after the other in one buffer, each
/// padded by [`L`]. All zero between passes: the continuity pass's finish takes the fluid
/// array, and [`LaneSet::finish_solid`] (run before the momentum pass, whose arrays overlap
/// it) the boundary one.
#[derive(Debug, Clone, Default)]
pub(crate) struct Recv {
    pub(super) buf: Vec<f32>,
    /// The fluid and the boundary places the buffer is cut for.
    pub(super) n: (usize, usize),
    /// This evaluation's slabs.
    pub(super) slabs: Slabs,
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
    pub(super) fn fit(&mut self, nf: usize, ns: usize) {
        if self.n != (nf, ns) {
            self.n = (nf, ns);
            self.buf.clear();
            self.buf.resize((3 * (nf + L)).max(nf + ns + 2 * L), 0.0);
        }
    }

    /// The arrays of the momentum pass (`momentum`) or of the continuity pass: three fluid
    /// ones, or one fluid and one boundary one.
    pub(super) fn arrays(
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
    /// (boundary power, viscous power, density diffusion's power) by slab.
    pub powers: Scatter<'a, [f64; 3]>,
    /// [`Recv`]'s arrays.
    pub(super) recv: [Scatter<'a, f32>; 3],
    pub(super) recv_solid: Scatter<'a, f32>,
    /// The slabs, as [`Recv::plan`] cut them.
    pub(super) slabs: &'a Slabs,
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
        powers: &'a mut [[f64; 3]],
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
    pub(super) unsafe fn fluid_lanes(&self, d: usize, j: usize, n: usize) -> *mut f32 {
        // SAFETY: the caller's guarantee.
        unsafe { self.recv[d].lanes(j, n) }
    }

    /// Boundary places `j..j + n` of [`Recv`]'s array.
    ///
    /// # Safety
    /// As [`Slots::fluid_lanes`].
    #[inline(always)]
    pub(super) unsafe fn solid_lanes(&self, j: usize, n: usize) -> *mut f32 {
        // SAFETY: the caller's guarantee.
        unsafe { self.recv_solid.lanes(j, n) }
    }

    /// Fluid place `s`'s own sum of Dρ/Dt (its half of its pairs).
    ///
    /// # Safety
    /// Called at most once per place and pass.
    #[inline(always)]
    pub(super) unsafe fn own_drho(&self, s: usize, drho: f64) {
        // SAFETY: the order lists each slot once, and place s comes once (the contract).
        unsafe { *self.drho.at(self.order[s] as usize) = drho };
    }

    /// Fluid place `s`'s own sum of the acceleration; returns its mass.
    ///
    /// # Safety
    /// As [`Slots::own_drho`].
    #[inline(always)]
    pub(super) unsafe fn own_acc(&self, s: usize, acc: Vec3) -> f64 {
        let i = self.order[s] as usize;
        // SAFETY: as above (fluid slots are never in the head).
        unsafe { *self.acc.at(i - self.head) = acc };
        self.mass[i]
    }

    /// Adds the second particles' halves of Dρ/Dt into the fluid slots, leaving [`Recv`]'s
    /// fluid array zero. The boundary particles' sums stay in [`Recv`] for
    /// [`LaneSet::finish_solid`].
    pub(super) fn finish_continuity(&self) {
        // SAFETY: each place once, and the order lists each slot once.
        (0..self.order.len()).into_par_iter().for_each(|s| unsafe {
            let v = std::mem::take(self.recv[0].at(s));
            *self.drho.at(self.order[s] as usize) += f64::from(v);
        });
    }

    /// Adds the second particles' halves of the acceleration into the fluid slots, leaving
    /// [`Recv`] zero.
    pub(super) fn finish_momentum(&self) {
        // SAFETY: each place once, and the order lists each slot once.
        (0..self.order.len()).into_par_iter().for_each(|s| unsafe {
            let [x, y, z] = [0, 1, 2].map(|d| f64::from(std::mem::take(self.recv[d].at(s))));
            *self.acc.at(self.order[s] as usize - self.head) += Vec3::new(x, y, z);
        });
    }
}

impl Slots<'_> {
    /// Panics unless the lanes hold the orders' places and the powers one entry per slab.
    pub(super) fn check<K>(&self, inp: &LaneIn<'_, K>) {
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
