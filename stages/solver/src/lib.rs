//! Weakly compressible SPH: the model of Debroux, Prakash & Cleary (2001).
//!
//! Cubic spline kernel (support 2h), continuity equation (3), momentum equation (4) with
//! Cleary's viscosity, Tait equation of state (5) with c_s from (6), gravity, the piston
//! wave-maker (7). Boundary particles are dynamic boundary particles (Crespo et al. 2007)
//! that also exert Monaghan's (1994) repulsive force, the paper's boundary model, at close
//! range. Time integration is kick-drift-kick leapfrog with density advanced with the
//! positions (a continuity pass, then a momentum pass over the same neighbour list) and an
//! adaptive dt from the CFL, force and viscous conditions.
//!
//! The solver is pure compute: no I/O, no logging. Every sum is a gather over one particle's
//! neighbours in a fixed (cell-sorted) order, so results do not depend on the thread count.

mod config;
pub mod damping;
mod effects;
mod eos;
mod forces;
mod grid;
mod kernel;
pub mod limits;

pub use config::{BoundaryConfig, SolverConfig, ViscosityConfig};
pub use damping::{DampingConfig, DampingZone};
pub use effects::{
    BoundaryModel, DensityDiffusionConfig, DiffusionModel, EffectName, Integrator, KernelChoice,
    ShiftingConfig, TensileControlConfig, ViscosityModel, XsphConfig,
};
pub use eos::Tait;
pub use grid::CellGrid;
pub use kernel::{CubicSpline, Kernel, WendlandC2};

use forces::{
    Artificial, Aux, Cleary, Diffusion, Fourtakas, Laminar, ListChunk, Molteni, NoDiffusion,
    NoTensile, PackedSet, PairModel, PassIn, Rates, Tensile, Tic, Viscosity, AUX_ALL, AUX_DIV_R,
    AUX_NONE, CHUNK,
};
use rayon::prelude::*;
use runup_particles::{Domain, Generated, Motion};
use runup_state::{DtLimit, EnergyLedger, Kind, Particles, Snapshot, Vec3};

/// Constants derived from the scene that the run reports (what `runup check` prints).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Derived {
    /// Smoothing length h [m].
    pub h: f64,
    /// Characteristic velocity V [m/s].
    pub velocity: f64,
    /// Speed of sound c_s [m/s].
    pub sound_speed: f64,
    /// Boundary repulsion strength D [m²/s²].
    pub strength: f64,
    /// Boundary repulsion radius r0 [m].
    pub r0: f64,
    /// Dynamic viscosity μ in force [Pa·s].
    pub mu: f64,
}

/// Characteristic velocity V of eq. (6): the scene's value, or the larger of the wave-maker's
/// peak speed (the piston's v_max for eq. 7) and the free-fall speed sqrt(2 g H) of the water
/// depth H.
pub fn characteristic_velocity(cfg: &SolverConfig, water_depth: f64, v_piston: f64) -> f64 {
    let v_fall = (2.0 * cfg.gravity * water_depth).sqrt();
    cfg.characteristic_velocity
        .unwrap_or(v_fall.max(v_piston))
        .max(1e-6)
}

/// Speed of sound c_s = sound_speed_factor · V (eq. 6: c_s² = 100 V² for the default 10).
pub fn sound_speed(cfg: &SolverConfig, water_depth: f64, v_piston: f64) -> f64 {
    cfg.sound_speed_factor * characteristic_velocity(cfg, water_depth, v_piston)
}

/// Derives h, V, c_s and D for a generated scene.
pub fn derive(cfg: &SolverConfig, gen: &Generated) -> Derived {
    let h = cfg.h_over_dp * gen.fluid_spacing;
    let v_piston = gen
        .wavemaker
        .as_ref()
        .map_or(0.0, |w| w.motion.peak_speed());
    let velocity = characteristic_velocity(cfg, gen.water_depth, v_piston);
    let sound_speed = cfg.sound_speed_factor * velocity;
    Derived {
        h,
        velocity,
        sound_speed,
        strength: cfg.boundary.strength.unwrap_or(velocity * velocity),
        r0: gen.repulsion_radius,
        mu: cfg.viscosity.alpha.map_or(cfg.viscosity.mu, |a| {
            // ν = α h c_s / (2(d+2)) (Monaghan 2005): /10 in 3D, /8 in 2D.
            let d = f64::from(gen.dimensions);
            gen.rho0 * a * h * sound_speed / (2.0 * (d + 2.0))
        }),
    }
}

