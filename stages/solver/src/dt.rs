//! The adaptive time step: CFL, force and viscous conditions.

use crate::effects::ViscosityModel;
use crate::Solver;
use rayon::prelude::*;
use runup_state::{DtLimit, Kind};

impl Solver {
    /// The largest squared speed and acceleration over this rank's particles.
    pub(crate) fn local_maxima(&self) -> (f64, f64) {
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
    pub(crate) fn dt_from(&self, vmax2: f64, amax2: f64) -> (f64, DtLimit) {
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
