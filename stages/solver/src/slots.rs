//! Slots and packing: per-slot storage, packing particles in cell order for the passes and writing the rates back.

use crate::effects::adami;
use crate::effects::Integrator;
use crate::forces;
use crate::forces::{PackedSet, Scatter};
use crate::Solver;
use rayon::prelude::*;
use runup_sph::Tait;
use runup_state::{Kind, Vec3};

/// Accelerations by slot [m/s²], stored from the first fluid slot on: the slots before it are
/// boundary particles (the slots' head, on one rank all of them), whose acceleration is never
/// computed; they read as zero and hold no memory.
#[derive(Debug, Clone, Default)]
pub struct SlotAcc {
    /// Slots without storage (before the first fluid slot).
    pub(crate) head: usize,
    /// The accelerations of slots `head..`.
    pub(crate) tail: Vec<Vec3>,
    /// What the head's slots read as.
    pub(crate) zero: Vec3,
}

impl SlotAcc {
    /// Zero accelerations for slots of these kinds.
    pub(crate) fn zeros(kind: &[Kind]) -> Self {
        let head = Self::head_of(kind);
        Self {
            head,
            tail: vec![Vec3::zeros(); kind.len() - head],
            zero: Vec3::zeros(),
        }
    }

    /// `acc` for slots of these kinds: one per slot, or only the last ones (at least those
    /// from the first fluid slot on: the missing first ones are zero). The head's entries are
    /// dropped: they are zero, as nothing writes them.
    pub(crate) fn from_vec(mut acc: Vec<Vec3>, kind: &[Kind]) -> Self {
        debug_assert!(acc.len() <= kind.len());
        let head = Self::head_of(kind);
        let missing = kind.len().saturating_sub(acc.len());
        if missing > head {
            acc.splice(0..0, std::iter::repeat_n(Vec3::zeros(), missing - head));
        } else {
            acc.drain(..head - missing);
        }
        acc.shrink_to_fit();
        Self {
            head,
            tail: acc,
            zero: Vec3::zeros(),
        }
    }

    /// The boundary slots before the first fluid slot.
    pub(crate) fn head_of(kind: &[Kind]) -> usize {
        kind.iter().take_while(|k| !k.is_fluid()).count()
    }

    /// Slots.
    pub fn len(&self) -> usize {
        self.head + self.tail.len()
    }

    /// Whether there are no slots.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The stored accelerations, those of the slots from the first fluid slot on (the
    /// slots before it read zero).
    pub fn stored(&self) -> &[Vec3] {
        &self.tail
    }

    /// One acceleration per slot.
    pub fn to_vec(&self) -> Vec<Vec3> {
        let mut v = vec![Vec3::zeros(); self.head];
        v.extend_from_slice(&self.tail);
        v
    }

    /// The stored part: slots `head..` as a slice, with `head`.
    pub(crate) fn tail_mut(&mut self) -> (usize, &mut [Vec3]) {
        (self.head, &mut self.tail)
    }

    /// Keeps the slots marked in `keep` (in order); `kind` are the kept slots' kinds.
    pub(crate) fn retain(&mut self, keep: &[bool], kind: &[Kind]) {
        let head = Self::head_of(kind);
        let mut tail = Vec::with_capacity(kind.len() - head);
        let kept = (0..keep.len()).filter(|&i| keep[i]);
        tail.extend(kept.skip(head).map(|i| self[i]));
        *self = Self {
            head,
            tail,
            zero: Vec3::zeros(),
        };
    }
}

impl std::ops::Index<usize> for SlotAcc {
    type Output = Vec3;
    #[inline(always)]
    fn index(&self, i: usize) -> &Vec3 {
        if i < self.head {
            &self.zero
        } else {
            &self.tail[i - self.head]
        }
    }
}