/// The effects in force for a scene, in words (what `runup check` prints).
pub fn effects_in_force(cfg: &SolverConfig, dimensions: u8, has_wavemaker: bool) -> Vec<String> {
    let mut v = vec![
        format!("{dimensions}D"),
        format!("kernel {}", cfg.kernel.name()),
        format!("viscosity {}", cfg.viscosity.model.name()),
        format!("boundary {}", cfg.boundary.model.name()),
        format!("integrator {}", cfg.integrator.name()),
    ];
    let dd = &cfg.density_diffusion;
    if dd.model != DiffusionModel::None {
        v.push(format!(
            "density diffusion {} (δ = {})",
            dd.model.name(),
            dd.delta.unwrap_or(0.1)
        ));
    }
    if let Some(x) = &cfg.xsph {
        v.push(format!("xsph (ε = {})", x.epsilon));
    }
    if let Some(sh) = &cfg.shifting {
        v.push(format!("shifting (A = {})", sh.coefficient));
    }
    if let Some(t) = &cfg.tensile_control {
        v.push(format!(
            "tensile control (∇·r ≥ {})",
            t.threshold(dimensions)
        ));
    }
    if has_wavemaker {
        v.push("wave-maker".into());
    }
    v
}

/// Density at a depth below the free surface for which the Tait pressure is hydrostatic.
pub fn hydrostatic_density(cfg: &SolverConfig, rho0: f64, sound_speed: f64, depth: f64) -> f64 {
    let eos = Tait::new(rho0, cfg.gamma, sound_speed);
    eos.density(rho0 * cfg.gravity * depth.max(0.0))
}

/// Wall time spent in each phase of the steps taken so far (for benchmarks; the solver does
/// not log). Reading the clock costs ~50 ns a phase, nothing next to a step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Profile {
    /// Steps profiled.
    pub steps: u64,
    /// Cell lists: binning, counting sort, packing particles in cell order [s].
    pub search: f64,
    /// Pair loops: continuity and momentum passes (neighbour candidates, kernel maths) [s].
    pub interactions: f64,
    /// Everything else in a step: kicks, drift, wave-maker, escape check, dt [s].
    pub integration: f64,
}

/// What one step did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInfo {
    /// The step just taken [s].
    pub dt: f64,
    /// Time after the step [s].
    pub time: f64,
    /// Fluid particles removed during this step (left the domain, became non-finite or left
    /// `solver.density_range`).
    pub lost: u64,
}

/// State carried from one step to the next besides the particles (what a restart needs).
#[derive(Debug, Clone, PartialEq)]
pub struct IntegratorState {
    /// Simulated time [s].
    pub time: f64,
    /// Steps completed.
    pub step: u64,
    /// The next time step [s].
    pub dt: f64,
    /// Condition that limited it.
    pub dt_limit: DtLimit,
    /// Particles removed so far.
    pub lost: u64,
    /// Paddle work and viscous dissipation integrated so far.
    pub energy: EnergyLedger,
}

/// The kernel in force.
#[derive(Debug, Clone, Copy)]
enum KernelImpl {
    Cubic(CubicSpline),
    Wendland(WendlandC2),
}

/// The density diffusion term in force.
#[derive(Debug, Clone, Copy)]
enum DiffusionImpl {
    None,
    Molteni(Molteni),
    Fourtakas(Fourtakas),
}

/// The viscosity term in force.
#[derive(Debug, Clone, Copy)]
enum ViscosityImpl {
    Cleary(Cleary),
    Artificial(Artificial),
    Laminar(Laminar),
}

/// Calls `$body` with `$k` bound to the concrete kernel.
macro_rules! with_kernel {
    ($kernel:expr, $k:ident => $body:expr) => {
        match $kernel {
            KernelImpl::Cubic($k) => $body,
            KernelImpl::Wendland($k) => $body,
        }
    };
}

/// Cells per support radius of the neighbour grid: cells of half the support, so a
/// particle's candidates fill 58% of the volume that support-sized cells scan (measured on
/// `runup bench --case dam_break_h13`, see README's Performance section).
const GRID_REACH: usize = 2;

/// The SPH stepper. Owns the particles; fluid particles are kept after all boundary and piston
/// particles so that removing escaped fluid never moves a boundary slot.
pub struct Solver {
    cfg: SolverConfig,
    derived: Derived,
    eos: Tait,
    model: PairModel,
    kernel: KernelImpl,
    diffusion: DiffusionImpl,
    viscosity: ViscosityImpl,
    dimensions: u8,
    domain: Domain,
    p: Particles,
    acc: Vec<Vec3>,
    /// Dρ/dt of every slot from the last evaluation (the symplectic and predictor–corrector
    /// integrators' predictor uses it).
    drho: Vec<f64>,
    /// Extra drift velocity of every slot from the last evaluation (XSPH + shifting).
    drift: Vec<Vec3>,
    wavemaker: Option<(Vec3, Motion)>,
    piston_slots: Vec<usize>,
    piston_base: Vec<Vec3>,
    grid: CellGrid,
    packed_fluid: PackedSet,
    packed_solid: PackedSet,
    rates: Vec<Rates>,
    aux: Vec<Aux>,
    drho_solid: Vec<f64>,
    /// Neighbour lists by chunks of fluid particles (`solver.neighbour_lists`).
    lists: Vec<ListChunk>,
    /// State at the start of a step (symplectic and predictor–corrector).
    saved: Option<Particles>,
    state: IntegratorState,
    neighbours_mean: f64,
    pairs: u64,
    solid_pairs: u64,
    profile: Profile,
}

