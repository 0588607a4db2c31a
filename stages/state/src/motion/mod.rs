//! Wave-maker motion laws as the solver runs them: the paper's sinusoidal piston, a piston
//! driven by a displacement series, Goring's solitary-wave piston, a flap and a piston driven
//! by an elevation record. `runup-particles` builds a [`Motion`] from the scene's
//! `[wavemaker]` section (reading the series and record files); here it is a pure function of
//! time.
//!
//! [`Motion::pose`] gives, for one instant, the rigid motion that takes each paddle particle
//! from its rest (generated) position to its position and velocity; [`Motion::displacement`]
//! and [`Motion::velocity`] are the scalars along the stroke normal reported in the
//! diagnostics (for a flap: those of the paddle's top). Every law is frozen at its
//! `stop_time` (position held, velocity zero after it).

mod elevation;
mod flap;
mod series;
mod solitary;

pub use elevation::{Elevation, Transfer};
pub use flap::Flap;
pub use series::Series;
pub use solitary::Solitary;

use crate::Vec3;
use std::f64::consts::PI;

/// A wave-maker motion law, frozen after `stop_time`.
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    /// The law.
    pub law: Law,
    /// The law is held at its value at this time \[s\] (∞: never).
    pub stop_time: f64,
}

/// The motion laws.
#[derive(Debug, Clone, PartialEq)]
pub enum Law {
    /// Eq. (7) of Debroux et al. (2001): a piston with v = v_max·sin(ωt), ω = π f / 2.
    Sinusoidal {
        /// Peak speed v_max [m/s].
        v_max: f64,
        /// ω = π f / 2 [rad/s].
        omega: f64,
    },
    /// A piston following a displacement time series.
    Series(Series),
    /// Goring's (1978) solitary-wave piston.
    Solitary(Solitary),
    /// A flap hinged on a horizontal line.
    Flap(Flap),
    /// A piston driven by an elevation record.
    Elevation(Elevation),
}

/// The rigid motion of the paddle at one instant: applied to each particle's rest position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pose {
    /// Translation by `d` with velocity `v` (pistons).
    Translate {
        /// Displacement from rest \[m\].
        d: Vec3,
        /// Velocity [m/s].
        v: Vec3,
    },
    /// Rotation by `angle` about the axis through `hinge` along `axis`, at angular rate `rate`.
    Rotate {
        /// A point of the hinge line \[m\].
        hinge: Vec3,
        /// Unit hinge axis (positive angles tip the top along the stroke normal).
        axis: Vec3,
        /// Rotation angle θ \[rad\].
        angle: f64,
        /// dθ/dt [rad/s].
        rate: f64,
    },
}

impl Pose {
    /// Position and velocity of the particle whose rest position is `rest`.
    pub fn place(&self, rest: Vec3) -> (Vec3, Vec3) {
        match *self {
            Pose::Translate { d, v } => (rest + d, v),
            Pose::Rotate {
                hinge,
                axis,
                angle,
                rate,
            } => {
                // Rodrigues' rotation of r = rest − hinge; velocity ω × r' with ω = rate·axis.
                let r = rest - hinge;
                let (s, c) = angle.sin_cos();
                let r1 = r * c + axis.cross(&r) * s + axis * (axis.dot(&r) * (1.0 - c));
                (hinge + r1, axis.cross(&r1) * rate)
            }
        }
    }
}

impl Motion {
    /// The rigid motion at time `t` for a paddle whose stroke normal is `normal`.
    pub fn pose(&self, t: f64, normal: Vec3) -> Pose {
        let (te, moving) = (t.min(self.stop_time), t <= self.stop_time);
        match &self.law {
            Law::Flap(f) => Pose::Rotate {
                hinge: f.hinge,
                axis: f.axis,
                angle: f.angle(te),
                rate: if moving { f.rate(te) } else { 0.0 },
            },
            _ => Pose::Translate {
                d: normal * self.displacement(t),
                v: normal * self.velocity(t),
            },
        }
    }

