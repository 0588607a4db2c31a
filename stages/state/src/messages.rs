//! Messages that flow between the pipeline stages.

use crate::{Losses, Particles, Raster};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Which stability condition limited the time step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[repr(u8)]
pub enum DtLimit {
    /// Acoustic CFL condition dt = C·h/(c_s + |v|max).
    Cfl,
    /// Force condition dt = C·sqrt(h/|a|max).
    Force,
    /// Viscous condition dt = C·h²/ν.
    Viscous,
    /// The user's maximum step, or an output instant.
    Cap,
}

impl DtLimit {
    /// The code of this limit in checkpoints.
    pub fn code(self) -> u8 {
        self as u8
    }

    /// The limit with a checkpoint code.
    pub fn from_code(c: u8) -> Option<Self> {
        [DtLimit::Cfl, DtLimit::Force, DtLimit::Viscous, DtLimit::Cap]
            .get(c as usize)
            .copied()
    }

    /// Lower-case name as written in CSV and JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            DtLimit::Cfl => "cfl",
            DtLimit::Force => "force",
            DtLimit::Viscous => "viscous",
            DtLimit::Cap => "cap",
        }
    }
}

/// A copy of the solver's state at one instant, handed downstream without blocking the solver.
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// Step number (steps completed).
    pub step: u64,
    /// Simulated time \[s\].
    pub time: f64,
    /// Last time step \[s\].
    pub dt: f64,
    /// Condition that limited `dt`.
    pub dt_limit: DtLimit,
    /// Fluid particles removed so far, for any reason ([`Losses::total`]).
    pub lost: u64,
    /// Wave-maker displacement along its normal \[m\].
    pub piston_displacement: f64,
    /// Wave-maker velocity along its normal [m/s].
    pub piston_velocity: f64,
    /// Work and dissipation integrated so far.
    pub energy: EnergyLedger,
    /// The particle arrays (shared: a checkpoint of the same step holds the same ones).
    pub particles: Arc<Particles>,
}

/// One row of scalar diagnostics (the paper's Fig. 4 and 5 and the health of the run).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DiagnosticsRecord {
    /// Simulated time \[s\].
    pub sim_time: f64,
    /// Steps completed.
    pub step: u64,
    /// Last time step \[s\].
    pub dt: f64,
    /// Condition that limited `dt`.
    pub dt_limit: DtLimit,
    /// Fluid kinetic energy Σ ½ m v² \[J\].
    pub kinetic_energy: f64,
    /// Fluid potential energy Σ m g z relative to the initial state \[J\] (as in the paper's Fig. 4).
    pub potential_energy: f64,
    /// Kinetic plus potential energy \[J\].
    pub total_energy: f64,
    /// Average wave speed sqrt(2·KE/M) [m/s] (the paper's Fig. 5).
    pub wave_speed: f64,
    /// Largest fluid speed [m/s].
    pub max_speed: f64,
    /// Largest |ρ − ρ0|/ρ0 over fluid particles.
    pub density_dev_max: f64,
    /// Mean |ρ − ρ0|/ρ0 over fluid particles.
    pub density_dev_mean: f64,
    /// Fluid particles in the domain.
    pub fluid_particles: u64,
    /// Boundary (terrain, wall and piston) particles.
    pub boundary_particles: u64,
    /// Fluid particles removed so far, for any reason (left the domain, left the density
    /// range or became non-finite).
    pub lost_particles: u64,
    /// Wave-maker displacement \[m\].
    pub piston_displacement: f64,
    /// Wave-maker velocity [m/s].
    pub piston_velocity: f64,
    /// Elastic (Tait) internal energy Σ m e(ρ) of fluid and boundary particles \[J\].
    pub internal_energy: f64,
    /// Work done on the fluid by the wave-maker so far \[J\].
    pub paddle_work: f64,
    /// Energy dissipated by viscosity and removed by damping zones so far \[J\].
    pub dissipated: f64,
    /// Viscous dissipation rate \[W\].
    pub dissipation_rate: f64,
    /// Energy-budget residual |E(0) + paddle work − dissipated − E(t)| \[J\], with
    /// E = kinetic + absolute potential + internal energy (energy carried off by lost particles
    /// is not tracked and shows up here).
    pub budget_residual: f64,
    /// Fluid kinetic energy of the velocities relative to the mean velocity of their cell
    /// (cubes of side 2h): Σ ½ m |v − v̄_cell|², the part of `kinetic_energy` at the particle
    /// scale (disorder, noise) that no wave resolved by the particles holds \[J\].
    pub fluctuating_kinetic_energy: f64,
}

