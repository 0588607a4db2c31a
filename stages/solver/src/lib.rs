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

mod adami;
mod config;
pub mod damping;
mod effects;
mod eos;
mod forces;
mod grid;
mod kernel;
mod lanes;
pub mod limits;
mod shifting;
pub mod subdomain;

pub use config::{BoundaryConfig, Preset, SettleConfig, SolverConfig, ViscosityConfig};
pub use damping::{DampingConfig, DampingZone};
pub use effects::{
    BoundaryModel, DensityDiffusionConfig, DiffusionModel, EffectName, Integrator, KernelChoice,
    PairPrecision, ShiftingConfig, ShiftingForm, TensileControlConfig, ViscosityModel, XsphConfig,
};
pub use eos::Tait;
pub use grid::CellGrid;
pub use kernel::{CubicSpline, Kernel, WendlandC2};
pub use subdomain::{Comm, ExchangeStats, SingleRank, ThreadComm};

use forces::{
    Artificial, Aux, Cleary, Diffusion, Fourtakas, Laminar, ListChunk, Molteni, NoDiffusion,
    NoTensile, PackedSet, PairModel, PassIn, Rates, Scatter, Tensile, Tic, Viscosity, AUX_ALL,
    AUX_CLUMP, AUX_DIV_R, AUX_NONE, CHUNK,
};
use lanes::LaneSet;
use rayon::prelude::*;
use runup_particles::{Domain, Generated, Motion};
use runup_state::{DtLimit, EnergyLedger, Kind, Particles, Snapshot, Vec3};
use shifting::SunShift;
use subdomain::{Read, Record, Sub, Wire};

/// The lanes' sink on one rank: the rates straight into the slots (a macro, so only the
/// fields it names are borrowed).
macro_rules! slot_sink {
    ($s:ident, $momentum:expr) => {
        lanes::Slots::new(
            (&$s.grid.fluid.order, &$s.grid.solid.order),
            &mut $s.drho,
            &mut $s.acc,
            &$s.p.mass,
            &mut $s.powers,
            (&mut $s.recv, $momentum),
        )
    };
}

/// Whether the scene has XSPH or shifting (an extra drift velocity per particle).
fn drifts(cfg: &SolverConfig) -> bool {
    cfg.xsph.is_some() || cfg.shifting.is_some()
}

/// Slot `i`'s extra drift velocity (zero where the scene has no XSPH or shifting and
/// `drift` is empty).
#[inline(always)]
fn drift_at(drift: &[Vec3], i: usize) -> Vec3 {
    drift.get(i).copied().unwrap_or_else(Vec3::zeros)
}

/// Constants derived from the scene that the run reports (what `runup check` prints).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Derived {
    /// Smoothing length h \[m\].
    pub h: f64,
    /// Characteristic velocity V [m/s].
    pub velocity: f64,
    /// Speed of sound c_s [m/s].
    pub sound_speed: f64,
    /// Boundary repulsion strength D [m²/s²].
    pub strength: f64,
    /// Boundary repulsion radius r0 \[m\].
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
        v.push(format!(
            "shifting {} (A = {})",
            sh.form.name(),
            sh.coefficient()
        ));
    }
    if let Some(t) = &cfg.tensile_control {
        v.push(format!(
            "tensile control (∇·r ≥ {})",
            t.threshold(dimensions)
        ));
    }
    if cfg.pair_precision == PairPrecision::F32 {
        v.push("pair arithmetic in f32".into());
    }
    if let Some(st) = &cfg.settle {
        v.push(format!(
            "settling before t = 0 ({} s, κ = {:.4} 1/s)",
            st.time,
            st.rate()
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
    /// Cell lists: binning, counting sort, packing particles in cell order \[s\].
    pub search: f64,
    /// Pair loops: continuity and momentum passes (neighbour candidates, kernel maths) \[s\].
    pub interactions: f64,
    /// Everything else in a step: kicks, drift, wave-maker, escape check, dt \[s\].
    pub integration: f64,
}

/// What the settling run of `[solver.settle]` did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settled {
    /// Steps taken.
    pub steps: u64,
    /// Its simulated duration \[s\].
    pub time: f64,
    /// The damping rate κ [1/s].
    pub rate: f64,
    /// Largest fluid speed during it [m/s].
    pub peak_speed: f64,
    /// Largest fluid speed at its end, the speed the run starts with [m/s].
    pub final_speed: f64,
    /// Fluid particles lost by its end (removed: out of the domain or `density_range`).
    pub lost: u64,
}

/// What one step did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInfo {
    /// The step just taken \[s\].
    pub dt: f64,
    /// Time after the step \[s\].
    pub time: f64,
    /// Fluid particles removed during this step (left the domain, became non-finite or left
    /// `solver.density_range`).
    pub lost: u64,
}

/// State carried from one step to the next besides the particles (what a restart needs).
#[derive(Debug, Clone, PartialEq)]
pub struct IntegratorState {
    /// Simulated time \[s\].
    pub time: f64,
    /// Steps completed.
    pub step: u64,
    /// The next time step \[s\].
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

/// Cells per support radius of the neighbour grid for the f64 passes: cells of half the
/// support, so a particle's candidates fill 58% of the volume that support-sized cells scan
/// (measured on `runup bench --case dam_break_h13`, see README's Performance section).
const GRID_REACH: usize = 2;

/// The same for the f32 lanes on one rank (the symmetric passes): support-sized cells.
/// Their rows of three cells fill the lanes' blocks better than rows of five half-size
/// cells (about 11 particles) do, and the grid has an eighth of the cells: with eight-lane
/// blocks, 17% fewer instructions per fluid particle-step on `f32_dam_break_h13` and
/// `f32_paper`.
const LANES_REACH: usize = 1;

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
    acc: SlotAcc,
    /// Dρ/dt of every slot from the last evaluation (the symplectic and predictor–corrector
    /// integrators' predictor uses it).
    drho: Vec<f64>,
    /// Extra drift velocity of every slot from the last evaluation (XSPH + shifting).
    drift: Vec<Vec3>,
    wavemaker: Option<(Vec3, Motion)>,
    /// While settling (`[solver.settle]`): the wave-maker is held at its pose at t = 0.
    settling: bool,
    /// What the settling run did, if the scene asked for one.
    settled: Option<Settled>,
    /// The largest squared fluid or paddle speed of the last evaluation, over every rank.
    vmax2: f64,
    piston_slots: Vec<usize>,
    piston_base: Vec<Vec3>,
    /// The time the piston was last placed at (for its acceleration, `model = "adami"`).
    piston_time: f64,
    grid: CellGrid,
    packed_fluid: PackedSet,
    packed_solid: PackedSet,
    /// The boundary list's sort count when `packed_solid` was last packed whole, and the
    /// moving (piston) particles' places in it (see [`Solver::pack_f64`]).
    solid_packed_at: Option<(u64, Vec<u32>)>,
    /// `form = "sun"` shifting's drift by packed fluid slot (storage reused).
    sun_drift: Vec<Vec3>,
    /// The pair passes' rates by packed fluid place (the f64 passes, and the f32 lanes on
    /// several ranks; on one rank the lanes write the slots and `powers`).
    rates: Vec<Rates>,
    /// (boundary power, viscous power) by slab ([`lanes::Slabs`]), from the f32 lanes on
    /// one rank.
    powers: Vec<[f64; 2]>,
    /// The f32 lanes' second halves of the pairs by place, on one rank.
    recv: lanes::Recv,
    aux: Vec<Aux>,
    drho_solid: Vec<f64>,
    /// Neighbour lists by chunks of fluid particles (`solver.neighbour_lists`).
    lists: Vec<ListChunk>,
    /// The packed fluid and boundary particles in f32 lanes (`pair_precision = "f32"`).
    lanes: Option<Box<(LaneSet, LaneSet)>>,
    /// State at the start of a step (symplectic and predictor–corrector).
    saved: Option<Particles>,
    state: IntegratorState,
    neighbours_mean: f64,
    pairs: u64,
    solid_pairs: u64,
    profile: Profile,
    /// The ranks of the run and this rank's halo bookkeeping (one rank: no halo).
    sub: Sub,
    /// Whether each slot is owned by this rank (false: a halo copy of another rank's).
    own: Vec<bool>,
    /// Whether the slots hold halo copies now (between a redistribution and the next step).
    has_halo: bool,
    /// Fluid neighbour pairs and fluid particles this rank owned in the last evaluation.
    fluid_pairs_owned: (u64, u64),
}