/// The per-slot rates of the last evaluation that a restart needs.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SlotRates {
    /// Accelerations [m/s²]: one per slot, or (from [`Solver::gather`](crate::Solver::gather)
    /// and [`Solver::stored_rates`](crate::Solver::stored_rates)) only the last ones, from
    /// the first fluid slot on: the missing first ones are zero.
    pub acc: Vec<Vec3>,
    /// Density rates Dρ/dt [kg/m³/s].
    pub drho: Vec<f64>,
    /// Extra drift velocities (XSPH and shifting) [m/s]: one per slot, or none where the
    /// scene has no drift (all zero).
    pub drift: Vec<Vec3>,
}

/// Place `k` of a packed fluid set as the extrapolated wall reads it: position, ρ, P.
pub(crate) fn packed_state(f: &PackedSet, k: usize) -> adami::FluidState {
    let b = &f.state[k];
    (f.pos[k], b.rho, b.p_over_rho2 * b.rho * b.rho)
}

/// The boundary kind's rates into the slots (`order`: place → slot): Dρ/Dt by place (`rates`)
/// into `drho` (`None`: already there, by slot), and where it is non-zero (and dt ≠ 0) the
/// density `new(place, ρ + dt·Dρ/Dt floored at ρ0)` and its pressure, in parallel (a cell
/// list's order lists each slot once).
pub(crate) fn write_back_solid(
    order: &[u32],
    rates: Option<&[f64]>,
    (drho, rho, pressure): (&mut [f64], &mut [f64], &mut [f64]),
    dt: f64,
    eos: Tait,
    new: impl Fn(usize, f64) -> f64 + Sync,
) {
    let (drho, rho, pressure) = (
        Scatter::new(drho),
        Scatter::new(rho),
        Scatter::new(pressure),
    );
    order.par_iter().enumerate().for_each(|(s, &i)| {
        let i = i as usize;
        // SAFETY: `order` lists slot i once.
        unsafe {
            let d = match rates {
                Some(r) => {
                    *drho.at(i) = r[s];
                    r[s]
                }
                None => *drho.at(i),
            };
            if d != 0.0 && dt != 0.0 {
                let rho = rho.at(i);
                *rho = new(s, (*rho + dt * d).max(eos.rho0));
                *pressure.at(i) = eos.pressure(*rho);
            }
        }
    });
}

impl Solver {
    /// Whether the f32 lanes are packed straight from the particle arrays, without the
    /// packed f64 sets (one rank: the halo exchange of several ranks works on those).
    pub(crate) fn lanes_direct(&self) -> bool {
        self.lanes.is_some() && self.sub.ranks() == 1
    }

    /// Builds the cell lists and packs both kinds in cell order: the f32 lanes straight from
    /// the particle arrays ([`Solver::lanes_direct`]), else the packed f64 sets (and the lanes
    /// from them).
    pub(crate) fn pack(&mut self) {
        if !self.lanes_direct() {
            return self.pack_f64();
        }
        let kind = &self.p.kind;
        // One rank: fixed walls keep their slots (removals only shorten the slots).
        self.grid.build_fixed(
            &self.p.pos,
            |i| kind[i].is_fluid(),
            |i| kind[i] == Kind::Boundary,
        );
        let eos = self.eos;
        let l = self.lanes.as_deref_mut().expect("lanes_direct");
        let (grid, p) = (&self.grid, &self.p);
        let pressure = move |r| eos.pressure(r);
        l.0.pack_from(grid, &grid.fluid.order, p, pressure, eos.rho0);
        // Fixed walls keep their lanes from step to step (only the leapfrog leaves boundary
        // densities to the lanes' own update).
        let incremental = self.cfg.integrator == Integrator::Leapfrog;
        l.1.pack_boundary(grid, &grid.solid.order, p, pressure, eos.rho0, incremental);
    }