impl Solver {
    /// Sets up the solver on generated particles and evaluates the initial rates and dt.
    pub fn new(cfg: &SolverConfig, gen: Generated) -> Self {
        let derived = derive(cfg, &gen);
        let dim = gen.dimensions;
        let eos = Tait::new(gen.rho0, cfg.gamma, derived.sound_speed);
        let h = derived.h;
        let kernel = match cfg.kernel {
            KernelChoice::CubicSpline => KernelImpl::Cubic(CubicSpline::with_dimensions(h, dim)),
            KernelChoice::WendlandC2 => KernelImpl::Wendland(WendlandC2::with_dimensions(h, dim)),
        };
        let eta2 = cfg.viscosity.eta2 * h * h;
        let delta = cfg.density_diffusion.delta.unwrap_or(0.1);
        let coef = 2.0 * delta * h * derived.sound_speed;
        let diffusion = match cfg.density_diffusion.model {
            DiffusionModel::None => DiffusionImpl::None,
            DiffusionModel::Molteni => DiffusionImpl::Molteni(Molteni { coef, eta2 }),
            DiffusionModel::Fourtakas => DiffusionImpl::Fourtakas(Fourtakas {
                coef,
                eta2,
                hydro: gen.rho0 * cfg.gravity / (derived.sound_speed * derived.sound_speed),
            }),
        };
        let viscosity = match cfg.viscosity.model {
            ViscosityModel::Cleary => ViscosityImpl::Cleary(Cleary {
                k: cfg.viscosity.xi(dim) * 2.0 * derived.mu,
                eta2,
            }),
            ViscosityModel::Artificial => ViscosityImpl::Artificial(Artificial {
                ach: cfg.viscosity.alpha.unwrap_or(0.0) * derived.sound_speed * h,
                eta2,
            }),
            ViscosityModel::Laminar => ViscosityImpl::Laminar(Laminar {
                four_nu: 4.0 * derived.mu / gen.rho0,
                eta2,
            }),
        };
        let model = PairModel {
            r0: derived.r0,
            strength: derived.strength,
            p1: cfg.boundary.p1,
            p2: cfg.boundary.p2,
            gravity: cfg.gravity,
        };
        // Boundary and piston first, fluid last (stable within each group).
        let mut p = gen.particles;
        let n = p.len();
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by_key(|&i| p.kind[i].is_fluid());
        let mut sorted = Particles::default();
        for &i in &order {
            sorted.id.push(p.id[i]);
            sorted.kind.push(p.kind[i]);
            sorted.pos.push(p.pos[i]);
            sorted.vel.push(p.vel[i]);
            sorted.rho.push(p.rho[i]);
            sorted.pressure.push(0.0);
            sorted.mass.push(p.mass[i]);
        }
        p = sorted;
        for i in 0..n {
            p.pressure[i] = eos.pressure(p.rho[i]);
        }
        let piston_slots: Vec<usize> = (0..n).filter(|&i| p.kind[i] == Kind::Piston).collect();
        let piston_base = piston_slots.iter().map(|&i| p.pos[i]).collect();
        let radius = (2.0 * h).max(derived.r0);
        let grid = CellGrid::with_reach(gen.domain.min, gen.domain.max, radius, GRID_REACH);
        let mut s = Self {
            cfg: cfg.clone(),
            derived,
            eos,
            model,
            kernel,
            diffusion,
            viscosity,
            dimensions: dim,
            domain: gen.domain,
            acc: vec![Vec3::zeros(); n],
            drho: vec![0.0; n],
            drift: vec![Vec3::zeros(); n],
            p,
            wavemaker: gen.wavemaker.map(|w| (w.normal, w.motion)),
            piston_slots,
            piston_base,
            grid,
            packed_fluid: PackedSet::default(),
            packed_solid: PackedSet::default(),
            rates: Vec::new(),
            aux: Vec::new(),
            drho_solid: Vec::new(),
            lists: Vec::new(),
            saved: None,
            state: IntegratorState {
                time: 0.0,
                step: 0,
                dt: 0.0,
                dt_limit: DtLimit::Cfl,
                lost: 0,
                energy: EnergyLedger::default(),
            },
            neighbours_mean: 0.0,
            pairs: 0,
            solid_pairs: 0,
            profile: Profile::default(),
        };
        s.remove_escaped();
        if s.sph_solid() {
            s.init_boundary_density();
        }
        let (pp, vp) = s.evaluate(0.0, 0.0);
        s.state.energy.paddle_power = pp;
        s.state.energy.dissipation_rate = -vp;
        let (dt, limit) = s.next_dt();
        s.state.dt = dt;
        s.state.dt_limit = limit;
        s
    }

