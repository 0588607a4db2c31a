//! Evaluation: the pair passes (continuity, momentum) dispatched to the kernel, viscosity, diffusion and tensile terms in force, in f64 or in f32 lanes.

use crate::effects::adami;
use crate::effects::diffusion::{DeltaV, Diffusion, Fourtakas, Molteni, NoDiffV, NoDiffusion};
use crate::effects::kernel::{CubicV, WendlandV};
use crate::effects::tensile::{NoTensile, Tensile, Tic};
use crate::effects::viscosity::{
    Artificial, ArtificialV, Cleary, ClearyV, Laminar, LaminarV, Viscosity,
};
use crate::effects::{BoundaryModel, ShiftingForm};
use crate::forces;
use crate::forces::{
    Aux, ListChunk, PassIn, Rates, Scatter, AUX_ALL, AUX_CLUMP, AUX_DIV_R, AUX_NONE, CHUNK,
};
use crate::integrate::drifts;
use crate::lanes;
use crate::slots;
use crate::Solver;
use rayon::prelude::*;
use runup_sph::{CubicSpline, Kernel, WendlandC2};
use runup_state::Vec3;

/// The kernel in force.
#[derive(Debug, Clone, Copy)]
pub(crate) enum KernelImpl {
    Cubic(CubicSpline),
    Wendland(WendlandC2),
}

/// The density diffusion term in force.
#[derive(Debug, Clone, Copy)]
pub(crate) enum DiffusionImpl {
    None,
    Molteni(Molteni),
    Fourtakas(Fourtakas),
}

/// The viscosity term in force.
#[derive(Debug, Clone, Copy)]
pub(crate) enum ViscosityImpl {
    Cleary(Cleary),
    Artificial(Artificial),
    Laminar(Laminar),
}

impl Solver {
    pub(crate) fn sph_solid(&self) -> bool {
        self.cfg.boundary.model != BoundaryModel::Repulsive
    }

    /// Whether boundary densities are extrapolated from the fluid (`model = "adami"`).
    pub(crate) fn adami(&self) -> bool {
        self.cfg.boundary.model == BoundaryModel::Adami
    }

    /// The extrapolated wall's densities by boundary place ([`adami`]), from the fluid by
    /// place as `fluid` gives it; with `inertia`, the paddle's acceleration in the head.
    pub(crate) fn wall_densities(
        &self,
        fluid: impl Fn(usize) -> adami::FluidState + Sync,
        inertia: bool,
    ) -> Vec<f64> {
        let acc = if inertia {
            self.piston_accelerations()
        } else {
            vec![Vec3::zeros(); self.piston_slots.len()]
        };
        let (p, order, slots) = (&self.p, &self.grid.solid.order, &self.piston_slots);
        let wall = |s: usize| {
            let i = order[s] as usize;
            let a = slots.binary_search(&i).map_or(Vec3::zeros(), |k| acc[k]);
            (p.pos[i], a)
        };
        let (grid, eos, g) = (&self.grid, self.eos, self.cfg.gravity);
        with_kernel!(self.kernel, k => adami::wall_densities(k, grid, eos, g, wall, &fluid))
    }

    /// The extrapolated wall's densities by boundary place ([`adami`]) on the f32 lanes, from
    /// the fluid lanes' new densities, with the paddle's acceleration in the head.
    fn wall_densities_lanes(&self) -> Vec<f64> {
        let l = self.lanes.as_deref().expect("lanes_direct");
        let acc = self.piston_accelerations();
        let (order, slots, g) = (&self.grid.solid.order, &self.piston_slots, self.cfg.gravity);
        let head = |s: usize| {
            let i = order[s] as usize;
            let a = slots.binary_search(&i).map_or(Vec3::zeros(), |k| acc[k]);
            [(-a.x) as f32, (-a.y) as f32, (-g - a.z) as f32]
        };
        let mut sums = vec![[0.0; 2]; order.len()];
        macro_rules! go {
            ($k:expr) => {{
                let inp =
                    lanes::LaneIn::new($k, &self.grid, l, self.eos.rho0, self.model.r0, self.isa);
                lanes::walls(&inp, head, &mut sums)
            }};
        }
        match self.kernel {
            KernelImpl::Cubic(k) => go!(CubicV::of(&k)),
            KernelImpl::Wendland(k) => go!(WendlandV::of(&k)),
        }
        let eos = self.eos;
        sums.par_iter()
            .map(|&[num, den]| {
                if den > 0.0 {
                    eos.density((num / den).max(0.0))
                } else {
                    eos.rho0
                }
            })
            .collect()
    }

    /// Whether XSPH or shifting drift the particles (else `drift` is empty).
    pub(crate) fn drifts(&self) -> bool {
        drifts(&self.cfg)
    }

