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

#[macro_use]
mod macros;

mod config;
mod construct;
mod cpu;
mod derived;
mod dt;
mod effects;
mod evaluate;
mod forces;
mod grid;
mod inspect;
mod integrate;
mod lanes;
pub mod limits;
mod memory;
mod piston;
mod rank;
mod removal;
mod slots;

pub use config::{BoundaryConfig, Preset, SettleConfig, Simd, SolverConfig, ViscosityConfig};
pub use derived::{
    characteristic_velocity, derive, effects_in_force, hydrostatic_density, pair_copy, sound_speed,
    Derived,
};
pub use effects::damping;
pub use effects::damping::{DampingConfig, DampingZone};
pub use effects::{
    BoundaryModel, DensityDiffusionConfig, DiffusionModel, EffectName, Integrator, KernelChoice,
    PairPrecision, ShiftingConfig, ShiftingForm, TensileControlConfig, ViscosityModel, XsphConfig,
};
pub use grid::CellGrid;
pub use rank::subdomain;
pub use runup_sph::Tait;
pub use runup_sph::{CubicSpline, Kernel, WendlandC2};
pub use slots::{SlotAcc, SlotRates};
pub use subdomain::{Comm, ExchangeStats, SingleRank, ThreadComm};

use forces::{Aux, ListChunk, PackedSet, PairModel, Rates};
use lanes::LaneSet;
use runup_state::{Domain, DtLimit, EnergyLedger, Losses, Motion, Particles, Vec3};
use subdomain::Sub;

use evaluate::{DiffusionImpl, KernelImpl, ViscosityImpl};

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
    /// Fluid particles lost by its end, for any reason (removed: non-finite, out of the
    /// domain or out of `density_range`).
    pub lost: u64,
}

/// What one step did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInfo {
    /// The step just taken \[s\].
    pub dt: f64,
    /// Time after the step \[s\].
    pub time: f64,
    /// Fluid particles removed during this step (became non-finite, left the domain or left
    /// `solver.density_range`; by reason: [`Solver::losses`]).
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
    /// Fluid particles removed so far, by reason, and the first few.
    pub losses: Losses,
    /// Paddle work and viscous dissipation integrated so far.
    pub energy: EnergyLedger,
}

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
    /// The power the fluid delivers into extrapolated walls at this evaluation
    /// ([`slots::wall_exchange`]; zero with other walls) \[W\].
    wall_power: f64,
    /// (boundary power, viscous power, density diffusion's power) by slab
    /// ([`lanes::Slabs`]), from the f32 lanes on one rank.
    powers: Vec<[f64; 3]>,
    /// The f32 lanes' second halves of the pairs by place, on one rank.
    recv: lanes::Recv,
    aux: Vec<Aux>,
    drho_solid: Vec<f64>,
    /// Neighbour lists by chunks of fluid particles (`solver.neighbour_lists`).
    lists: Vec<ListChunk>,
    /// The packed fluid and boundary particles in f32 lanes (`pair_precision = "f32"`).
    lanes: Option<Box<(LaneSet, LaneSet)>>,
    /// The widest copy of the pair passes this solver runs (`solver.simd`, resolved on this
    /// CPU at construction).
    isa: cpu::Isa,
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