    /// Continues a run from a checkpoint's arrays and integrator state. `gen` must be the
    /// generation of the same scene (it supplies the domain, the wave-maker and the piston's
    /// rest positions); boundary particles must match it slot for slot. `rates` holds the
    /// last evaluation's accelerations, density rates and extra drift velocities per slot.
    pub fn restore(
        cfg: &SolverConfig,
        gen: Generated,
        particles: Particles,
        rates: SlotRates,
        state: IntegratorState,
    ) -> Result<Self, String> {
        let mut s = Self::new(cfg, gen);
        let solid = s.p.kind.iter().take_while(|k| !k.is_fluid()).count();
        let n = particles.len();
        if n < solid
            || rates.acc.len() != n
            || rates.drho.len() != n
            || rates.drift.len() != n
            || particles.id[..solid] != s.p.id[..solid]
            || particles.kind[..solid] != s.p.kind[..solid]
            || particles.kind[solid..].iter().any(|k| !k.is_fluid())
        {
            return Err(format!(
                "the checkpoint's particles do not fit this scene ({} particles, {} boundary \
                 expected)",
                particles.len(),
                solid
            ));
        }
        s.p = particles;
        s.acc = rates.acc;
        s.drho = rates.drho;
        s.drift = rates.drift;
        s.state = state;
        Ok(s)
    }

    /// Accelerations from the last evaluation (what a checkpoint stores besides the particles).
    pub fn accelerations(&self) -> &[Vec3] {
        &self.acc
    }

    /// Per-slot rates of the last evaluation (what a checkpoint stores besides the particles).
    pub fn slot_rates(&self) -> SlotRates {
        SlotRates {
            acc: self.acc.clone(),
            drho: self.drho.clone(),
            drift: self.drift.clone(),
        }
    }

    /// Derived constants (h, V, c_s, D, r0).
    pub fn derived(&self) -> Derived {
        self.derived
    }

    /// The particles.
    pub fn particles(&self) -> &Particles {
        &self.p
    }

    /// Integrator state (time, step, next dt).
    pub fn state(&self) -> &IntegratorState {
        &self.state
    }

    /// Time spent per phase over the steps taken so far (see [`Profile`]).
    pub fn profile(&self) -> Profile {
        self.profile
    }

    /// Ordered pairs i ≠ j within the support evaluated by the last right-hand side (a fluid
    /// particle and a fluid or boundary neighbour, and, with dynamic boundaries, a boundary
    /// particle and a fluid neighbour in its density sum): the benchmark's "interactions".
    pub fn pairs(&self) -> u64 {
        self.pairs
    }

    /// The part of [`Solver::pairs`] summed by boundary particles (their density, over fluid
    /// neighbours; zero without dynamic boundaries).
    pub fn boundary_pairs(&self) -> u64 {
        self.solid_pairs
    }

    /// Mean number of neighbours (fluid and boundary within 2h) per fluid particle, last pass.
    pub fn neighbours_mean(&self) -> f64 {
        self.neighbours_mean
    }

    /// Spatial dimensions of the run (2 or 3).
    pub fn dimensions(&self) -> u8 {
        self.dimensions
    }

    /// Wave-maker displacement and velocity along its normal at the current time (a flap's:
    /// those of its top).
    pub fn piston(&self) -> (f64, f64) {
        self.wavemaker.as_ref().map_or((0.0, 0.0), |(_, m)| {
            (m.displacement(self.state.time), m.velocity(self.state.time))
        })
    }

    /// A copy of the state for downstream stages.
    pub fn snapshot(&self) -> Snapshot {
        let (d, v) = self.piston();
        Snapshot {
            step: self.state.step,
            time: self.state.time,
            dt: self.state.dt,
            dt_limit: self.state.dt_limit,
            lost: self.state.lost,
            piston_displacement: d,
            piston_velocity: v,
            energy: self.state.energy,
            particles: self.p.clone(),
        }
    }

    fn sph_solid(&self) -> bool {
        self.cfg.boundary.model != BoundaryModel::Repulsive
    }

    /// Whether the continuity pass computes the XSPH, shifting and ∇·r sums.
    fn aux_on(&self) -> bool {
        self.cfg.xsph.is_some() || self.cfg.shifting.is_some() || self.cfg.tensile_control.is_some()
    }

