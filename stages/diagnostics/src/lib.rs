//! The diagnostics stage: what users act on, computed from the solver's snapshots.
//!
//! - [`Diagnostics`]: scalar records — the fluid's kinetic, potential and total energy, the
//!   average wave speed sqrt(2·KE/M) (the paper's Fig. 4 and 5), the health of the run, and the
//!   energy budget (paddle work, dissipation by viscosity, density diffusion, damping and
//!   extrapolated walls, internal energy and the residual).
//! - [`Gauges`]: free-surface elevation and depth-averaged velocity at named points.
//! - [`Probes`]: pressure and velocity at points (SPH interpolation over the fluid,
//!   [`probes::pressure_at`], [`probes::pressures_at`], [`FluidIndex`]) and free-surface
//!   elevation along lines.
//! - [`Loads`]: pressure force and moment on each of a tank's fixed solids ([`loads`]).
//! - [`Inundation`]: maximum flow depth and speed, arrival and wet time on a grid over the DEM,
//!   runup and inland penetration.
//! - [`Stage`]: each on its own schedule, and their checkpoint sections.
//! - [`metrics`]: error metrics against references (RMS of a series, L2 of a profile, period,
//!   celerity, convergence order, Pareto front), used by `runup study`.
//!
//! Sums run serially in particle-slot order, so every output is bitwise reproducible.

mod config;
mod gauges;
mod inundation;
pub mod loads;
pub mod metrics;
pub mod probes;
mod stage;

pub use config::{
    DiagnosticsConfig, Frame, GaugeConfig, InundationConfig, ProbeConfig, ProbeQuantity,
};
pub use gauges::{Gauge, Gauges};
pub use inundation::Inundation;
pub use loads::{LoadFace, LoadSolid, Loads};
pub use probes::{FluidIndex, Probe, Probes, DRY_SUPPORT};
pub use stage::{
    Intervals, Outputs, Stage, SECTION_DIAGNOSTICS, SECTION_INUNDATION, SECTION_LOADS,
    SECTION_PROBES,
};

use runup_sph::Tait;
use runup_state::{DiagnosticsRecord, Kind, Particles, Snapshot, Vec3};
use std::collections::HashMap;

/// Errors of the diagnostics stage (set-up and checkpoint sections).
#[derive(Debug, thiserror::Error)]
pub enum DiagnosticsError {
    /// A gauge or probe cannot be placed.
    #[error("{key}: {reason}")]
    Gauge {
        /// The scene key of the gauge or probe.
        key: String,
        /// What is wrong and how to fix it.
        reason: String,
    },
    /// A checkpoint section does not fit this scene or build.
    #[error("checkpoint section `{name}`: {reason}")]
    Section {
        /// The section's name.
        name: String,
        /// What is wrong.
        reason: String,
    },
}

/// Computes diagnostics records; remembers the initial potential energy so that potential
/// energy is reported relative to the still initial state, as in the paper's Fig. 4, and the
/// initial total energy (the first snapshot's, less its ledger) that the budget starts from.
#[derive(Debug, Clone)]
pub struct Diagnostics {
    gravity: f64,
    rho0: f64,
    eos: Tait,
    initial_potential: f64,
    initial_energy: Option<f64>,
    /// The side of the cells of [`fluctuating_kinetic_energy`] \[m\] (the scene's 2h).
    cell: f64,
    /// Whether the boundary particles' internal energy counts (dynamic walls hold what the
    /// fluid's pressure does on them; extrapolated walls hold nothing, and the solver's ledger
    /// counts that work as leaving the fluid).
    walls_hold_energy: bool,
}

/// Fluid energy sums of one particle set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Energies {
    /// Σ ½ m |v|² \[J\].
    pub kinetic: f64,
    /// Σ m g z \[J\] (absolute, z = 0 datum).
    pub potential_abs: f64,
    /// Σ m \[kg\].
    pub mass: f64,
}