    /// Position and velocity at time `t` of the paddle particle at rest at `rest`.
    pub fn place(&self, t: f64, normal: Vec3, rest: Vec3) -> (Vec3, Vec3) {
        self.pose(t, normal).place(rest)
    }

    /// Displacement along the stroke normal at time `t` \[m\] (flap: of the paddle's top).
    pub fn displacement(&self, t: f64) -> f64 {
        let t = t.min(self.stop_time);
        match &self.law {
            Law::Sinusoidal { v_max, omega } => v_max / omega * (1.0 - (omega * t).cos()),
            Law::Series(s) => s.displacement(t),
            Law::Solitary(s) => s.displacement(t),
            Law::Flap(f) => f.arm * f.angle(t).sin(),
            Law::Elevation(e) => e.displacement(t),
        }
    }

    /// Velocity along the stroke normal at time `t` [m/s] (flap: of the paddle's top); zero
    /// after `stop_time`.
    pub fn velocity(&self, t: f64) -> f64 {
        if t > self.stop_time {
            return 0.0;
        }
        match &self.law {
            Law::Sinusoidal { v_max, omega } => v_max * (omega * t).sin(),
            Law::Series(s) => s.velocity(t),
            Law::Solitary(s) => s.velocity(t),
            Law::Flap(f) => f.arm * f.rate(t) * f.angle(t).cos(),
            Law::Elevation(e) => e.velocity(t),
        }
    }

    /// The solitary-wave law's parameters and target wave, if this is one (for checks of the
    /// generated wave's height and celerity).
    pub fn solitary(&self) -> Option<&Solitary> {
        match &self.law {
            Law::Solitary(s) => Some(s),
            _ => None,
        }
    }

    /// Largest paddle speed of the law [m/s] (flap: of the top), for the characteristic
    /// velocity V of eq. (6).
    pub fn peak_speed(&self) -> f64 {
        match &self.law {
            Law::Sinusoidal { v_max, .. } => v_max.abs(),
            Law::Series(s) => s.peak_speed(),
            Law::Solitary(s) => s.c * s.height / (s.depth + s.height),
            Law::Flap(f) => f.arm * f.amplitude * f.omega,
            Law::Elevation(e) => e.peak_speed(),
        }
    }
}

/// One line for `runup check`: the law, its parameters and what they imply.
impl std::fmt::Display for Motion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.law {
            Law::Sinusoidal { v_max, omega } => write!(
                f,
                "sinusoidal piston (eq. 7), v_max = {v_max} m/s, f = {:.4}",
                omega * 2.0 / PI
            )?,
            Law::Series(s) => write!(
                f,
                "series piston, {} rows over [{}, {}] s, final displacement {:.4} m, peak {:.4} m/s",
                s.t.len(),
                s.t[0],
                s.t[s.t.len() - 1],
                s.x[s.x.len() - 1],
                s.peak_speed()
            )?,
            Law::Solitary(s) => write!(
                f,
                "solitary piston (Goring 1978), H = {} m in d = {} m: c = {:.4} m/s, stroke \
                 {:.4} m over {:.4} s, crest leaves the paddle at {:.4} s",
                s.height,
                s.depth,
                s.c,
                s.stroke(),
                s.duration(),
                s.crest_time()
            )?,
            Law::Flap(fl) => write!(
                f,
                "flap, θ_max = {} rad, period {:.4} s, hinge at z = {:.4} m, top speed {:.4} m/s",
                fl.amplitude,
                2.0 * PI / fl.omega,
                fl.hinge.z,
                self.peak_speed()
            )?,
            Law::Elevation(e) => write!(f, "{e}")?,
        }
        if self.stop_time.is_finite() {
            write!(f, "; stops at {} s", self.stop_time)?;
        }
        Ok(())
    }
}