    /// Advances one step, not past `t_end` (the last step is shortened to land on it), with
    /// the scene's integrator (see [`Integrator`]).
    pub fn step(&mut self, t_end: f64) -> StepInfo {
        let t0 = std::time::Instant::now();
        let (search0, inter0) = (self.profile.search, self.profile.interactions);
        let mut dt = self.state.dt;
        let mut capped = false;
        if self.state.time + dt > t_end {
            dt = (t_end - self.state.time).max(0.0);
            capped = true;
        }
        let lost = match self.cfg.integrator {
            Integrator::Leapfrog => self.step_leapfrog(dt, capped, t_end),
            Integrator::Symplectic | Integrator::PredictorCorrector => {
                self.step_midpoint(dt, capped, t_end)
            }
        };
        if !self.cfg.damping.is_empty() {
            // Kinetic energy the zones remove, summed in slot order (deterministic).
            let ke = |p: &Particles| -> f64 {
                (0..p.len())
                    .filter(|&i| p.kind[i].is_fluid())
                    .map(|i| 0.5 * p.mass[i] * p.vel[i].norm_squared())
                    .sum()
            };
            let before = ke(&self.p);
            damping::apply(
                &self.cfg.damping,
                &self.p.pos,
                &mut self.p.vel,
                |i| self.p.kind[i].is_fluid(),
                dt,
            );
            self.state.energy.damping_loss += before - ke(&self.p);
        }
        self.state.step += 1;
        let (next, limit) = self.next_dt();
        self.state.dt = next;
        self.state.dt_limit = if capped { DtLimit::Cap } else { limit };
        let pr = &mut self.profile;
        pr.steps += 1;
        pr.integration +=
            t0.elapsed().as_secs_f64() - (pr.search - search0) - (pr.interactions - inter0);
        StepInfo {
            dt,
            time: self.state.time,
            lost,
        }
    }

    /// Kick-drift-kick leapfrog in which density is advanced with the positions:
    /// v½ = vⁿ + ½dt·aⁿ; xⁿ⁺¹ = xⁿ + dt·(v½ + δv); ρⁿ⁺¹ = ρⁿ + dt·Dρ(xⁿ⁺¹, v½);
    /// aⁿ⁺¹ = a(xⁿ⁺¹, ρⁿ⁺¹, v½ + ½dt·aⁿ); vⁿ⁺¹ = v½ + ½dt·aⁿ⁺¹ (δv: XSPH and shifting).
    /// The acoustic (ρ ↔ v) coupling is then a leapfrog too, stable up to the CFL limit.
    fn step_leapfrog(&mut self, dt: f64, capped: bool, t_end: f64) -> u64 {
        let half = 0.5 * dt;
        let (acc, drift) = (&self.acc, &self.drift);
        let p = &mut self.p;
        p.vel
            .par_iter_mut()
            .zip(p.pos.par_iter_mut())
            .zip(p.kind.par_iter())
            .enumerate()
            .for_each(|(i, ((v, x), k))| {
                if k.is_fluid() {
                    *v += acc[i] * half;
                    *x += (*v + drift[i]) * dt;
                }
            });
        self.state.time = if capped { t_end } else { self.state.time + dt };
        self.move_piston(self.state.time);
        let lost = self.remove_escaped();
        let (pp, vp) = self.evaluate(dt, half);
        self.ledger_trapezoid(dt, pp, vp);
        let acc = &self.acc;
        let p = &mut self.p;
        p.vel
            .par_iter_mut()
            .zip(p.kind.par_iter())
            .enumerate()
            .for_each(|(i, (v, k))| {
                if k.is_fluid() {
                    *v += acc[i] * half;
                }
            });
        lost
    }