    /// Whether the continuity pass computes the XSPH, shifting and ∇·r sums.
    pub(crate) fn aux_on(&self) -> bool {
        self.cfg.xsph.is_some() || self.cfg.shifting.is_some() || self.cfg.tensile_control.is_some()
    }

    /// The continuity pass on f32 lanes with the scene's kernel, diffusion and boundary
    /// model.
    pub(crate) fn continuity_lanes(&mut self) -> (u64, u64) {
        let Some(l) = self.lanes.as_deref() else {
            unreachable!("lane passes without lanes")
        };
        let rho0 = self.eos.rho0;
        let direct = self.sub.ranks() == 1;
        macro_rules! go {
            ($k:expr) => {{
                let inp =
                    lanes::LaneIn::new($k, &self.grid, l, self.eos.rho0, self.model.r0, self.isa);
                let sph = self.cfg.boundary.model != BoundaryModel::Repulsive;
                // One rank: each pair once (`continuity_sym`), into the slots; several:
                // each pair from both sides, by place.
                macro_rules! sym {
                    ($d:expr, $out:expr, $solid:expr) => {
                        if sph {
                            lanes::continuity_sym::<_, _, true>(&inp, $d, $out)
                        } else {
                            lanes::continuity_sym::<_, _, false>(&inp, $d, $out)
                        }
                    };
                }
                macro_rules! gather {
                    ($d:expr, $out:expr, $solid:expr) => {
                        if sph {
                            lanes::continuity::<_, _, _, _, true>(&inp, $d, $out, $solid)
                        } else {
                            lanes::continuity::<_, _, _, _, false>(&inp, $d, $out, $solid)
                        }
                    };
                }
                macro_rules! diff {
                    ($pass:ident, $out:expr, $solid:expr) => {
                        match self.diffusion {
                            DiffusionImpl::None => $pass!(NoDiffV, $out, $solid),
                            DiffusionImpl::Molteni(d) => {
                                $pass!(DeltaV::molteni(&d, rho0), $out, $solid)
                            }
                            DiffusionImpl::Fourtakas(d) => {
                                $pass!(DeltaV::fourtakas(&d, rho0), $out, $solid)
                            }
                        }
                    };
                }
                if direct {
                    diff!(sym, &slot_sink!(self, false), ())
                } else {
                    let solid = Scatter::new(&mut self.drho_solid);
                    diff!(gather, &Scatter::new(&mut self.rates), &solid)
                }
            }};
        }
        match self.kernel {
            KernelImpl::Cubic(k) => go!(CubicV::of(&k)),
            KernelImpl::Wendland(k) => go!(WendlandV::of(&k)),
        }
    }

    /// The momentum pass on f32 lanes with the scene's kernel, viscosity and boundary model.
    pub(crate) fn momentum_lanes(&mut self) {
        let Some(l) = self.lanes.as_deref() else {
            unreachable!("lane passes without lanes")
        };
        let model = self.model;
        let model = &model;
        let direct = self.sub.ranks() == 1;
        macro_rules! go {
            ($k:expr) => {{
                let inp =
                    lanes::LaneIn::new($k, &self.grid, l, self.eos.rho0, self.model.r0, self.isa);
                // As in `continuity_lanes`: each fluid pair once on one rank.
                macro_rules! sym {
                    ($v:expr, $out:expr) => {
                        match self.cfg.boundary.model {
                            BoundaryModel::DynamicRepulsive => {
                                lanes::momentum_sym::<_, _, true, true>(&inp, model, $v, $out)
                            }
                            BoundaryModel::Dynamic | BoundaryModel::Adami => {
                                lanes::momentum_sym::<_, _, true, false>(&inp, model, $v, $out)
                            }
                            BoundaryModel::Repulsive => {
                                lanes::momentum_sym::<_, _, false, true>(&inp, model, $v, $out)
                            }
                        }
                    };
                }
                macro_rules! gather {
                    ($v:expr, $out:expr) => {
                        match self.cfg.boundary.model {
                            BoundaryModel::DynamicRepulsive => {
                                lanes::momentum::<_, _, _, true, true>(&inp, model, $v, $out)
                            }
                            BoundaryModel::Dynamic | BoundaryModel::Adami => {
                                lanes::momentum::<_, _, _, true, false>(&inp, model, $v, $out)
                            }
                            BoundaryModel::Repulsive => {
                                lanes::momentum::<_, _, _, false, true>(&inp, model, $v, $out)
                            }
                        }
                    };
                }
                macro_rules! visc {
                    ($pass:ident, $out:expr) => {
                        match self.viscosity {
                            ViscosityImpl::Cleary(v) => $pass!(ClearyV::of(&v), $out),
                            ViscosityImpl::Artificial(v) => {
                                $pass!(ArtificialV::of(&v), $out)
                            }
                            ViscosityImpl::Laminar(v) => $pass!(LaminarV::of(&v), $out),
                        }
                    };
                }
                if direct {
                    visc!(sym, &slot_sink!(self, true))
                } else {
                    visc!(gather, &Scatter::new(&mut self.rates))
                }
            }};
        }
        match self.kernel {
            KernelImpl::Cubic(k) => go!(CubicV::of(&k)),
            KernelImpl::Wendland(k) => go!(WendlandV::of(&k)),
        }
    }