/// One sample of the scene's wave gauges, all at the same instant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GaugeSample {
    /// Simulated time \[s\].
    pub sim_time: f64,
    /// One reading per gauge, in scene order.
    pub readings: Vec<GaugeReading>,
}

/// What one wave gauge reads.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GaugeReading {
    /// The gauge's name in the scene.
    pub name: String,
    /// Free-surface elevation [m, same datum as z]; NaN when the gauge is dry.
    pub eta: f64,
    /// Water depth above the bed at the gauge \[m\]; 0 when dry.
    pub depth: f64,
    /// Depth-averaged velocity, east component [m/s]; 0 when dry.
    pub u: f64,
    /// Depth-averaged velocity, north component [m/s]; 0 when dry.
    pub v: f64,
}

/// One sample of a point probe (`[[diagnostics.probes]]`): its values at one instant, one per
/// column; NaN where the probe is dry.
#[derive(Debug, Clone, PartialEq)]
pub struct ProbeSample {
    /// The probe's name in the scene.
    pub name: String,
    /// Simulated time \[s\].
    pub sim_time: f64,
    /// Column names (`p`; `vx`, `vy`, `vz`; `eta_0` … `eta_{n-1}`), shared by every sample.
    pub columns: std::sync::Arc<[String]>,
    /// One value per column (Pa, m/s or m); NaN when dry.
    pub values: Vec<f64>,
}

/// One sample of the pressure loads on a fixed solid (`[[particles.solids]]`): the total
/// force the water exerts on it and the moment of that force about its reference point (the
/// area-weighted centroid of its wetted-side faces). Pressure only, no viscous shear; in 2D
/// scenes per metre of width.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadSample {
    /// The solid's name in the scene.
    pub name: String,
    /// Simulated time \[s\].
    pub sim_time: f64,
    /// Force [Fx, Fy, Fz] \[N\] (2D: N/m).
    pub force: [f64; 3],
    /// Moment [Mx, My, Mz] about `reference` \[N m\] (2D: N m/m).
    pub moment: [f64; 3],
    /// The moments' reference point [x, y, z] \[m\] (fixed for a solid).
    pub reference: [f64; 3],
}

/// The inundation maps of a run over a regular grid in the DEM's frame (GeoClaw's fgmax habit).
/// Cells are `grid.ncols × grid.nrows`, row-major from the south row; NaN marks "not land"
/// (sea, NODATA) or "never reached".
#[derive(Debug, Clone, PartialEq)]
pub struct InundationMaps {
    /// Simulated time the maps are complete to \[s\].
    pub sim_time: f64,
    /// The cells: their geometry in the DEM's local frame, and the frame's map origin (as the
    /// DEM's) to write the maps back in map coordinates.
    pub grid: Raster,
    /// Ground elevation at cell centres \[m\]; NaN where the DEM has no data.
    pub ground: Vec<f64>,
    /// Whether each cell is land (dry ground at the start, where inundation is measured).
    pub land: Vec<bool>,
    /// Maximum flow depth \[m\] on land cells; NaN where never wet or not land.
    pub max_depth: Vec<f64>,
    /// Maximum depth-averaged speed [m/s] on land cells; NaN where never wet or not land.
    pub max_speed: Vec<f64>,
    /// First time the cell was wet \[s\]; NaN where never wet or not land.
    pub arrival: Vec<f64>,
    /// Total time the cell was wet \[s\]; 0 on dry land; NaN where not land.
    pub time_wet: Vec<f64>,
    /// Runup: the highest ground elevation of a cell that was wet, and that cell's local
    /// centre (x, y, elevation) \[m\]; None if no land cell was wet.
    pub runup: Option<(f64, f64, f64)>,
    /// Maximum inland penetration: the largest horizontal distance from the initial shoreline
    /// of a wet land cell, and that cell's local centre (x, y, distance) \[m\].
    pub penetration: Option<(f64, f64, f64)>,
}