    /// The symplectic and predictor–corrector schemes (two evaluations per step): evaluate at
    /// the start of the step, predict to the half step, x½ = xⁿ + ½dt·vⁿ, v½ = vⁿ + ½dt·aⁿ,
    /// ρ½ = ρⁿ + ½dt·Dρⁿ, evaluate there, then vⁿ⁺¹ = vⁿ + dt·a½,
    /// xⁿ⁺¹ = xⁿ + dt·(vⁿ + vⁿ⁺¹)/2 + dt·δv, and
    /// - symplectic (DualSPHysics' `ComputeSymplecticCorr`): ρⁿ⁺¹ = ρⁿ(2−ε)/(2+ε) with
    ///   ε = −(Dρ½/ρ½)dt;
    /// - predictor–corrector (SPHysics): ρⁿ⁺¹ = ρⁿ + dt·Dρ½.
    ///
    /// Boundary densities follow the same density rule (floored at ρ0).
    fn step_midpoint(&mut self, dt: f64, capped: bool, t_end: f64) -> u64 {
        let half = 0.5 * dt;
        // Rates at the start of the step (a second evaluation per step: reusing the previous
        // midpoint's rates instead makes both schemes unstable to acoustic modes).
        if self.state.step > 0 {
            self.evaluate(0.0, 0.0);
        }
        let saved = self.saved.get_or_insert_with(Particles::default);
        saved.clone_from(&self.p);
        let rho0 = self.eos.rho0;
        let (acc, drho, drift) = (&self.acc, &self.drho, &self.drift);
        let p = &mut self.p;
        p.vel
            .par_iter_mut()
            .zip(p.pos.par_iter_mut())
            .zip(p.rho.par_iter_mut())
            .zip(p.kind.par_iter())
            .enumerate()
            .for_each(|(i, (((v, x), r), k))| {
                if k.is_fluid() {
                    *x += (*v + drift[i]) * half;
                    *v += acc[i] * half;
                    *r += drho[i] * half;
                } else if drho[i] != 0.0 {
                    *r = (*r + drho[i] * half).max(rho0);
                }
            });
        let t_half = self.state.time + half;
        self.move_piston(t_half);
        let (pp, vp) = self.evaluate(0.0, 0.0);
        // Midpoint rule for the ledger.
        let e = &mut self.state.energy;
        e.paddle_work += dt * pp;
        e.viscous_dissipation -= dt * vp;
        e.paddle_power = pp;
        e.dissipation_rate = -vp;
        let symplectic = self.cfg.integrator == Integrator::Symplectic;
        let saved = self.saved.as_ref().expect("saved above");
        let (acc, drho, drift) = (&self.acc, &self.drho, &self.drift);
        let eos = self.eos;
        let p = &mut self.p;
        p.vel
            .par_iter_mut()
            .zip(p.pos.par_iter_mut())
            .zip(p.rho.par_iter_mut())
            .zip(p.pressure.par_iter_mut())
            .zip(p.kind.par_iter())
            .enumerate()
            .for_each(|(i, ((((v, x), r), pr), k))| {
                let r_n = saved.rho[i];
                let new_rho = |r_half: f64| {
                    if symplectic {
                        let eps = -drho[i] / r_half * dt;
                        r_n * (2.0 - eps) / (2.0 + eps)
                    } else {
                        r_n + dt * drho[i]
                    }
                };
                if k.is_fluid() {
                    let v_n = saved.vel[i];
                    *v = v_n + acc[i] * dt;
                    *x = saved.pos[i] + (v_n + *v) * half + drift[i] * dt;
                    *r = new_rho(*r);
                    *pr = eos.pressure(*r);
                } else if drho[i] != 0.0 {
                    *r = new_rho(*r).max(rho0);
                    *pr = eos.pressure(*r);
                } else if *r != r_n {
                    *r = r_n;
                    *pr = eos.pressure(r_n);
                }
            });
        self.state.time = if capped { t_end } else { self.state.time + dt };
        self.move_piston(self.state.time);
        self.remove_escaped()
    }

    fn ledger_trapezoid(&mut self, dt: f64, paddle_power: f64, visc_power: f64) {
        let e = &mut self.state.energy;
        e.paddle_work += 0.5 * dt * (e.paddle_power + paddle_power);
        e.viscous_dissipation += 0.5 * dt * (e.dissipation_rate - visc_power);
        e.paddle_power = paddle_power;
        e.dissipation_rate = -visc_power;
    }

    /// Places the paddle particles by the wave-maker's motion law at time `t`, from their
    /// rest positions (one pose a step, applied to each particle).
    fn move_piston(&mut self, t: f64) {
        if let Some((n, m)) = &self.wavemaker {
            let pose = m.pose(t, *n);
            for (&i, base) in self.piston_slots.iter().zip(&self.piston_base) {
                (self.p.pos[i], self.p.vel[i]) = pose.place(*base);
            }
        }
    }

    /// Removes fluid particles outside the domain, with non-finite state or with a density
    /// outside `solver.density_range` (DualSPHysics' excluded particles).
    fn remove_escaped(&mut self) -> u64 {
        let domain = self.domain;
        let p = &self.p;
        let [lo, hi] = self.cfg.density_range.map(|f| f * self.eos.rho0);
        let escaped = |i: usize| {
            p.kind[i].is_fluid()
                && !(domain.contains(&p.pos[i])
                    && p.vel[i].iter().all(|c| c.is_finite())
                    && p.rho[i] >= lo
                    && p.rho[i] <= hi)
        };
        // Checked in parallel without allocating; the mask is built only when a particle left.
        if !(0..p.len()).into_par_iter().any(escaped) {
            return 0;
        }
        let keep: Vec<bool> = (0..p.len()).map(|i| !escaped(i)).collect();
        let removed = keep.iter().filter(|&&k| !k).count() as u64;
        self.p.retain(|i| keep[i]);
        let mut j = 0;
        for (i, &k) in keep.iter().enumerate() {
            if k {
                self.acc[j] = self.acc[i];
                self.drho[j] = self.drho[i];
                self.drift[j] = self.drift[i];
                j += 1;
            }
        }
        self.acc.truncate(j);
        self.drho.truncate(j);
        self.drift.truncate(j);
        self.state.lost += removed;
        removed
    }

    /// Starts boundary particles at the pressure of the fluid around them, extrapolated
    /// hydrostatically (Adami, Hu & Adams 2012, eq. 27 at rest), so a still scene starts in
    /// equilibrium instead of settling onto walls at ρ0.
    fn init_boundary_density(&mut self) {
        self.pack();
        let rho = with_kernel!(self.kernel, k => self.boundary_density(k));
        let eos = self.eos;
        for (s, &i) in self.grid.solid.order.iter().enumerate() {
            let i = i as usize;
            self.p.rho[i] = rho[s];
            self.p.pressure[i] = eos.pressure(rho[s]);
        }
    }