/// A step's per-rank maxima and sums, combined over ranks (see [`Solver::reduce`]).
#[derive(Debug, Clone, Copy, Default)]
struct StepSums {
    vmax2: f64,
    amax2: f64,
    lost: u64,
    paddle_power: f64,
    visc_power: f64,
    ke_before: f64,
    ke_after: f64,
    pairs: u64,
    fluid: u64,
    solid: u64,
}

impl Solver {
    /// Sets up the solver on generated particles and evaluates the initial rates and dt.
    pub fn new(cfg: &SolverConfig, gen: Generated) -> Self {
        Self::new_on(cfg, gen, Box::new(SingleRank)).expect("one rank always sets up")
    }

    /// As [`Solver::new`], as one rank of `comm` (collective: every rank calls it with the same
    /// scene). Each rank keeps the particles of its rectangle (see [`subdomain`]). Refused
    /// with several ranks: the two-evaluation integrators (symplectic, predictor–corrector)
    /// and more ranks than fluid particles.
    pub fn new_on(cfg: &SolverConfig, gen: Generated, comm: Box<dyn Comm>) -> Result<Self, String> {
        let mut s = Self::build(cfg, gen, comm)?;
        let removed = s.remove_escaped();
        s.state.lost += removed;
        if s.sub.ranks() > 1 {
            s.localise()?;
        }
        if s.sph_solid() {
            s.init_boundary_density();
            // The halo copies take their owners' starting densities.
            s.drop_halo();
            s.redistribute();
        }
        let (pp, vp) = s.evaluate(0.0, 0.0);
        let sums = s.local_sums(0, (pp, vp), (0.0, 0.0));
        let g = s.reduce(sums);
        s.state.energy.paddle_power = g.paddle_power;
        s.state.energy.dissipation_rate = -g.visc_power;
        s.set_neighbours(&g);
        let (dt, limit) = s.dt_from(g.vmax2, g.amax2);
        s.vmax2 = g.vmax2;
        s.state.dt = dt;
        s.state.dt_limit = limit;
        if let Some(st) = s.cfg.settle.clone() {
            s.settle(st.time, st.rate());
        }
        Ok(s)
    }

    /// The damped settling run of `[solver.settle]` (collective: every rank takes the same
    /// steps): steps to `time` with the wave-maker held and each fluid velocity divided by
    /// 1 + dt·`rate` after each step, then starts the clock, the step count and the energy
    /// ledger from zero. Particles lost while settling stay counted as lost.
    fn settle(&mut self, time: f64, rate: f64) {
        self.settling = true;
        // The paddle is at rest, so the reduced largest speed is the fluid's.
        let mut peak = self.vmax2.sqrt();
        let mut last = peak;
        while self.state.time < time {
            let info = self.step(time);
            let f = 1.0 / (1.0 + info.dt * rate);
            let p = &mut self.p;
            p.vel
                .par_iter_mut()
                .zip(p.kind.par_iter())
                .for_each(|(v, k)| {
                    if k.is_fluid() {
                        *v *= f;
                    }
                });
            peak = peak.max(self.vmax2.sqrt());
            last = f * self.vmax2.sqrt();
        }
        self.settling = false;
        self.settled = Some(Settled {
            steps: self.state.step,
            time,
            rate,
            peak_speed: peak,
            final_speed: last,
            lost: self.state.lost,
        });
        let e = &mut self.state.energy;
        e.paddle_work = 0.0;
        e.viscous_dissipation = 0.0;
        e.damping_loss = 0.0;
        self.state.time = 0.0;
        self.state.step = 0;
        self.profile = Profile::default();
    }

    /// What the settling run of `[solver.settle]` did (`None` without one, or after a
    /// restart, whose checkpoint holds the settled state).
    pub fn settled(&self) -> Option<Settled> {
        self.settled
    }

