//! Scalar diagnostics of a snapshot: the fluid's kinetic, potential and total energy, the
//! average wave speed sqrt(2·KE/M) (the paper's Fig. 4 and 5), and the health of the run.
//!
//! Sums run serially in particle-slot order, so a record is bitwise reproducible.

use runup_state::{DiagnosticsRecord, Kind, Particles, Snapshot};

/// Computes diagnostics records; remembers the initial potential energy so that potential
/// energy is reported relative to the still initial state, as in the paper's Fig. 4.
#[derive(Debug, Clone)]
pub struct Diagnostics {
    gravity: f64,
    rho0: f64,
    initial_potential: f64,
}

/// Fluid energy sums of one particle set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Energies {
    /// Σ ½ m |v|² [J].
    pub kinetic: f64,
    /// Σ m g z [J] (absolute, z = 0 datum).
    pub potential_abs: f64,
    /// Σ m [kg].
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

impl Diagnostics {
    /// Starts from the initial particles (their potential energy is the zero of PE).
    pub fn new(initial: &Particles, gravity: f64, rho0: f64) -> Self {
        Self {
            gravity,
            rho0,
            initial_potential: energies(initial, gravity).potential_abs,
        }
    }

    /// Restores a calculator whose PE zero is already known (e.g. from a checkpoint).
    pub fn with_initial_potential(gravity: f64, rho0: f64, initial_potential: f64) -> Self {
        Self {
            gravity,
            rho0,
            initial_potential,
        }
    }

    /// The PE zero [J].
    pub fn initial_potential(&self) -> f64 {
        self.initial_potential
    }

    /// The record for one snapshot.
    pub fn record(&self, s: &Snapshot) -> DiagnosticsRecord {
        let p = &s.particles;
        let e = energies(p, self.gravity);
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
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use runup_state::{DtLimit, Vec3};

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
        let d = Diagnostics::new(&p, 10.0, 1000.0);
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
            particles: p,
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
    }
}