    fn boundary_density<K: Kernel>(&self, kernel: K) -> Vec<f64> {
        let (grid, fluid) = (&self.grid, &self.packed_fluid);
        let eos = self.eos;
        let g = self.cfg.gravity;
        let support2 = kernel.support().powi(2);
        let solid = &self.packed_solid;
        solid
            .pos
            .par_iter()
            .zip(solid.state.par_iter())
            .map(|(ap, a)| {
                let (mut num, mut den) = (0.0, 0.0);
                grid.for_each_range(&grid.fluid, grid.coords(ap), |lo, hi| {
                    for (bp, b) in fluid.pos[lo..hi].iter().zip(&fluid.state[lo..hi]) {
                        let r2 = (ap - bp).norm_squared();
                        if r2 < support2 {
                            let w = kernel.w(r2.sqrt());
                            let pb = b.p_over_rho2 * b.rho * b.rho;
                            num += (pb + b.rho * g * (bp.z - ap.z)) * w;
                            den += w;
                        }
                    }
                });
                if den > 0.0 {
                    eos.density((num / den).max(0.0))
                } else {
                    a.rho
                }
            })
            .collect()
    }

    /// Builds the cell lists and packs both kinds in cell order.
    fn pack(&mut self) {
        let kind = &self.p.kind;
        self.grid.build(&self.p.pos, |i| kind[i].is_fluid());
        let eos = self.eos;
        forces::pack(
            &self.grid.fluid,
            &self.p,
            move |r| eos.pressure(r),
            &mut self.packed_fluid,
        );
        forces::pack(
            &self.grid.solid,
            &self.p,
            move |r| eos.pressure(r),
            &mut self.packed_solid,
        );
    }

    /// The continuity pass with the scene's kernel, diffusion and boundary model.
    fn continuity(&mut self) -> u64 {
        with_kernel!(self.kernel, k => match self.diffusion {
            DiffusionImpl::None => self.continuity_kd(k, NoDiffusion),
            DiffusionImpl::Molteni(d) => self.continuity_kd(k, d),
            DiffusionImpl::Fourtakas(d) => self.continuity_kd(k, d),
        })
    }