/// Energy sums over the fluid particles.
pub fn energies(p: &Particles, gravity: f64) -> Energies {
    let mut e = Energies {
        kinetic: 0.0,
        potential_abs: 0.0,
        mass: 0.0,
    };
    for i in 0..p.len() {
        if p.kind[i] == Kind::Fluid {
            let m = p.mass[i];
            e.kinetic += 0.5 * m * p.vel[i].norm_squared();
            e.potential_abs += m * gravity * p.pos[i].z;
            e.mass += m;
        }
    }
    e
}

/// Σ ½ m |v − v̄_c|² over the fluid \[J\], v̄_c the mass-weighted mean velocity of the fluid in
/// the particle's cell (cubes of side `cell` \[m\] on the origin's lattice): the kinetic energy
/// at scales below `cell`. With `cell` = 2h (a kernel's support) it is what a flow that the
/// particles resolve does not hold: particle disorder and noise. A cell of one particle adds
/// nothing. Sums in particle order (bitwise reproducible).
pub fn fluctuating_kinetic_energy(p: &Particles, cell: f64) -> f64 {
    let key = |i: usize| {
        let x = p.pos[i] / cell;
        [x.x.floor() as i64, x.y.floor() as i64, x.z.floor() as i64]
    };
    let fluid = || (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid);
    // Per cell (a few dozen particles each): its place in `sums`, its mass and momentum.
    let mut index: HashMap<[i64; 3], usize> = HashMap::new();
    let mut sums: Vec<(f64, Vec3)> = Vec::new();
    for i in fluid() {
        let c = *index.entry(key(i)).or_insert_with(|| {
            sums.push((0.0, Vec3::zeros()));
            sums.len() - 1
        });
        sums[c].0 += p.mass[i];
        sums[c].1 += p.mass[i] * p.vel[i];
    }
    fluid()
        .map(|i| {
            let (m, q) = sums[index[&key(i)]];
            0.5 * p.mass[i] * (p.vel[i] - q / m).norm_squared()
        })
        .sum()
}

/// Σ m e(ρ) over the particles whose kind passes `keep` \[J\]: the elastic energy of the Tait
/// equation of state, which the pressure terms exchange with kinetic energy.
pub fn internal_energy(p: &Particles, eos: &Tait, keep: impl Fn(Kind) -> bool) -> f64 {
    (0..p.len())
        .filter(|&i| keep(p.kind[i]))
        .map(|i| p.mass[i] * eos.internal_energy(p.rho[i]))
        .sum()
}

impl Diagnostics {
    /// Starts from the initial particles (their potential energy is the zero of PE); `eos`
    /// is the solver's equation of state (for the internal energy), `h` its smoothing length
    /// (the fluctuating kinetic energy's cells are 2h).
    pub fn new(initial: &Particles, gravity: f64, eos: Tait, h: f64) -> Self {
        Self::with_initial_potential(gravity, eos, h, energies(initial, gravity).potential_abs)
    }

    /// With `false`, the budget leaves the boundary particles' internal energy out (walls
    /// whose density is extrapolated, `boundary.model = "adami"`); `true` by default.
    pub fn walls_hold_energy(mut self, hold: bool) -> Self {
        self.walls_hold_energy = hold;
        self
    }

    /// Restores a calculator whose PE zero is already known (e.g. from a checkpoint).
    pub fn with_initial_potential(gravity: f64, eos: Tait, h: f64, initial_potential: f64) -> Self {
        Self {
            gravity,
            rho0: eos.rho0,
            eos,
            initial_potential,
            initial_energy: None,
            cell: 2.0 * h,
            walls_hold_energy: true,
        }
    }

    /// The PE zero \[J\].
    pub fn initial_potential(&self) -> f64 {
        self.initial_potential
    }

    /// The energy the budget starts from \[J\] (kinetic + absolute potential + internal), once
    /// known.
    pub fn initial_energy(&self) -> Option<f64> {
        self.initial_energy
    }

    /// Sets the energy the budget starts from (from a checkpoint).
    pub fn set_initial_energy(&mut self, e: f64) {
        self.initial_energy = Some(e);
    }