    /// The solver's arrays in single-process slot order, before any rate is evaluated.
    fn build(cfg: &SolverConfig, gen: Generated, comm: Box<dyn Comm>) -> Result<Self, String> {
        if comm.size() > 1 && cfg.integrator != Integrator::Leapfrog {
            return Err(format!(
                "solver.integrator = {:?} runs on one rank only (it evaluates twice a step; \
                 the subdomain exchange is built for the leapfrog): use \"leapfrog\" or one rank",
                cfg.integrator
            ));
        }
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
            wall_viscosity: cfg.viscosity.boundary_factor,
        };
        // Boundary and piston first, fluid last (stable within each group).
        let mut p = gen.particles;
        let n = p.len();
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by_key(|&i| p.kind[i].is_fluid());
        // Collected from the order (exact capacities: pushing would leave up to 2× each).
        p = Particles {
            id: order.iter().map(|&i| p.id[i]).collect(),
            kind: order.iter().map(|&i| p.kind[i]).collect(),
            pos: order.iter().map(|&i| p.pos[i]).collect(),
            vel: order.iter().map(|&i| p.vel[i]).collect(),
            rho: order.iter().map(|&i| p.rho[i]).collect(),
            pressure: vec![0.0; n],
            mass: order.iter().map(|&i| p.mass[i]).collect(),
        };
        for i in 0..n {
            p.pressure[i] = eos.pressure(p.rho[i]);
        }
        let piston_slots: Vec<usize> = (0..n).filter(|&i| p.kind[i] == Kind::Piston).collect();
        let piston_base = piston_slots.iter().map(|&i| p.pos[i]).collect();
        let radius = (2.0 * h).max(derived.r0);
        // Support-sized cells for the symmetric passes only (f32 on one rank): the gather
        // passes (f64, or f32 on several ranks) keep what they were measured with.
        let reach = match cfg.pair_precision {
            PairPrecision::F32 if comm.size() == 1 => LANES_REACH,
            _ => GRID_REACH,
        };
        let grid = CellGrid::with_reach(gen.domain.min, gen.domain.max, radius, reach);
        let mut sub = Sub::new(comm, radius);
        if sub.ranks() > 1 {
            // Ranks order their slots by (kind, id): that must be the order of one process.
            let sorted =
                p.id.windows(2)
                    .zip(p.kind.windows(2))
                    .all(|(i, k)| (k[0].is_fluid(), i[0]) < (k[1].is_fluid(), i[1]));
            if !sorted {
                return Err(
                    "particle ids are not increasing within each kind (the generator's \
                            order): several ranks cannot reproduce the one-process order"
                        .into(),
                );
            }
            sub.piston_rest = piston_slots
                .iter()
                .zip(&piston_base)
                .map(|(&i, &b)| (p.id[i], b))
                .collect();
        }
        let own = vec![true; n];
        let s = Self {
            cfg: cfg.clone(),
            derived,
            eos,
            model,
            kernel,
            diffusion,
            viscosity,
            dimensions: dim,
            domain: gen.domain,
            acc: SlotAcc::zeros(&p.kind),
            drho: vec![0.0; n],
            // Only XSPH and shifting drift particles: without them the array stays empty.
            drift: if drifts(cfg) {
                vec![Vec3::zeros(); n]
            } else {
                Vec::new()
            },
            p,
            wavemaker: gen.wavemaker.map(|w| (w.normal, w.motion)),
            settling: false,
            settled: None,
            vmax2: 0.0,
            piston_slots,
            piston_base,
            piston_time: 0.0,
            grid,
            packed_fluid: PackedSet::default(),
            packed_solid: PackedSet::default(),
            solid_packed_at: None,
            sun_drift: Vec::new(),
            rates: Vec::new(),
            powers: Vec::new(),
            recv: lanes::Recv::default(),
            aux: Vec::new(),
            drho_solid: Vec::new(),
            lists: Vec::new(),
            lanes: (cfg.pair_precision == PairPrecision::F32).then(Box::default),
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
            sub,
            own,
            has_halo: false,
            fluid_pairs_owned: (0, 0),
        };
        Ok(s)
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
        Self::restore_on(cfg, gen, particles, rates, state, Box::new(SingleRank))
    }

    /// As [`Solver::restore`], as one rank of `comm` (collective). The checkpoint holds the
    /// whole run's particles; each rank keeps those of its rectangle, cut afresh, so a run may
    /// restart on another number of ranks.
    pub fn restore_on(
        cfg: &SolverConfig,
        gen: Generated,
        particles: Particles,
        rates: SlotRates,
        state: IntegratorState,
        comm: Box<dyn Comm>,
    ) -> Result<Self, String> {
        let mut s = Self::build(cfg, gen, comm)?;
        s.remove_escaped();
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
        s.own = vec![true; particles.len()];
        s.p = particles;
        s.acc = SlotAcc::from_vec(rates.acc, &s.p.kind);
        s.drho = rates.drho;
        if s.drifts() {
            s.drift = rates.drift;
        }
        s.state = state;
        s.piston_time = s.state.time;
        if s.sub.ranks() > 1 {
            s.localise()?;
        }
        Ok(s)
    }

    /// The bytes the solver's per-particle arrays hold on the heap now: the particles, the
    /// rates, the cell lists, the packed copies or f32 lanes, the neighbour lists and the
    /// integrator's saved state (what `runup check` reports; `runup bench` measures the
    /// whole process's resident memory).
    pub fn resident_bytes(&self) -> usize {
        let lanes = self
            .lanes
            .as_deref()
            .map_or(0, |(f, s)| f.heap_bytes() + s.heap_bytes());
        self.p.heap_bytes()
            + self.acc.heap_bytes()
            + self.drho.heap_bytes()
            + self.drift.heap_bytes()
            + self.grid.heap_bytes()
            + self.packed_fluid.heap_bytes()
            + self.packed_solid.heap_bytes()
            + self.sun_drift.heap_bytes()
            + self.rates.heap_bytes()
            + self.powers.heap_bytes()
            + self.recv.heap_bytes()
            + self.aux.heap_bytes()
            + self.drho_solid.heap_bytes()
            + self.lists.iter().map(HeapBytes::heap_bytes).sum::<usize>()
            + lanes
            + self.saved.as_ref().map_or(0, HeapBytes::heap_bytes)
            + self.own.heap_bytes()
    }

    /// Accelerations from the last evaluation (what a checkpoint stores besides the particles).
    pub fn accelerations(&self) -> &SlotAcc {
        &self.acc
    }

    /// Per-slot rates of the last evaluation (what a checkpoint stores besides the particles).
    pub fn slot_rates(&self) -> SlotRates {
        SlotRates {
            acc: self.acc.to_vec(),
            drho: self.drho.clone(),
            drift: if self.drift.is_empty() {
                vec![Vec3::zeros(); self.p.len()]
            } else {
                self.drift.clone()
            },
        }
    }

    /// Derived constants (h, V, c_s, D, r0).
    pub fn derived(&self) -> Derived {
        self.derived
    }

    /// The particles of this rank's slots: all of them with one rank; with several, the owned
    /// ones and the halo copies (the whole run: [`Solver::gather`]).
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

    /// A copy of the state for downstream stages (of this rank's slots: with several ranks,
    /// see [`Solver::gather_snapshot`]).
    pub fn snapshot(&self) -> Snapshot {
        self.snapshot_of(self.p.clone())
    }

    fn snapshot_of(&self, particles: Particles) -> Snapshot {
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
            particles,
        }
    }

    fn sph_solid(&self) -> bool {
        self.cfg.boundary.model != BoundaryModel::Repulsive
    }

    /// Whether boundary densities are extrapolated from the fluid (`model = "adami"`).
    fn adami(&self) -> bool {
        self.cfg.boundary.model == BoundaryModel::Adami
    }

    /// The extrapolated wall's densities by boundary place ([`adami`]), from the fluid by
    /// place as `fluid` gives it; with `inertia`, the paddle's acceleration in the head.
    fn wall_densities(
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

    /// The acceleration of each piston particle (by `piston_slots`) at the time it was last
    /// placed, by central differences of its velocity (zero while settling).
    fn piston_accelerations(&self) -> Vec<Vec3> {
        let n = self.piston_slots.len();
        let Some((normal, m)) = self.wavemaker.as_ref().filter(|_| !self.settling) else {
            return vec![Vec3::zeros(); n];
        };
        let (t, e) = (self.piston_time, 1e-4);
        let (ahead, behind) = (m.pose(t + e, *normal), m.pose((t - e).max(0.0), *normal));
        let span = t + e - (t - e).max(0.0);
        self.piston_base
            .iter()
            .map(|b| (ahead.place(*b).1 - behind.place(*b).1) / span)
            .collect()
    }

    /// Whether XSPH or shifting drift the particles (else `drift` is empty).
    fn drifts(&self) -> bool {
        drifts(&self.cfg)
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
        let (lost, ledger) = match self.cfg.integrator {
            Integrator::Leapfrog => {
                let (lost, pp, vp) = self.step_leapfrog(dt, capped, t_end);
                (lost, Some((pp, vp)))
            }
            Integrator::Symplectic | Integrator::PredictorCorrector => {
                (self.step_midpoint(dt, capped, t_end), None)
            }
        };
        let mut ke = (0.0, 0.0);
        if !self.cfg.damping.is_empty() {
            // Kinetic energy the zones remove, summed in slot order (deterministic).
            let ke_of = |p: &Particles, own: &[bool]| -> f64 {
                (0..p.len())
                    .filter(|&i| p.kind[i].is_fluid() && own[i])
                    .map(|i| 0.5 * p.mass[i] * p.vel[i].norm_squared())
                    .sum()
            };
            let before = ke_of(&self.p, &self.own);
            damping::apply(
                &self.cfg.damping,
                &self.p.pos,
                &mut self.p.vel,
                |i| self.p.kind[i].is_fluid(),
                dt,
            );
            ke = (before, ke_of(&self.p, &self.own));
        }
        self.state.step += 1;
        let sums = self.local_sums(lost, ledger.unwrap_or((0.0, 0.0)), ke);
        let g = self.reduce(sums);
        self.state.lost += g.lost;
        if ledger.is_some() {
            self.ledger_trapezoid(dt, g.paddle_power, g.visc_power);
        }
        if !self.cfg.damping.is_empty() {
            self.state.energy.damping_loss += g.ke_before - g.ke_after;
        }
        if self.sub.ranks() > 1 {
            self.set_neighbours(&g);
        }
        let (next, limit) = self.dt_from(g.vmax2, g.amax2);
        self.vmax2 = g.vmax2;
        self.state.dt = next;
        self.state.dt_limit = if capped { DtLimit::Cap } else { limit };
        let pr = &mut self.profile;
        pr.steps += 1;
        pr.integration +=
            t0.elapsed().as_secs_f64() - (pr.search - search0) - (pr.interactions - inter0);
        StepInfo {
            dt,
            time: self.state.time,
            lost: g.lost,
        }
    }

    /// Kick-drift-kick leapfrog in which density is advanced with the positions:
    /// v½ = vⁿ + ½dt·aⁿ; xⁿ⁺¹ = xⁿ + dt·(v½ + δv); ρⁿ⁺¹ = ρⁿ + dt·Dρ(xⁿ⁺¹, v½);
    /// aⁿ⁺¹ = a(xⁿ⁺¹, ρⁿ⁺¹, v½ + ½dt·aⁿ); vⁿ⁺¹ = v½ + ½dt·aⁿ⁺¹ (δv: XSPH and shifting).
    /// The acoustic (ρ ↔ v) coupling is then a leapfrog too, stable up to the CFL limit.
    fn step_leapfrog(&mut self, dt: f64, capped: bool, t_end: f64) -> (u64, f64, f64) {
        let half = 0.5 * dt;
        self.drop_halo();
        let (acc, drift) = (&self.acc, &self.drift);
        let (domain, range) = (self.domain, self.density_bounds());
        let p = &mut self.p;
        // The kick and drift, and in the same pass over the fluid whether one is now
        // excluded (the check of `remove_escaped`: the piston moves no fluid, and ρ is as is).
        let any_excluded = p
            .vel
            .par_iter_mut()
            .zip(p.pos.par_iter_mut())
            .zip(p.kind.par_iter().zip(p.rho.par_iter()))
            .enumerate()
            .map(|(i, ((v, x), (k, &rho)))| {
                if k.is_fluid() {
                    *v += acc[i] * half;
                    *x += (*v + drift_at(drift, i)) * dt;
                    Self::excluded(&domain, range, x, v, rho)
                } else {
                    false
                }
            })
            .reduce(|| false, |a, b| a || b);
        self.state.time = if capped { t_end } else { self.state.time + dt };
        self.move_piston(self.state.time);
        let lost = if any_excluded {
            self.remove_marked()
        } else {
            0
        };
        self.redistribute();
        let (pp, vp) = self.evaluate(dt, half);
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
        (lost, pp, vp)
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
                    *x += (*v + drift_at(drift, i)) * half;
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
                    *x = saved.pos[i] + (v_n + *v) * half + drift_at(drift, i) * dt;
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
        self.piston_time = t;
        if let Some((n, m)) = &self.wavemaker {
            let pose = m.pose(if self.settling { 0.0 } else { t }, *n);
            for (&i, base) in self.piston_slots.iter().zip(&self.piston_base) {
                (self.p.pos[i], self.p.vel[i]) = pose.place(*base);
                if self.settling {
                    self.p.vel[i] = Vec3::zeros();
                }
            }
        }
    }

    /// Whether a fluid particle at `x` with velocity `v` and density `rho` is excluded:
    /// outside `domain`, non-finite velocity, or density outside `range` \[kg/m³\].
    #[inline(always)]
    fn excluded(domain: &Domain, range: [f64; 2], x: &Vec3, v: &Vec3, rho: f64) -> bool {
        !(domain.contains(x)
            && v.iter().all(|c| c.is_finite())
            && rho >= range[0]
            && rho <= range[1])
    }

    /// Whether slot `i` of `p` holds an excluded fluid particle ([`Solver::excluded`]; `range`
    /// from [`Solver::density_bounds`]).
    fn slot_excluded(p: &Particles, domain: &Domain, range: [f64; 2], i: usize) -> bool {
        p.kind[i].is_fluid() && Self::excluded(domain, range, &p.pos[i], &p.vel[i], p.rho[i])
    }

    /// The density range of `solver.density_range` in kg/m³.
    fn density_bounds(&self) -> [f64; 2] {
        self.cfg.density_range.map(|f| f * self.eos.rho0)
    }

    /// Removes fluid particles outside the domain, with non-finite state or with a density
    /// outside `solver.density_range` (DualSPHysics' excluded particles).
    fn remove_escaped(&mut self) -> u64 {
        let (p, domain, range) = (&self.p, &self.domain, self.density_bounds());
        // Checked in parallel without allocating; the mask is built only when a particle left.
        let any = (0..p.len())
            .into_par_iter()
            .any(|i| Self::slot_excluded(p, domain, range, i));
        if any {
            self.remove_marked()
        } else {
            0
        }
    }

    /// Removes the fluid particles [`Solver::excluded`] marks (after a check found one).
    fn remove_marked(&mut self) -> u64 {
        let (p, domain, range) = (&self.p, &self.domain, self.density_bounds());
        let keep: Vec<bool> = (0..p.len())
            .map(|i| !Self::slot_excluded(p, domain, range, i))
            .collect();
        let removed = keep.iter().filter(|&&k| !k).count() as u64;
        self.retain_slots(&keep);
        removed
    }

    /// Keeps the slots marked in `keep` (in order) in every per-slot array.
    fn retain_slots(&mut self, keep: &[bool]) {
        self.p.retain(|i| keep[i]);
        self.acc.retain(keep, &self.p.kind);
        let mut j = 0;
        for (i, &k) in keep.iter().enumerate() {
            if k {
                self.drho[j] = self.drho[i];
                if !self.drift.is_empty() {
                    self.drift[j] = self.drift[i];
                }
                self.own[j] = self.own[i];
                j += 1;
            }
        }
        self.drho.truncate(j);
        if !self.drift.is_empty() {
            self.drift.truncate(j);
        }
        self.own.truncate(j);
    }

    /// Starts boundary particles at the pressure of the fluid around them, extrapolated
    /// hydrostatically (Adami, Hu & Adams 2012, eq. 27 at rest), so a still scene starts in
    /// equilibrium instead of settling onto walls at ρ0.
    fn init_boundary_density(&mut self) {
        self.pack_f64();
        let f = &self.packed_fluid;
        let rho = self.wall_densities(|k| packed_state(f, k), false);
        // The packed boundary set now lags the slots' densities: the next pack is whole.
        self.solid_packed_at = None;
        let eos = self.eos;
        for (s, &i) in self.grid.solid.order.iter().enumerate() {
            let i = i as usize;
            self.p.rho[i] = rho[s];
            self.p.pressure[i] = eos.pressure(rho[s]);
        }
        if self.lanes_direct() {
            // The f32 passes pack from the particle arrays from now on.
            self.packed_fluid = PackedSet::default();
            self.packed_solid = PackedSet::default();
        }
    }

    /// Whether the f32 lanes are packed straight from the particle arrays, without the
    /// packed f64 sets (one rank: the halo exchange of several ranks works on those).
    fn lanes_direct(&self) -> bool {
        self.lanes.is_some() && self.sub.ranks() == 1
    }

    /// Builds the cell lists and packs both kinds in cell order: the f32 lanes straight from
    /// the particle arrays ([`Solver::lanes_direct`]), else the packed f64 sets (and the lanes
    /// from them).
    fn pack(&mut self) {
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
    fn pack_f64(&mut self) {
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

    /// The continuity pass on f32 lanes with the scene's kernel, diffusion and boundary
    /// model.
    fn continuity_lanes(&mut self) -> (u64, u64) {
        let Some(l) = self.lanes.as_deref() else {
            unreachable!("lane passes without lanes")
        };
        let rho0 = self.eos.rho0;
        let direct = self.sub.ranks() == 1;
        macro_rules! go {
            ($k:expr) => {{
                let inp = lanes::LaneIn::new($k, &self.grid, l, self.eos.rho0, self.model.r0);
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
                            DiffusionImpl::None => $pass!(lanes::NoDiffV, $out, $solid),
                            DiffusionImpl::Molteni(d) => {
                                $pass!(lanes::DeltaV::molteni(&d, rho0), $out, $solid)
                            }
                            DiffusionImpl::Fourtakas(d) => {
                                $pass!(lanes::DeltaV::fourtakas(&d, rho0), $out, $solid)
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
            KernelImpl::Cubic(k) => go!(lanes::CubicV::of(&k)),
            KernelImpl::Wendland(k) => go!(lanes::WendlandV::of(&k)),
        }
    }

    /// The momentum pass on f32 lanes with the scene's kernel, viscosity and boundary model.
    fn momentum_lanes(&mut self) {
        let Some(l) = self.lanes.as_deref() else {
            unreachable!("lane passes without lanes")
        };
        let model = self.model;
        let model = &model;
        let direct = self.sub.ranks() == 1;
        macro_rules! go {
            ($k:expr) => {{
                let inp = lanes::LaneIn::new($k, &self.grid, l, self.eos.rho0, self.model.r0);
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
                            ViscosityImpl::Cleary(v) => $pass!(lanes::ClearyV::of(&v), $out),
                            ViscosityImpl::Artificial(v) => {
                                $pass!(lanes::ArtificialV::of(&v), $out)
                            }
                            ViscosityImpl::Laminar(v) => $pass!(lanes::LaminarV::of(&v), $out),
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
            KernelImpl::Cubic(k) => go!(lanes::CubicV::of(&k)),
            KernelImpl::Wendland(k) => go!(lanes::WendlandV::of(&k)),
        }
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
            clump: self.clump().unwrap_or_default(),
        }
    }

    /// Whether `form = "sun"` shifting is on.
    fn sun_shift(&self) -> bool {
        self.cfg
            .shifting
            .as_ref()
            .is_some_and(|s| s.form == ShiftingForm::Sun)
    }

    /// δ+-SPH's anti-clumping R and W(dp), where `form = "sun"` shifting with R > 0 is on.
    fn clump(&self) -> Option<[f64; 2]> {
        let r = self.cfg.shifting.as_ref()?.anti_clumping();
        (self.sun_shift() && r > 0.0).then(|| {
            let dp = self.derived.h / self.cfg.h_over_dp;
            [r, with_kernel!(self.kernel, k => k.w(dp))]
        })
    }

    fn continuity_kd<K: Kernel, D: Diffusion>(&mut self, kernel: K, d: D) -> u64 {
        let inp = PassIn {
            kernel,
            grid: &self.grid,
            fluid: &self.packed_fluid,
            solid: &self.packed_solid,
            r02: self.model.r0 * self.model.r0,
            clump: self.clump().unwrap_or_default(),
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
    /// viscous power (≤ 0) of this evaluation \[W\].
    fn evaluate(&mut self, dt: f64, half_dt: f64) -> (f64, f64) {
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
            self.powers.resize(slabs, [0.0; 2]);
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
        if direct {
            let sph_solid = self.sph_solid();
            // The extrapolated wall reads the fluid's new densities, ρ + dt·Dρ/Dt.
            let walls = self.adami().then(|| {
                let (p, d, order) = (&self.p, &self.drho, &self.grid.fluid.order);
                self.wall_densities(
                    |k| {
                        let i = order[k] as usize;
                        let r = p.rho[i] + dt * d[i];
                        (p.pos[i], r, eos.pressure(r))
                    },
                    true,
                )
            });
            // The same new densities and predicted velocities as below, into the lanes.
            let l = self.lanes.as_deref_mut().expect("lanes_direct");
            let (grid, p, acc) = (&self.grid, &self.p, &self.acc);
            let pressure = move |r| eos.pressure(r);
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
            if let Some(rho) = walls {
                let p = &mut self.p;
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
                let p = &mut self.p;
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

    /// The new densities (and pressures) and the predicted velocities into the packed f64
    /// state after the continuity pass, then the momentum pass.
    fn advance_packed(&mut self, dt: f64, half_dt: f64) {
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
    /// state; the pair counts and the powers. Returns the paddle power and the viscous power
    /// (≤ 0) \[W\].
    fn write_back(&mut self, dt: f64, solid_pairs: u64) -> (f64, f64) {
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
                visc_power += mass * r.visc_power;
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
        (paddle_power, visc_power)
    }

    /// Keeps the evaluation's pair counts: fluid pairs of the `owned` fluid particles, and
    /// (boundary, fluid) pairs.
    fn count_pairs(&mut self, pairs: u64, owned: u64, solid_pairs: u64) {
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
    fn write_back_slots(&mut self, dt: f64, fluid_pairs: u64, solid_pairs: u64) -> (f64, f64) {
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
            visc_power += w[1];
        }
        // The boundary densities went into the slots with their lanes (`finish_solid`).
        self.count_pairs(fluid_pairs, order.len() as u64, solid_pairs);
        (paddle_power, visc_power)
    }

    /// Extra drift velocity of each fluid particle from XSPH (ε Σ ...) and shifting
    /// ([`ShiftingConfig`]: Skillen's −A h |v| ∇C or δ+-SPH's −A h V ∇C, none on the free
    /// surface where ∇·r is below the threshold).
    fn update_drift(&mut self) {
        if self.cfg.xsph.is_none() && self.cfg.shifting.is_none() {
            return; // only ∇·r was summed, for the tensile control: no drift
        }
        let eps = self.cfg.xsph.as_ref().map_or(0.0, |x| x.epsilon);
        if let Some(sh) = self
            .cfg
            .shifting
            .as_ref()
            .filter(|s| s.form == ShiftingForm::Sun)
        {
            let sun = SunShift {
                speed: sh.coefficient() * self.derived.h * self.derived.velocity,
                surface: sh.surface(self.dimensions),
                region: sh.region(self.dimensions),
                // The acoustic condition keeps every step below cfl·h/c_s, so this bound
                // on δv keeps the shift a step below max_step·h whatever limits the step.
                max_speed: sh.max_step() * self.derived.sound_speed / self.cfg.cfl,
                support2: (2.0 * self.derived.h).powi(2),
            };
            let mut d = std::mem::take(&mut self.sun_drift);
            sun.drift(&self.grid, &self.packed_fluid, &self.aux, &mut d);
            for ((&i, x), d) in self.grid.fluid.order.iter().zip(&self.aux).zip(&d) {
                self.drift[i as usize] = x.xsph * eps + d;
            }
            self.sun_drift = d;
            return;
        }
        let (a_shift, tfs) = self.cfg.shifting.as_ref().map_or((0.0, 0.0), |s| {
            (s.coefficient(), s.surface(self.dimensions))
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

    /// This rank's maxima and sums of a step.
    fn local_sums(&self, lost: u64, ledger: (f64, f64), ke: (f64, f64)) -> StepSums {
        let (vmax2, amax2) = self.local_maxima();
        StepSums {
            vmax2,
            amax2,
            lost,
            paddle_power: ledger.0,
            visc_power: ledger.1,
            ke_before: ke.0,
            ke_after: ke.1,
            pairs: self.fluid_pairs_owned.0,
            fluid: self.fluid_pairs_owned.1,
            solid: if self.sub.ranks() > 1 {
                (0..self.p.len())
                    .filter(|&i| self.own[i] && !self.p.kind[i].is_fluid())
                    .count() as u64
            } else {
                0
            },
        }
    }

    /// Combines the ranks' step sums in rank order (maxima exactly; floating sums agree with
    /// one process to rounding). One rank: the sums as they are. Also decides, on every rank
    /// alike, whether the rectangles are rebalanced at the next redistribution.
    fn reduce(&mut self, s: StepSums) -> StepSums {
        if self.sub.ranks() == 1 {
            return s;
        }
        let v = [
            s.vmax2,
            s.amax2,
            s.lost as f64,
            s.paddle_power,
            s.visc_power,
            s.ke_before,
            s.ke_after,
            s.pairs as f64,
            s.fluid as f64,
            s.solid as f64,
        ];
        let all = self.sub.gather_f64(&v);
        let mut g = StepSums {
            vmax2: all[0][0],
            amax2: all[0][1],
            lost: all[0][2] as u64,
            paddle_power: all[0][3],
            visc_power: all[0][4],
            ke_before: all[0][5],
            ke_after: all[0][6],
            pairs: all[0][7] as u64,
            fluid: all[0][8] as u64,
            solid: all[0][9] as u64,
        };
        for r in &all[1..] {
            g.vmax2 = g.vmax2.max(r[0]);
            g.amax2 = g.amax2.max(r[1]);
            g.lost += r[2] as u64;
            g.paddle_power += r[3];
            g.visc_power += r[4];
            g.ke_before += r[5];
            g.ke_after += r[6];
            g.pairs += r[7] as u64;
            g.fluid += r[8] as u64;
            g.solid += r[9] as u64;
        }
        let w = self.sub.solid_weight;
        let counts: Vec<f64> = all.iter().map(|r| r[8] + w * r[9]).collect();
        let mean = counts.iter().sum::<f64>() / counts.len() as f64;
        let max = counts.iter().copied().fold(0.0, f64::max);
        self.sub.rebalance_due =
            mean > 0.0 && (max > self.sub.rebalance_at * mean || self.sub.rebalance_at < 1.0);
        self.sub.stats.steps += 1;
        (self.sub.stats.owned_fluid, self.sub.stats.owned_solid) = (s.fluid, s.solid);
        g
    }

    /// Mean neighbours per fluid particle over all ranks.
    fn set_neighbours(&mut self, g: &StepSums) {
        self.neighbours_mean = if g.fluid > 0 {
            g.pairs as f64 / g.fluid as f64
        } else {
            0.0
        };
    }

    /// Number of ranks of the run.
    pub fn ranks(&self) -> usize {
        self.sub.ranks()
    }

    /// This rank's number.
    pub fn rank(&self) -> usize {
        self.sub.rank()
    }

    /// This rank's exchange counters.
    pub fn exchange_stats(&self) -> ExchangeStats {
        self.sub.stats
    }

    /// Rebalance the rectangles when a rank owns more than `ratio` × the mean fluid count
    /// (default 1.2; below 1: at every step, which tests use). Collective setting: give every
    /// rank the same.
    pub fn set_rebalance_threshold(&mut self, ratio: f64) {
        self.sub.rebalance_at = ratio.max(0.0);
    }

    /// Sends `bytes` from rank 0 to every rank and returns them (collective; one rank: the
    /// bytes back). The pipeline uses it to tell the other ranks what to do next.
    pub fn broadcast(&mut self, bytes: Vec<u8>) -> Vec<u8> {
        if self.sub.ranks() == 1 {
            return bytes;
        }
        let t = std::time::Instant::now();
        let r = subdomain::broadcast(&mut *self.sub.comm, bytes);
        self.sub.stats.exchange_s += t.elapsed().as_secs_f64();
        r
    }

    /// The whole run's particles and per-slot rates in one-process slot order, on rank 0
    /// (collective; the other ranks get None). One rank: a copy of its arrays.
    pub fn gather(&mut self) -> Option<(Particles, SlotRates)> {
        if self.sub.ranks() == 1 {
            return Some((self.p.clone(), self.slot_rates()));
        }
        let mut w = Wire::default();
        for i in (0..self.p.len()).filter(|&i| self.own[i]) {
            Record::of(&self.p, &self.acc, &self.drho, &self.drift, i).put(&mut w, true);
        }
        let mut out = vec![Vec::new(); self.sub.ranks()];
        out[0] = w.0;
        let got = self.sub.exchange(out);
        if self.sub.rank() != 0 {
            return None;
        }
        let mut recs = Vec::new();
        for b in &got {
            let mut r = Read::new(b);
            while !r.done() {
                recs.push(Record::get(&mut r, true));
            }
        }
        recs.sort_unstable_by_key(Record::key);
        let (slots, _) = subdomain::merge(&[(&recs, true)]);
        let rates = SlotRates {
            acc: slots.acc,
            drho: slots.drho,
            drift: slots.drift,
        };
        Some((slots.p, rates))
    }

    /// The global id census (collective): on rank 0, the number of particles the ranks own
    /// and whether each is owned by exactly one rank; None on the other ranks.
    pub fn census(&mut self) -> Option<(u64, bool)> {
        let mut w = Wire::default();
        for i in (0..self.p.len()).filter(|&i| self.own[i]) {
            w.u32(self.p.id[i]);
            w.kind(self.p.kind[i]);
        }
        let mut out = vec![Vec::new(); self.sub.ranks()];
        out[0] = w.0;
        let got = self.sub.exchange(out);
        if self.sub.rank() != 0 {
            return None;
        }
        let mut ids = Vec::new();
        for b in &got {
            let mut r = Read::new(b);
            while !r.done() {
                let id = r.u32();
                ids.push((r.kind().is_fluid(), id));
            }
        }
        let n = ids.len();
        ids.sort_unstable();
        ids.dedup();
        Some((n as u64, ids.len() == n))
    }

    /// As [`Solver::snapshot`], of the whole run, on rank 0 (collective; None elsewhere).
    pub fn gather_snapshot(&mut self) -> Option<Snapshot> {
        if self.sub.ranks() == 1 {
            return Some(self.snapshot());
        }
        let (p, _) = self.gather()?;
        let mut snap = self.snapshot_of(Particles::default());
        snap.particles = p;
        Some(snap)
    }

    /// Keeps, of the whole run's particles (every rank holds them all), those of this rank's
    /// rectangle, then builds the halo. Collective.
    fn localise(&mut self) -> Result<(), String> {
        let pts = self.weighted_points();
        let d = runup_decomp::decompose_points(&pts, self.sub.ranks(), self.sub.radius)
            .map_err(|e| e.to_string())?;
        let me = self.sub.rank();
        let keep: Vec<bool> = self
            .p
            .pos
            .iter()
            .map(|q| d.owner_of(q.x, q.y) == me)
            .collect();
        self.retain_slots(&keep);
        self.sub.decomp = Some(d);
        self.reindex_pistons();
        self.redistribute();
        Ok(())
    }

    /// The horizontal position and balancing weight of every slot (fluid 1, boundary and
    /// piston [`subdomain::SOLID_WEIGHT`]).
    fn weighted_points(&self) -> Vec<([f64; 2], f64)> {
        let w = self.sub.solid_weight;
        (0..self.p.len())
            .map(|i| {
                let q = self.p.pos[i];
                ([q.x, q.y], if self.p.kind[i].is_fluid() { 1.0 } else { w })
            })
            .collect()
    }

    /// Drops the halo copies (the slots then hold only owned particles).
    fn drop_halo(&mut self) {
        if !self.has_halo {
            return;
        }
        let keep = std::mem::take(&mut self.own);
        self.own = keep.clone();
        self.retain_slots(&keep);
        self.has_halo = false;
        self.reindex_pistons();
    }

    /// The owned paddle particles' slots and rest positions (after the slots changed).
    fn reindex_pistons(&mut self) {
        if self.sub.ranks() == 1 {
            return;
        }
        self.piston_slots.clear();
        self.piston_base.clear();
        for i in 0..self.p.len() {
            if self.p.kind[i] == Kind::Piston && self.own[i] {
                let id = self.p.id[i];
                let k = self
                    .sub
                    .piston_rest
                    .binary_search_by_key(&id, |&(j, _)| j)
                    .expect("every paddle particle has a rest position");
                self.piston_slots.push(i);
                self.piston_base.push(self.sub.piston_rest[k].1);
            }
        }
    }

    /// Rebalances the rectangles if due, sends particles that left this rank's rectangle to
    /// their owners, then copies every owned particle within the support of another
    /// rectangle there (the halo). Collective; the slots must hold only owned particles. One
    /// rank: nothing to do.
    fn redistribute(&mut self) {
        let n = self.sub.ranks();
        if n == 1 {
            return;
        }
        let me = self.sub.rank();
        if self.sub.rebalance_due {
            let mut w = Wire::default();
            for ([x, y], wt) in self.weighted_points() {
                w.f64(x);
                w.f64(y);
                w.f64(wt);
            }
            let all = subdomain::all_gather(&mut *self.sub.comm, w.0);
            let mut pts = Vec::new();
            for b in &all {
                let mut r = Read::new(b);
                while !r.done() {
                    pts.push(([r.f64(), r.f64()], r.f64()));
                }
            }
            if let Ok(d) = runup_decomp::decompose_points(&pts, n, self.sub.radius) {
                self.sub.decomp = Some(d);
                self.sub.stats.rebalances += 1;
            }
            self.sub.rebalance_due = false;
        }
        let d = self
            .sub
            .decomp
            .take()
            .expect("several ranks have rectangles");
        // Migration.
        let mut out = vec![Wire::default(); n];
        let mut stay = vec![true; self.p.len()];
        let mut leaving = 0u64;
        for (i, st) in stay.iter_mut().enumerate() {
            let q = d.owner_of(self.p.pos[i].x, self.p.pos[i].y);
            if q != me {
                Record::of(&self.p, &self.acc, &self.drho, &self.drift, i).put(&mut out[q], true);
                *st = false;
                leaving += 1;
            }
        }
        let got = self.sub.exchange(out.into_iter().map(|w| w.0).collect());
        let mut arrivals = Vec::new();
        for b in &got {
            let mut r = Read::new(b);
            while !r.done() {
                arrivals.push(Record::get(&mut r, true));
            }
        }
        self.sub.stats.migrated += leaving;
        let owned: Vec<Record> = (0..self.p.len())
            .filter(|&i| stay[i])
            .map(|i| Record::of(&self.p, &self.acc, &self.drho, &self.drift, i))
            .collect();
        arrivals.sort_unstable_by_key(Record::key);
        let owned = subdomain::merge_sorted(owned, arrivals);
        // Halo: owned particles within the support of another rectangle.
        let rect = d.rects()[me];
        let reach = self.sub.radius;
        let mut out = vec![Wire::default(); n];
        let mut send: Vec<Vec<u32>> = vec![Vec::new(); n];
        let mut near = Vec::new();
        for (k, r) in owned.iter().enumerate() {
            let (x, y) = (r.pos.x, r.pos.y);
            let inner = (x - rect.min[0])
                .min(rect.max[0] - x)
                .min(y - rect.min[1])
                .min(rect.max[1] - y);
            if inner > reach {
                continue;
            }
            d.ranks_near_into(x, y, &mut near);
            for &q in near.iter().filter(|&&q| q != me) {
                r.put(&mut out[q], false);
                send[q].push(k as u32);
            }
        }
        let got = self.sub.exchange(out.into_iter().map(|w| w.0).collect());
        let halos: Vec<Vec<Record>> = got
            .iter()
            .map(|b| {
                let mut r = Read::new(b);
                let mut v = Vec::new();
                while !r.done() {
                    v.push(Record::get(&mut r, false));
                }
                v
            })
            .collect();
        let mut streams: Vec<(&[Record], bool)> = vec![(&owned[..], true)];
        streams.extend(halos.iter().map(|h| (&h[..], false)));
        let (slots, at) = subdomain::merge(&streams);
        self.sub.stats.halo_particles += halos.iter().map(|h| h.len() as u64).sum::<u64>();
        for (q, list) in send.iter_mut().enumerate() {
            for k in list.iter_mut() {
                *k = at[0][*k as usize];
            }
            self.sub.recv[q] = at[1 + q].clone();
        }
        self.sub.send = send;
        self.p = slots.p;
        self.acc = SlotAcc::from_vec(slots.acc, &self.p.kind);
        self.drho = slots.drho;
        if self.drifts() {
            self.drift = slots.drift;
        }
        self.own = slots.own;
        self.has_halo = true;
        self.sub.decomp = Some(d);
        self.reindex_pistons();
    }

    /// Exchange 2: the halo copies take their owners' density, predicted velocity and p/ρ²
    /// after the continuity pass, in the packed arrays the momentum pass reads. Collective.
    fn refresh_halo(&mut self) {
        let n = self.sub.ranks();
        if n == 1 {
            return;
        }
        // Slot → index in the packed array of its kind.
        let mut at = vec![0u32; self.p.len()];
        for (k, &i) in self.grid.fluid.order.iter().enumerate() {
            at[i as usize] = k as u32;
        }
        for (k, &i) in self.grid.solid.order.iter().enumerate() {
            at[i as usize] = k as u32;
        }
        let kind = &self.p.kind;
        // δ+-SPH's surface normal sums the neighbours' ∇C: the owners' sums travel too.
        let grad_c = self.sun_shift();
        let (pf, ps, aux) = (
            &mut self.packed_fluid,
            &mut self.packed_solid,
            &mut self.aux,
        );
        let out: Vec<Vec<u8>> = self
            .sub
            .send
            .iter()
            .map(|list| {
                let mut w = Wire::default();
                for &i in list {
                    let i = i as usize;
                    let st = if kind[i].is_fluid() {
                        &pf.state[at[i] as usize]
                    } else {
                        &ps.state[at[i] as usize]
                    };
                    w.f64(st.rho);
                    w.vec3(&st.vel);
                    w.f64(st.p_over_rho2);
                    if grad_c && kind[i].is_fluid() {
                        w.vec3(&aux[at[i] as usize].grad_c);
                    }
                }
                w.0
            })
            .collect();
        let got = self.sub.exchange(out);
        for (b, list) in got.iter().zip(&self.sub.recv) {
            let mut r = Read::new(b);
            for &i in list {
                let i = i as usize;
                let st = if kind[i].is_fluid() {
                    &mut pf.state[at[i] as usize]
                } else {
                    &mut ps.state[at[i] as usize]
                };
                st.rho = r.f64();
                st.vel = r.vec3();
                st.p_over_rho2 = r.f64();
                if grad_c && kind[i].is_fluid() {
                    aux[at[i] as usize].grad_c = r.vec3();
                }
            }
        }
    }

    /// The largest squared speed and acceleration over this rank's particles.
    fn local_maxima(&self) -> (f64, f64) {
        let (p, own, acc) = (&self.p, &self.own, &self.acc);
        (0..p.len())
            .into_par_iter()
            .with_min_len(1024)
            .map(|i| match p.kind[i] {
                _ if !own[i] => (0.0, 0.0),
                Kind::Fluid => (p.vel[i].norm_squared(), acc[i].norm_squared()),
                Kind::Piston => (p.vel[i].norm_squared(), 0.0),
                Kind::Boundary => (0.0, 0.0),
            })
            .reduce(|| (0.0, 0.0), |a, b| (a.0.max(b.0), a.1.max(b.1)))
    }

    /// The next time step and the condition that limits it, from the largest squared speed
    /// and acceleration of the run.
    fn dt_from(&self, vmax2: f64, amax2: f64) -> (f64, DtLimit) {
        let h = self.derived.h;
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

/// Bytes a value holds on the heap in its buffers (their capacities, one level deep).
pub(crate) trait HeapBytes {
    /// The bytes.
    fn heap_bytes(&self) -> usize;
}

impl<T> HeapBytes for Vec<T> {
    fn heap_bytes(&self) -> usize {
        self.capacity() * std::mem::size_of::<T>()
    }
}

impl HeapBytes for Particles {
    fn heap_bytes(&self) -> usize {
        let p = self;
        p.id.heap_bytes()
            + p.kind.heap_bytes()
            + p.pos.heap_bytes()
            + p.vel.heap_bytes()
            + p.rho.heap_bytes()
            + p.pressure.heap_bytes()
            + p.mass.heap_bytes()
    }
}

impl HeapBytes for SlotAcc {
    fn heap_bytes(&self) -> usize {
        self.tail.heap_bytes()
    }
}

/// Accelerations by slot [m/s²], stored from the first fluid slot on: the slots before it are
/// boundary particles (the slots' head, on one rank all of them), whose acceleration is never
/// computed; they read as zero and hold no memory.
#[derive(Debug, Clone, Default)]
pub struct SlotAcc {
    /// Slots without storage (before the first fluid slot).
    head: usize,
    /// The accelerations of slots `head..`.
    tail: Vec<Vec3>,
    /// What the head's slots read as.
    zero: Vec3,
}

impl SlotAcc {
    /// Zero accelerations for slots of these kinds.
    fn zeros(kind: &[Kind]) -> Self {
        let head = Self::head_of(kind);
        Self {
            head,
            tail: vec![Vec3::zeros(); kind.len() - head],
            zero: Vec3::zeros(),
        }
    }

    /// `acc` (one per slot) for slots of these kinds (the head's entries are dropped: they
    /// are zero, as nothing writes them).
    fn from_vec(mut acc: Vec<Vec3>, kind: &[Kind]) -> Self {
        debug_assert_eq!(acc.len(), kind.len());
        let head = Self::head_of(kind).min(acc.len());
        acc.drain(..head);
        acc.shrink_to_fit();
        Self {
            head,
            tail: acc,
            zero: Vec3::zeros(),
        }
    }

    /// The boundary slots before the first fluid slot.
    fn head_of(kind: &[Kind]) -> usize {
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

    /// One acceleration per slot.
    pub fn to_vec(&self) -> Vec<Vec3> {
        let mut v = vec![Vec3::zeros(); self.head];
        v.extend_from_slice(&self.tail);
        v
    }

    /// The stored part: slots `head..` as a slice, with `head`.
    fn tail_mut(&mut self) -> (usize, &mut [Vec3]) {
        (self.head, &mut self.tail)
    }

    /// Keeps the slots marked in `keep` (in order); `kind` are the kept slots' kinds.
    fn retain(&mut self, keep: &[bool], kind: &[Kind]) {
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
    /// Accelerations [m/s²].
    pub acc: Vec<Vec3>,
    /// Density rates Dρ/dt [kg/m³/s].
    pub drho: Vec<f64>,
    /// Extra drift velocities (XSPH and shifting) [m/s].
    pub drift: Vec<Vec3>,
}

/// The boundary kind's rates into the slots (`order`: place → slot): Dρ/Dt by place (`rates`)
/// into `drho` (`None`: already there, by slot), and where it is non-zero (and dt ≠ 0) the
/// density `new(place, ρ + dt·Dρ/Dt floored at ρ0)` and its pressure, in parallel (a cell
/// list's order lists each slot once).
/// Place `k` of a packed fluid set as the extrapolated wall reads it: position, ρ, P.
fn packed_state(f: &PackedSet, k: usize) -> adami::FluidState {
    let b = &f.state[k];
    (f.pos[k], b.rho, b.p_over_rho2 * b.rho * b.rho)
}

fn write_back_solid(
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