    fn pass_in<K: Kernel>(&self, kernel: K) -> PassIn<'_, K> {
        PassIn {
            kernel,
            grid: &self.grid,
            fluid: &self.packed_fluid,
            solid: &self.packed_solid,
            r02: self.model.r0 * self.model.r0,
        }
    }

    fn continuity_kd<K: Kernel, D: Diffusion>(&mut self, kernel: K, d: D) -> u64 {
        let inp = PassIn {
            kernel,
            grid: &self.grid,
            fluid: &self.packed_fluid,
            solid: &self.packed_solid,
            r02: self.model.r0 * self.model.r0,
        };
        let aux_mode = if self.cfg.xsph.is_some() || self.cfg.shifting.is_some() {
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
            (true, _) => pass!(true, AUX_ALL),
            (false, AUX_NONE) => pass!(false, AUX_NONE),
            (false, AUX_DIV_R) => pass!(false, AUX_DIV_R),
            (false, _) => pass!(false, AUX_ALL),
        }
    }

    /// The momentum pass with the scene's kernel, viscosity and boundary model.
    fn momentum(&mut self) {
        with_kernel!(self.kernel, k => match self.viscosity {
            ViscosityImpl::Cleary(v) => self.momentum_kv(k, v),
            ViscosityImpl::Artificial(v) => self.momentum_kv(k, v),
            ViscosityImpl::Laminar(v) => self.momentum_kv(k, v),
        })
    }

    fn momentum_kv<K: Kernel, V: Viscosity>(&mut self, kernel: K, visc: V) {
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

    fn momentum_kvt<K: Kernel, V: Viscosity, T: Tensile>(&mut self, kernel: K, visc: V, t: T) {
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
            BoundaryModel::Dynamic => {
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
    /// viscous power (≤ 0) of this evaluation [W].
    fn evaluate(&mut self, dt: f64, half_dt: f64) -> (f64, f64) {
        let t0 = std::time::Instant::now();
        self.pack();
        let t1 = std::time::Instant::now();
        self.profile.search += (t1 - t0).as_secs_f64();
        let eos = self.eos;
        let nf = self.packed_fluid.len();
        self.rates.resize(nf, Rates::default());
        if self.aux_on() {
            self.aux.resize(nf, Aux::default());
        }
        self.drho_solid.resize(self.packed_solid.len(), 0.0);
        if self.cfg.neighbour_lists {
            self.lists
                .resize_with(nf.div_ceil(CHUNK), ListChunk::default);
        }
        let solid_pairs = self.continuity();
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
        if dt != 0.0 {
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
        self.momentum();
        self.profile.interactions += t1.elapsed().as_secs_f64();
        let mut pairs = 0u64;
        let (mut paddle_power, mut visc_power) = (0.0, 0.0);
        for (s, &i) in self.grid.fluid.order.iter().enumerate() {
            let (r, b) = (&self.rates[s], &self.packed_fluid.state[s]);
            let i = i as usize;
            self.acc[i] = r.acc;
            self.drho[i] = r.drho;
            self.p.rho[i] = b.rho;
            self.p.pressure[i] = eos.pressure(b.rho);
            pairs += u64::from(r.neighbours);
            paddle_power += b.mass * r.boundary_power;
            visc_power += b.mass * r.visc_power;
        }
        if self.sph_solid() {
            for (s, &i) in self.grid.solid.order.iter().enumerate() {
                let i = i as usize;
                let d = self.drho_solid[s];
                self.drho[i] = d;
                if d != 0.0 && dt != 0.0 {
                    self.p.rho[i] = self.packed_solid.state[s].rho;
                    self.p.pressure[i] = eos.pressure(self.p.rho[i]);
                }
            }
        }
        if self.aux_on() {
            self.update_drift();
        }
        self.pairs = pairs + solid_pairs;
        self.solid_pairs = solid_pairs;
        let fluid = self.grid.fluid.order.len();
        self.neighbours_mean = if fluid > 0 {
            pairs as f64 / fluid as f64
        } else {
            0.0
        };
        (paddle_power, visc_power)
    }

    /// Extra drift velocity of each fluid particle from XSPH (ε Σ ...) and shifting
    /// (−A h |v| ∇C, zero on the free surface where ∇·r is below the threshold).
    fn update_drift(&mut self) {
        if self.cfg.xsph.is_none() && self.cfg.shifting.is_none() {
            return; // only ∇·r was summed, for the tensile control: no drift
        }
        let eps = self.cfg.xsph.as_ref().map_or(0.0, |x| x.epsilon);
        let (a_shift, tfs) = self.cfg.shifting.as_ref().map_or((0.0, 0.0), |s| {
            let default = if self.dimensions == 2 { 1.5 } else { 2.75 };
            (s.coefficient, s.surface_threshold.unwrap_or(default))
        });
        let h = self.derived.h;
        let (order, aux, packed) = (&self.grid.fluid.order, &self.aux, &self.packed_fluid);
        let drift = &mut self.drift;
        for (s, &i) in order.iter().enumerate() {
            let x = &aux[s];
            let mut d = x.xsph * eps;
            if a_shift > 0.0 && x.div_r >= tfs {
                d -= x.grad_c * (a_shift * h * packed.state[s].vel.norm());
            }
            drift[i as usize] = d;
        }
    }

    /// The next time step and the condition that limits it.
    fn next_dt(&self) -> (f64, DtLimit) {
        let h = self.derived.h;
        let p = &self.p;
        let (vmax2, amax2) = (0..p.len())
            .into_par_iter()
            .with_min_len(1024)
            .map(|i| match p.kind[i] {
                Kind::Fluid => (p.vel[i].norm_squared(), self.acc[i].norm_squared()),
                Kind::Piston => (p.vel[i].norm_squared(), 0.0),
                Kind::Boundary => (0.0, 0.0),
            })
            .reduce(|| (0.0, 0.0), |a, b| (a.0.max(b.0), a.1.max(b.1)));
        let mut best = (
            self.cfg.cfl * h / (self.derived.sound_speed + vmax2.sqrt()),
            DtLimit::Cfl,
        );
        if amax2 > 0.0 {
            let dt_f = self.cfg.force_factor * (h / amax2.sqrt()).sqrt();
            if dt_f < best.0 {
                best = (dt_f, DtLimit::Force);
            }
        }
        let nu = match self.cfg.viscosity.model {
            // Artificial viscosity's effective ν = α h c_s/(2(d+2)).
            ViscosityModel::Artificial => {
                self.cfg.viscosity.alpha.unwrap_or(0.0) * h * self.derived.sound_speed
                    / (2.0 * (f64::from(self.dimensions) + 2.0))
            }
            _ => self.derived.mu / self.eos.rho0,
        };
        if nu > 0.0 {
            let dt_v = self.cfg.viscous_factor * h * h / nu;
            if dt_v < best.0 {
                best = (dt_v, DtLimit::Viscous);
            }
        }
        if let Some(cap) = self.cfg.max_dt {
            if cap < best.0 {
                best = (cap, DtLimit::Cap);
            }
        }
        best
    }
}

/// The per-slot rates of the last evaluation that a restart needs.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SlotRates {
    /// Accelerations [m/s²].
    pub acc: Vec<Vec3>,
    /// Density rates Dρ/dt [kg/m³/s].
    pub drho: Vec<f64>,
    /// Extra drift velocities (XSPH and shifting) [m/s].
    pub drift: Vec<Vec3>,
}