    /// Builds the cell lists and packs both kinds in cell order into the packed f64 sets
    /// (and the f32 lanes from them, if the scene asks for f32 pairs).
    pub(crate) fn pack_f64(&mut self) {
        let kind = &self.p.kind;
        self.grid.build(&self.p.pos, |i| kind[i].is_fluid());
        let eos = self.eos;
        forces::pack(
            &self.grid.fluid,
            &self.p,
            move |r| eos.pressure(r),
            &mut self.packed_fluid,
        );
        // Fixed walls keep their packed state from step to step while the boundary list keeps
        // its order: their positions never change, and their densities change only through
        // the packed set's own update after the continuity pass (`advance_packed`), which
        // writes what the slots then get. One rank and the leapfrog only: halos refresh
        // boundary particles from other ranks, and the two-evaluation schemes step boundary
        // densities in the slots.
        let sorts = self.grid.solid_sorts();
        let order = &self.grid.solid.order;
        let keep = self.sub.ranks() == 1
            && self.cfg.integrator == Integrator::Leapfrog
            && self.packed_solid.len() == order.len()
            && matches!(&self.solid_packed_at, Some((at, _)) if *at == sorts);
        match &self.solid_packed_at {
            Some((_, moving)) if keep => forces::repack(
                order,
                &self.p,
                move |r| eos.pressure(r),
                &mut self.packed_solid,
                moving,
            ),
            _ => {
                forces::pack(
                    &self.grid.solid,
                    &self.p,
                    move |r| eos.pressure(r),
                    &mut self.packed_solid,
                );
                self.solid_packed_at = Some((sorts, forces::moving_places(order, &self.p.kind)));
            }
        }
        if let Some(l) = self.lanes.as_deref_mut() {
            l.0.pack(&self.grid, &self.packed_fluid, eos.rho0);
            l.1.pack(&self.grid, &self.packed_solid, eos.rho0);
        }
    }

    /// The new densities (and pressures) and the predicted velocities into the packed f64
    /// state after the continuity pass, then the momentum pass.
    pub(crate) fn advance_packed(&mut self, dt: f64, half_dt: f64) {
        self.wall_power = 0.0;
        let eos = self.eos;
        // New density (and pressure) and predicted velocity into the packed state. Boundary
        // density never falls below ρ0 (no suction holding fluid to walls).
        let acc = &self.acc;
        let order = &self.grid.fluid.order;
        self.packed_fluid
            .state
            .par_iter_mut()
            .zip(self.rates.par_iter())
            .zip(order.par_iter())
            .for_each(|((b, r), &i)| {
                b.rho += dt * r.drho;
                b.vel += acc[i as usize] * half_dt;
                b.p_over_rho2 = eos.pressure(b.rho) / (b.rho * b.rho);
            });
        let rho0 = eos.rho0;
        if self.adami() {
            // Several ranks: the walls read the halo fluid's new state, so the halo is
            // refreshed first, and again below for the owners' wall densities.
            self.refresh_halo();
            let f = &self.packed_fluid;
            let rho = self.wall_densities(|k| packed_state(f, k), true);
            let (order, own, solid) = (&self.grid.solid.order, &self.own, &self.packed_solid);
            self.wall_power = wall_exchange(&self.drho_solid, |s| {
                let i = order[s] as usize;
                own[i].then(|| {
                    (
                        solid.state[s].mass,
                        eos.pressure(rho[s]) / (rho[s] * rho[s]),
                    )
                })
            });
            self.packed_solid
                .state
                .par_iter_mut()
                .zip(rho.par_iter())
                .for_each(|(b, &r)| {
                    b.rho = r;
                    b.p_over_rho2 = eos.pressure(r) / (r * r);
                });
            self.drho_solid.fill(0.0);
        } else if dt != 0.0 {
            self.packed_solid
                .state
                .par_iter_mut()
                .zip(self.drho_solid.par_iter())
                .for_each(|(b, &d)| {
                    if d != 0.0 {
                        b.rho = (b.rho + dt * d).max(rho0);
                        b.p_over_rho2 = eos.pressure(b.rho) / (b.rho * b.rho);
                    }
                });
        }
        self.refresh_halo();
        if let Some(l) = self.lanes.as_deref_mut() {
            l.0.refresh(&self.packed_fluid, rho0);
            l.1.refresh(&self.packed_solid, rho0);
            self.momentum_lanes();
        } else {
            self.momentum();
        }
    }