/// Work and dissipation integrated by the solver, so a run's energy budget can be closed:
/// initial + paddle work − dissipation ≈ current mechanical + internal energy.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct EnergyLedger {
    /// Work done on the fluid by moving boundary particles (the wave-maker) so far \[J\]:
    /// ∫ Σ F_boundary→fluid · v_boundary dt (trapezoidal in time).
    pub paddle_work: f64,
    /// Energy dissipated by viscosity and density diffusion so far \[J\]: ∫ −Σ m_a a_visc,a ·
    /// v_a dt over fluid pairs and relative velocity at the boundary, plus ∫ −Σ m_a (P_a/ρ_a²)
    /// D_a dt, D_a the diffusion term of Dρ_a/dt (the internal energy its flux moves out).
    pub viscous_dissipation: f64,
    /// Paddle power at the last evaluation \[W\].
    pub paddle_power: f64,
    /// Dissipation rate (viscosity and density diffusion) at the last evaluation \[W\].
    pub dissipation_rate: f64,
    /// Kinetic energy removed by damping zones so far \[J\].
    pub damping_loss: f64,
}

/// Everything needed to continue a run bit for bit: handed by the solver thread to the
/// checkpoint writer, and read back by `runup resume`.
#[derive(Debug, Clone, PartialEq)]
pub struct Checkpoint {
    /// The scene hash: FNV-1a of the scene text, without `solver.simd` (the copy of the pair
    /// passes, which changes no bit).
    pub scene_hash: u64,
    /// The scene text (after overrides): a checkpoint is self-contained.
    pub scene_text: String,
    /// Version of the code that wrote it.
    pub code_version: String,
    /// Steps completed.
    pub step: u64,
    /// Simulated time \[s\].
    pub time: f64,
    /// The next time step \[s\].
    pub dt: f64,
    /// Condition that limited it.
    pub dt_limit: DtLimit,
    /// Fluid particles removed so far, by reason, and the first few.
    pub losses: Losses,
    /// Next diagnostics instant \[s\].
    pub next_diagnostics: f64,
    /// Next frame instant \[s\].
    pub next_frame: f64,
    /// Zero of the potential energy (diagnostics accumulator) \[J\].
    pub initial_potential: f64,
    /// Work and dissipation integrated so far.
    pub energy: EnergyLedger,
    /// Named state of downstream accumulators (e.g. inundation grids), opaque to the format:
    /// each stage encodes and decodes its own section.
    pub sections: Vec<(String, Vec<u8>)>,
    /// The particle arrays, in the solver's slot order (shared with the snapshot of the same
    /// step, when there is one).
    pub particles: Arc<Particles>,
    /// Acceleration of each particle from the last evaluation (the leapfrog's first kick);
    /// may hold only the last entries (the solver's: from its first fluid slot on), the
    /// missing first ones being zero. Read back, one per particle.
    pub acc: Vec<crate::Vec3>,
    /// Density rate Dρ/dt of each particle from the last evaluation (the predictors' input).
    pub drho: Vec<f64>,
    /// Extra drift velocity (XSPH + shifting) of each particle from the last evaluation;
    /// empty where the scene has none (all zero). Read back, one per particle.
    pub drift: Vec<crate::Vec3>,
}