    /// The record for one snapshot. The first snapshot seen (unless restored) fixes the
    /// budget's initial energy as its energy less its ledger's net work.
    pub fn record(&mut self, s: &Snapshot) -> DiagnosticsRecord {
        let p = &s.particles;
        let e = energies(p, self.gravity);
        let walls = self.walls_hold_energy;
        let internal = internal_energy(p, &self.eos, |k| walls || k == Kind::Fluid);
        let now = e.kinetic + e.potential_abs + internal;
        let led = s.energy;
        let net = led.paddle_work - led.viscous_dissipation - led.damping_loss;
        let e0 = *self.initial_energy.get_or_insert(now - net);
        let mut max_speed2: f64 = 0.0;
        let mut dev_max: f64 = 0.0;
        let mut dev_sum = 0.0;
        let mut fluid = 0u64;
        for i in 0..p.len() {
            if p.kind[i] == Kind::Fluid {
                max_speed2 = max_speed2.max(p.vel[i].norm_squared());
                let dev = (p.rho[i] - self.rho0).abs() / self.rho0;
                dev_max = dev_max.max(dev);
                dev_sum += dev;
                fluid += 1;
            }
        }
        let potential = e.potential_abs - self.initial_potential;
        DiagnosticsRecord {
            sim_time: s.time,
            step: s.step,
            dt: s.dt,
            dt_limit: s.dt_limit,
            kinetic_energy: e.kinetic,
            potential_energy: potential,
            total_energy: e.kinetic + potential,
            wave_speed: if e.mass > 0.0 {
                (2.0 * e.kinetic / e.mass).sqrt()
            } else {
                0.0
            },
            max_speed: max_speed2.sqrt(),
            density_dev_max: dev_max,
            density_dev_mean: if fluid > 0 {
                dev_sum / fluid as f64
            } else {
                0.0
            },
            fluid_particles: fluid,
            boundary_particles: p.len() as u64 - fluid,
            lost_particles: s.lost,
            piston_displacement: s.piston_displacement,
            piston_velocity: s.piston_velocity,
            internal_energy: internal,
            paddle_work: led.paddle_work,
            dissipated: led.viscous_dissipation + led.damping_loss,
            dissipation_rate: led.dissipation_rate,
            budget_residual: (e0 + net - now).abs(),
            fluctuating_kinetic_energy: fluctuating_kinetic_energy(p, self.cell),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use runup_state::DtLimit;

    #[test]
    fn fluctuating_kinetic_energy_is_the_energy_about_each_cells_mean() {
        // A 4 × 4 × 4 lattice (spacing 0.25) in one cell of side 1 and its copy in the next
        // cell east, moving at U = (3, 0, 0) plus ±u = (0, 0, ±2) alternating by particle; a
        // boundary particle's velocity is not counted.
        let mut p = Particles::default();
        for n in 0..128 {
            let (i, j, k) = (n % 8, (n / 8) % 4, n / 32);
            let x = Vec3::new(
                0.125 + 0.25 * i as f64,
                0.125 + 0.25 * j as f64,
                0.125 + 0.25 * k as f64,
            );
            let w = if (i + j + k) % 2 == 0 { 2.0 } else { -2.0 };
            p.push(Kind::Fluid, x, Vec3::new(3.0, 0.0, w), 1000.0, 0.5);
        }
        p.push(
            Kind::Boundary,
            Vec3::zeros(),
            Vec3::new(9.0, 0.0, 0.0),
            1000.0,
            5.0,
        );
        // Σ ½ m |u|² = 128 · ½ · 0.5 · 4.
        assert_eq!(fluctuating_kinetic_energy(&p, 1.0), 128.0);
        // One cell for all: the same; cells of one particle: nothing.
        assert_eq!(fluctuating_kinetic_energy(&p, 4.0), 128.0);
        assert_eq!(fluctuating_kinetic_energy(&p, 0.2), 0.0);
        // A uniform flow holds none at any cell size.
        for v in &mut p.vel {
            v.z = 0.0;
        }
        assert_eq!(fluctuating_kinetic_energy(&p, 1.0), 0.0);
        // A linear shear v = (0, 0, γ x), γ = 2, holds ½ m γ² var(x) a particle, var(x) over
        // a cell's four columns (±0.125, ±0.375 from its centre) = 0.078125.
        for (v, x) in p.vel.iter_mut().zip(&p.pos) {
            v.z = 2.0 * x.x;
        }
        let e = fluctuating_kinetic_energy(&p, 1.0);
        assert!((e - 0.5 * 128.0 * 0.5 * 4.0 * 0.078125).abs() < 1e-9, "{e}");
    }

    #[test]
    fn energies_and_wave_speed() {
        let mut p = Particles::default();
        p.push(
            Kind::Fluid,
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::zeros(),
            1000.0,
            2.0,
        );
        p.push(
            Kind::Fluid,
            Vec3::new(1.0, 0.0, 3.0),
            Vec3::zeros(),
            1010.0,
            2.0,
        );
        p.push(
            Kind::Boundary,
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(9.0, 9.0, 9.0),
            1000.0,
            5.0,
        );
        let eos = Tait::new(1000.0, 7.0, 10.0);
        let mut d = Diagnostics::new(&p, 10.0, eos, 0.5);
        assert_eq!(d.initial_potential(), 2.0 * 10.0 * 1.0 + 2.0 * 10.0 * 3.0);
        p.vel[0] = Vec3::new(3.0, 4.0, 0.0); // |v| = 5
        p.pos[1].z = 2.0;
        let s = Snapshot {
            step: 7,
            time: 1.5,
            dt: 1e-3,
            dt_limit: DtLimit::Cfl,
            lost: 1,
            piston_displacement: 0.0,
            piston_velocity: 0.0,
            energy: Default::default(),
            particles: p.into(),
        };
        let r = d.record(&s);
        assert_eq!(r.kinetic_energy, 25.0); // ½·2·25; the boundary's velocity is not counted
        assert_eq!(r.potential_energy, -20.0);
        assert_eq!(r.total_energy, 5.0);
        assert_eq!(r.wave_speed, (2.0f64 * 25.0 / 4.0).sqrt());
        assert_eq!(r.max_speed, 5.0);
        assert!((r.density_dev_max - 0.01).abs() < 1e-15);
        assert!((r.density_dev_mean - 0.005).abs() < 1e-15);
        assert_eq!(
            (r.fluid_particles, r.boundary_particles, r.lost_particles),
            (2, 1, 1)
        );
        // Each fluid particle alone in its 2h = 1 m cell: nothing at the particle scale.
        assert_eq!(r.fluctuating_kinetic_energy, 0.0);
        // Internal energy of the one compressed particle (ρ = 1010), fluid or boundary alike.
        assert_eq!(r.internal_energy, 2.0 * eos.internal_energy(1010.0));
        // The first snapshot fixes the budget's start: its residual is zero.
        assert_eq!(r.budget_residual, 0.0);
        let e_first = r.kinetic_energy + 2.0 * 10.0 * (1.0 + 2.0) + r.internal_energy;
        assert_eq!(d.initial_energy(), Some(e_first));
        // Later: 3 J of paddle work, 1 J dissipated, but the fluid gained only 1.5 J.
        let mut s2 = s.clone();
        std::sync::Arc::make_mut(&mut s2.particles).vel[0] = Vec3::new(0.0, 0.0, 26.5f64.sqrt());
        s2.energy.paddle_work = 3.0;
        s2.energy.viscous_dissipation = 1.0;
        s2.energy.dissipation_rate = 0.25;
        let r2 = d.record(&s2);
        assert!(
            (r2.budget_residual - 0.5).abs() < 1e-12,
            "{}",
            r2.budget_residual
        );
        assert_eq!(
            (r2.paddle_work, r2.dissipated, r2.dissipation_rate),
            (3.0, 1.0, 0.25)
        );
    }
}