    /// The rates and the new densities and pressures back into the slots from the packed f64
    /// state; the pair counts and the powers. Returns the paddle power and the dissipative
    /// power (as [`Solver::evaluate`] returns it) \[W\].
    pub(crate) fn write_back(&mut self, dt: f64, solid_pairs: u64) -> (f64, f64) {
        let eos = self.eos;
        let mut pairs = 0u64;
        let mut owned = 0u64;
        let (mut paddle_power, mut visc_power) = (0.0, 0.0);
        let order = &self.grid.fluid.order;
        let (rates, packed) = (&self.rates, &self.packed_fluid);
        // The slots in parallel: each is reached once (a cell list's order lists it once).
        {
            let (head, acc) = self.acc.tail_mut();
            let (acc, drho) = (Scatter::new(acc), Scatter::new(&mut self.drho));
            let (rho, pressure) = (
                Scatter::new(&mut self.p.rho),
                Scatter::new(&mut self.p.pressure),
            );
            order.par_iter().enumerate().for_each(|(s, &i)| {
                let i = i as usize;
                let r = &rates[s];
                // SAFETY: `order` lists slot i once.
                unsafe {
                    let rho = rho.at(i);
                    *rho = packed.state[s].rho;
                    *pressure.at(i) = eos.pressure(*rho);
                    *acc.at(i - head) = r.acc;
                    *drho.at(i) = r.drho;
                }
            });
        }
        // The sums in slot-list order (deterministic).
        for (s, &i) in order.iter().enumerate() {
            let i = i as usize;
            if self.own[i] {
                let r = &rates[s];
                let mass = packed.state[s].mass;
                pairs += u64::from(r.neighbours);
                owned += 1;
                paddle_power += mass * r.boundary_power;
                visc_power += mass * (r.visc_power + r.diff_power);
            }
        }
        if self.sph_solid() {
            let packed = &self.packed_solid;
            write_back_solid(
                &self.grid.solid.order,
                Some(&self.drho_solid),
                (&mut self.drho, &mut self.p.rho, &mut self.p.pressure),
                dt,
                eos,
                |s, _| packed.state[s].rho,
            );
            if self.adami() {
                for (s, &i) in self.grid.solid.order.iter().enumerate() {
                    let r = packed.state[s].rho;
                    (self.p.rho[i as usize], self.p.pressure[i as usize]) = (r, eos.pressure(r));
                }
            }
        }
        if self.aux_on() {
            self.update_drift();
        }
        self.count_pairs(pairs, owned, solid_pairs);
        (paddle_power, visc_power - self.wall_power)
    }

    /// Keeps the evaluation's pair counts: fluid pairs of the `owned` fluid particles, and
    /// (boundary, fluid) pairs.
    pub(crate) fn count_pairs(&mut self, pairs: u64, owned: u64, solid_pairs: u64) {
        self.pairs = pairs + solid_pairs;
        self.solid_pairs = solid_pairs;
        self.fluid_pairs_owned = (pairs, owned);
        self.neighbours_mean = if owned > 0 {
            pairs as f64 / owned as f64
        } else {
            0.0
        };
    }