    /// The continuity pass with the scene's kernel, diffusion and boundary model.
    pub(crate) fn continuity(&mut self) -> u64 {
        with_kernel!(self.kernel, k => match self.diffusion {
            DiffusionImpl::None => self.continuity_kd(k, NoDiffusion),
            DiffusionImpl::Molteni(d) => self.continuity_kd(k, d),
            DiffusionImpl::Fourtakas(d) => self.continuity_kd(k, d),
        })
    }

    pub(crate) fn pass_in<K: Kernel>(&self, kernel: K) -> PassIn<'_, K> {
        PassIn {
            kernel,
            grid: &self.grid,
            fluid: &self.packed_fluid,
            solid: &self.packed_solid,
            r02: self.model.r0 * self.model.r0,
            clump: self.clump().unwrap_or_default(),
            isa: self.isa,
        }
    }

    /// Whether `form = "sun"` shifting is on.
    pub(crate) fn sun_shift(&self) -> bool {
        self.cfg
            .shifting
            .as_ref()
            .is_some_and(|s| s.form == ShiftingForm::Sun)
    }

    /// δ+-SPH's anti-clumping R and W(dp), where `form = "sun"` shifting with R > 0 is on.
    pub(crate) fn clump(&self) -> Option<[f64; 2]> {
        let r = self.cfg.shifting.as_ref()?.anti_clumping();
        (self.sun_shift() && r > 0.0).then(|| {
            let dp = self.derived.h / self.cfg.h_over_dp;
            [r, with_kernel!(self.kernel, k => k.w(dp))]
        })
    }

    pub(crate) fn continuity_kd<K: Kernel, D: Diffusion>(&mut self, kernel: K, d: D) -> u64 {
        let inp = PassIn {
            kernel,
            grid: &self.grid,
            fluid: &self.packed_fluid,
            solid: &self.packed_solid,
            r02: self.model.r0 * self.model.r0,
            clump: self.clump().unwrap_or_default(),
            isa: self.isa,
        };
        let aux_mode = if self.clump().is_some() {
            AUX_CLUMP
        } else if self.cfg.xsph.is_some() || self.cfg.shifting.is_some() {
            AUX_ALL
        } else if self.cfg.tensile_control.is_some() {
            AUX_DIV_R
        } else {
            AUX_NONE
        };
        let (rates, solid, aux) = (&mut self.rates, &mut self.drho_solid, &mut self.aux);
        let l = self.cfg.neighbour_lists.then_some(&mut self.lists[..]);
        let sph = self.cfg.boundary.model != BoundaryModel::Repulsive;
        macro_rules! pass {
            ($sph:literal, $aux:ident) => {
                forces::continuity::<K, D, $sph, $aux>(&inp, d, rates, solid, aux, l)
            };
        }
        match (sph, aux_mode) {
            (true, AUX_NONE) => pass!(true, AUX_NONE),
            (true, AUX_DIV_R) => pass!(true, AUX_DIV_R),
            (true, AUX_ALL) => pass!(true, AUX_ALL),
            (true, _) => pass!(true, AUX_CLUMP),
            (false, AUX_NONE) => pass!(false, AUX_NONE),
            (false, AUX_DIV_R) => pass!(false, AUX_DIV_R),
            (false, AUX_ALL) => pass!(false, AUX_ALL),
            (false, _) => pass!(false, AUX_CLUMP),
        }
    }

    /// The momentum pass with the scene's kernel, viscosity and boundary model.
    pub(crate) fn momentum(&mut self) {
        with_kernel!(self.kernel, k => match self.viscosity {
            ViscosityImpl::Cleary(v) => self.momentum_kv(k, v),
            ViscosityImpl::Artificial(v) => self.momentum_kv(k, v),
            ViscosityImpl::Laminar(v) => self.momentum_kv(k, v),
        })
    }

    pub(crate) fn momentum_kv<K: Kernel, V: Viscosity>(&mut self, kernel: K, visc: V) {
        match &self.cfg.tensile_control {
            None => self.momentum_kvt(kernel, visc, NoTensile),
            Some(t) => {
                let aux = std::mem::take(&mut self.aux);
                let tic = Tic {
                    aux: &aux,
                    threshold: t.threshold(self.dimensions),
                };
                self.momentum_kvt(kernel, visc, tic);
                self.aux = aux;
            }
        }
    }

    pub(crate) fn momentum_kvt<K: Kernel, V: Viscosity, T: Tensile>(
        &mut self,
        kernel: K,
        visc: V,
        t: T,
    ) {
        let model = self.model;
        let model = &model;
        let mut rates = std::mem::take(&mut self.rates);
        let inp = self.pass_in(kernel);
        let out = &mut rates[..];
        let l = self.cfg.neighbour_lists.then_some(&self.lists[..]);
        match self.cfg.boundary.model {
            BoundaryModel::DynamicRepulsive => {
                forces::momentum::<K, V, T, true, true>(&inp, model, visc, t, l, out)
            }
            BoundaryModel::Dynamic | BoundaryModel::Adami => {
                forces::momentum::<K, V, T, true, false>(&inp, model, visc, t, l, out)
            }
            BoundaryModel::Repulsive => {
                forces::momentum::<K, V, T, false, true>(&inp, model, visc, t, l, out)
            }
        }
        self.rates = rates;
    }

    /// Builds the cell lists, advances density by `dt` with the continuity equation at the
    /// current positions and velocities, then evaluates accelerations with velocities
    /// predicted `half_dt` ahead (for the viscous term). Returns the paddle power and the
    /// dissipative power of this evaluation \[W\]: viscous (≤ 0) plus density diffusion's
    /// ([`Rates::diff_power`]) less what the fluid delivers into extrapolated walls
    /// ([`slots::wall_exchange`]).
    pub(crate) fn evaluate(&mut self, dt: f64, half_dt: f64) -> (f64, f64) {
        let t0 = std::time::Instant::now();
        self.pack();
        let t1 = std::time::Instant::now();
        self.profile.search += (t1 - t0).as_secs_f64();
        let eos = self.eos;
        let direct = self.lanes_direct();
        let nf = self.grid.fluid.order.len();
        if direct {
            // The lanes write the slots (`Slots`) and the powers by slab.
            self.powers.clear();
            let slabs = self.recv.plan(&self.grid);
            self.powers.resize(slabs, [0.0; 3]);
        } else {
            self.rates.resize(nf, Rates::default());
        }
        if self.aux_on() {
            self.aux.resize(nf, Aux::default());
        }
        let lanes = self.lanes.is_some();
        if !direct {
            self.drho_solid.resize(self.grid.solid.order.len(), 0.0);
        }
        if self.cfg.neighbour_lists && !lanes {
            self.lists
                .resize_with(nf.div_ceil(CHUNK), ListChunk::default);
        }
        let (fluid_pairs, solid_pairs) = if lanes {
            self.continuity_lanes()
        } else {
            (0, self.continuity())
        };
        let rho0 = eos.rho0;
        self.wall_power = 0.0;
        if direct {
            let sph_solid = self.sph_solid();
            let pressure = move |r| eos.pressure(r);
            // The new densities and predicted velocities into the lanes.
            let l = self.lanes.as_deref_mut().expect("lanes_direct");
            let (grid, p, acc) = (&self.grid, &self.p, &self.acc);
            l.0.advance_fluid(
                &grid.fluid.order,
                p,
                acc,
                &self.drho,
                dt,
                half_dt,
                pressure,
                rho0,
            );
            if self.adami() {
                // The extrapolated wall reads the fluid's new densities from the lanes.
                let rho = self.wall_densities_lanes();
                let (order, mass) = (&self.grid.solid.order, &self.p.mass);
                self.wall_power = slots::wall_exchange(self.recv.solid_mut(), |s| {
                    let i = order[s] as usize;
                    Some((mass[i], eos.pressure(rho[s]) / (rho[s] * rho[s])))
                });
                let l = self.lanes.as_deref_mut().expect("lanes_direct");
                let (grid, p) = (&self.grid, &mut self.p);
                l.1.set_solid(
                    &grid.solid.order,
                    self.recv.solid_mut(),
                    &rho,
                    (&mut self.drho, &mut p.rho, &mut p.pressure),
                    pressure,
                    rho0,
                );
            } else if sph_solid {
                // The boundary Dρ/Dt into the slots, and the new boundary densities into the
                // lanes and the slots, in one pass (the momentum pass reads only the lanes).
                let l = self.lanes.as_deref_mut().expect("lanes_direct");
                let (grid, p) = (&self.grid, &mut self.p);
                l.1.finish_solid(
                    &grid.solid.order,
                    self.recv.solid_mut(),
                    (&mut self.drho, &mut p.rho, &mut p.pressure),
                    dt,
                    pressure,
                    rho0,
                );
            }
            self.momentum_lanes();
        } else {
            self.advance_packed(dt, half_dt);
        }
        self.profile.interactions += t1.elapsed().as_secs_f64();
        if direct {
            self.write_back_slots(dt, fluid_pairs, solid_pairs)
        } else {
            self.write_back(dt, solid_pairs)
        }
    }
}