    /// As [`Solver::write_back`] on one rank with the f32 lanes, which wrote Dρ/Dt and the
    /// accelerations straight into the slots ([`lanes::Slots`]): the new densities and
    /// pressures computed again from the slots as the lanes had them (the same operations,
    /// the same values), the boundary rates, the pair counts and the powers.
    pub(crate) fn write_back_slots(
        &mut self,
        dt: f64,
        fluid_pairs: u64,
        solid_pairs: u64,
    ) -> (f64, f64) {
        debug_assert!(!self.aux_on(), "XSPH and shifting need the f64 passes");
        let eos = self.eos;
        // One rank: every fluid slot is in the fluid list, and every slot is owned.
        let p = &mut self.p;
        p.rho
            .par_iter_mut()
            .zip(p.pressure.par_iter_mut())
            .zip(p.kind.par_iter())
            .zip(self.drho.par_iter())
            .for_each(|(((rho, pressure), k), d)| {
                if k.is_fluid() {
                    *rho += dt * d;
                    *pressure = eos.pressure(*rho);
                }
            });
        let order = &self.grid.fluid.order;
        // The slabs' sums in slab order (deterministic: the slabs are cut from the state).
        let (mut paddle_power, mut visc_power) = (0.0, 0.0);
        for w in &self.powers {
            paddle_power += w[0];
            visc_power += w[1] + w[2];
        }
        // The boundary densities went into the slots with their lanes (`finish_solid`).
        self.count_pairs(fluid_pairs, order.len() as u64, solid_pairs);
        (paddle_power, visc_power - self.wall_power)
    }
}

/// The power the fluid's pressure work delivers into extrapolated walls \[W\]: Σ_b m_b
/// (P_b/ρ_b²) D_b over the boundary places whose `wall(s)` gives (m_b, P_b/ρ_b²), with D_b
/// the continuity equation's Dρ_b/Dt (`drho`, by place) that a dynamic wall would take into
/// its internal energy. An extrapolated wall holds no energy, so this leaves the fluid. Summed
/// in place order (deterministic); places with D_b = 0 (no fluid near: most) are skipped.
pub(crate) fn wall_exchange<T: Copy + Into<f64>>(
    drho: &[T],
    wall: impl Fn(usize) -> Option<(f64, f64)>,
) -> f64 {
    let mut sum = 0.0;
    for (s, &d) in drho.iter().enumerate() {
        let d: f64 = d.into();
        if d != 0.0 {
            if let Some((m, pr)) = wall(s) {
                sum += m * pr * d;
            }
        }
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A `SlotAcc` reads as the full per-slot array it was made from, stores nothing for
    /// the leading boundary slots, and keeps that through removals that lengthen or empty
    /// the head (as ranks' slot changes do).
    #[test]
    fn slot_acc_reads_as_the_full_array() {
        use Kind::{Boundary as B, Fluid as F, Piston as P};
        let kind = [B, P, B, F, B, F, F];
        // Only fluid slots get accelerations (a boundary slot's stays zero).
        let a = |i: usize, k: Kind| {
            if k.is_fluid() {
                Vec3::new(i as f64, 1.0, -2.0)
            } else {
                Vec3::zeros()
            }
        };
        let full: Vec<Vec3> = kind.iter().enumerate().map(|(i, &k)| a(i, k)).collect();
        let mut acc = SlotAcc::from_vec(full.clone(), &kind);
        assert_eq!((acc.head, acc.tail.len(), acc.len()), (3, 4, 7));
        assert_eq!(acc.to_vec(), full);
        assert!((0..7).all(|i| acc[i] == full[i]));
        // Drop slots 1 and 3 (the first fluid): the head grows to 3 of the 5 kept.
        let keep = [true, false, true, false, true, true, true];
        let kept: Vec<usize> = (0..7).filter(|&i| keep[i]).collect();
        let kinds: Vec<Kind> = kept.iter().map(|&i| kind[i]).collect();
        acc.retain(&keep, &kinds);
        assert_eq!((acc.head, acc.len()), (3, 5));
        assert!(kept.iter().enumerate().all(|(j, &i)| acc[j] == full[i]));
        // Keep only fluid: no head.
        let keep = [false, false, false, true, true];
        acc.retain(&keep, &[F, F]);
        assert_eq!((acc.head, acc.to_vec()), (0, vec![full[5], full[6]]));
        assert_eq!(SlotAcc::zeros(&[B, B]).tail.len(), 0);
    }
}
