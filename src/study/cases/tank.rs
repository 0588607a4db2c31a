//! The tank cases (dam break, hydrostatic, sloshing): their parameters, the measured dam-break
//! surge fronts, and their probes.

use super::geometry::{fluid, tank_and_block};
use crate::study::probe::Probe;
use anyhow::{bail, Result};
use runup_diagnostics::metrics;
use runup_scene::Prepared;
use runup_solver::Solver;
use runup_state::{Generated, Kind, Vec3};
use serde::{Deserialize, Serialize};

/// Martin & Moyce (1952), Fig. 3, n² = 2 (column height 2a), a = 2.25 in: surge front,
/// T = t·sqrt(2g/a), Z = x/a. Digitised by the PySPH authors (pypr/pysph,
/// `pysph/examples/db_exp_data.py`, BSD-3), as in
/// `shared/data/dam_break/martin_moyce_1952_a225in.txt` (its first 10 points, to Z = 10).
pub const MARTIN_MOYCE: [(f64, f64); 10] = [
    (0.832, 1.217),
    (1.219, 1.474),
    (1.997, 2.292),
    (2.547, 2.995),
    (3.345, 4.134),
    (4.034, 4.944),
    (4.418, 5.881),
    (5.091, 6.980),
    (5.685, 7.945),
    (6.306, 8.966),
];

/// Koshizuka & Oka (1996), the MPS paper's dam-break experiment (column width L, height 2L):
/// surge front, T = t·sqrt(2g/L), Z = x/L. Digitised by the PySPH authors (pypr/pysph,
/// `pysph/examples/db_exp_data.py`, BSD-3), as in
/// `shared/data/dam_break/koshizuka_oka_1996_front.txt` (without the T = 0 point).
pub const KOSHIZUKA_OKA: [(f64, f64); 8] = [
    (0.381, 1.111),
    (0.769, 1.252),
    (1.153, 1.505),
    (1.537, 1.892),
    (1.935, 2.241),
    (2.323, 2.615),
    (2.719, 3.003),
    (3.096, 3.624),
];

/// `case = "dam_break"`: no parameters (the column is the scene's first fluid block).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DamBreak {}

/// `case = "hydrostatic"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Hydrostatic {
    /// First sampled instant \[s\].
    pub from: f64,
    /// Last sampled instant \[s\].
    pub to: f64,
    /// Instants sampled, evenly from `from` to `to` (≥ 1).
    #[serde(default = "default_samples")]
    pub samples: usize,
}

fn default_samples() -> usize {
    5
}

/// `case = "sloshing"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sloshing {
    /// Wave amplitude at the walls as a fraction of the depth (linear: small).
    #[serde(default = "default_amplitude")]
    pub amplitude: f64,
    /// Linear periods simulated (≥ 1.5, for three zero crossings).
    #[serde(default = "default_periods")]
    pub periods: f64,
}

fn default_amplitude() -> f64 {
    0.05
}

fn default_periods() -> f64 {
    3.0
}

/// Dam-break surge front.
pub(super) struct FrontProbe {
    a: f64,
    scale: f64,
    /// (T, reference Z, which: 0 MM, 1 KO), by T.
    points: Vec<(f64, f64, usize)>,
    /// Measured Z at each point.
    front: Vec<f64>,
}

impl FrontProbe {
    pub(super) fn new(p: &Prepared) -> Result<Self> {
        let (size, lo, hi) = tank_and_block(p, "dam_break")?;
        let a = hi[0] - lo[0];
        if lo[0] != 0.0 || (hi[2] - lo[2] - 2.0 * a).abs() > 1e-9 * a {
            bail!(
                "reference case dam_break: the first water block must stand at x = 0 with height \
                 twice its width (Martin & Moyce's n² = 2); it is {:?}..{:?}",
                lo,
                hi
            );
        }
        let g = p.scene.solver.gravity;
        // Keep the front a/4 clear of the far wall (the same instants at every spacing).
        let reach = size[0] / a - 0.25;
        let mut points: Vec<(f64, f64, usize)> = MARTIN_MOYCE
            .iter()
            .map(|&(t, z)| (t, z, 0))
            .chain(KOSHIZUKA_OKA.iter().map(|&(t, z)| (t, z, 1)))
            .filter(|&(_, z, _)| z < reach)
            .collect();
        points.sort_by(|x, y| x.0.total_cmp(&y.0));
        if points.is_empty() {
            bail!(
                "reference case dam_break: the tank (x ≤ {} m) is too short",
                size[0]
            );
        }
        Ok(Self {
            a,
            scale: (2.0 * g / a).sqrt(),
            front: vec![f64::NAN; points.len()],
            points,
        })
    }

    fn rms(&self, which: usize) -> f64 {
        let sim: Vec<(f64, f64)> = self
            .points
            .iter()
            .zip(&self.front)
            .filter(|(p, _)| p.2 == which)
            .map(|(p, &z)| (p.0, z))
            .collect();
        let reference: Vec<(f64, f64)> = self
            .points
            .iter()
            .filter(|p| p.2 == which)
            .map(|p| (p.0, p.1))
            .collect();
        metrics::rms_relative_error(&sim, &reference).unwrap_or(f64::NAN)
    }
}

impl Probe for FrontProbe {
    fn times(&self) -> Vec<f64> {
        self.points.iter().map(|p| p.0 / self.scale).collect()
    }
    fn observe(&mut self, k: usize, s: &Solver) {
        let q = s.particles();
        let x = fluid(q).map(|i| q.pos[i].x).fold(0.0, f64::max);
        self.front[k] = x / self.a;
    }
    fn metrics(&self) -> Vec<f64> {
        vec![self.rms(0), self.rms(1)]
    }
    /// The front Z = x/a at each instant T = t·sqrt(2g/a).
    fn series(&self) -> Vec<(f64, f64)> {
        self.points
            .iter()
            .zip(&self.front)
            .map(|(p, &z)| (p.0, z))
            .collect()
    }
}

/// Hydrostatic pressure profile.
pub(super) struct PressureProbe {
    times: Vec<f64>,
    exact: metrics::TaitHydrostatic,
    pairs: Vec<(f64, f64)>,
    vmax: f64,
    scale: f64,
}

impl PressureProbe {
    pub(super) fn new(p: &Prepared, h: &Hydrostatic) -> Result<Self> {
        let (size, lo, hi) = tank_and_block(p, "hydrostatic")?;
        let full = lo[0] == 0.0
            && hi[0] == size[0]
            && lo[2] == 0.0
            && (p.generated.dimensions == 2 || (lo[1] == 0.0 && hi[1] == size[1]));
        if !full {
            bail!(
                "reference case hydrostatic: the first water block must fill the tank's floor \
                 (min = [0, 0, 0], max = [Lx, Ly, H]); it is {lo:?}..{hi:?}"
            );
        }
        let depth = hi[2];
        let s = &p.scene.solver;
        let n = h.samples;
        let times = (0..n)
            .map(|k| {
                if n == 1 {
                    h.to
                } else {
                    h.from + (h.to - h.from) * k as f64 / (n - 1) as f64
                }
            })
            .collect();
        Ok(Self {
            times,
            exact: metrics::TaitHydrostatic::column(
                p.generated.rho0,
                s.gravity,
                s.gamma,
                p.derived.sound_speed,
                depth,
            ),
            pairs: Vec::new(),
            vmax: 0.0,
            scale: (s.gravity * depth).sqrt(),
        })
    }
}

impl Probe for PressureProbe {
    fn times(&self) -> Vec<f64> {
        self.times.clone()
    }
    fn observe(&mut self, _k: usize, s: &Solver) {
        let q = s.particles();
        for i in fluid(q) {
            self.pairs
                .push((q.pressure[i], self.exact.pressure(q.pos[i].z)));
            self.vmax = self.vmax.max(q.vel[i].norm());
        }
    }
    fn metrics(&self) -> Vec<f64> {
        vec![
            metrics::relative_l2(self.pairs.iter().copied()).unwrap_or(f64::NAN),
            self.vmax / self.scale,
        ]
    }
}

/// Linear sloshing period from the centre of mass.
pub(super) struct SloshProbe {
    length: f64,
    depth: f64,
    amplitude: f64,
    gravity: f64,
    period: f64,
    times: Vec<f64>,
    xcm: Vec<(f64, f64)>,
}

impl SloshProbe {
    pub(super) fn new(p: &Prepared, s: &Sloshing) -> Result<Self> {
        let (size, lo, hi) = tank_and_block(p, "sloshing")?;
        if lo[0] != 0.0 || hi[0] != size[0] || lo[2] != 0.0 {
            bail!(
                "reference case sloshing: the first water block must span the tank's length from \
                 its floor (min = [0, _, 0], max = [Lx, _, h]); it is {lo:?}..{hi:?}"
            );
        }
        let (length, depth, g) = (size[0], hi[2], p.scene.solver.gravity);
        let period = metrics::linear_wave_period(length, depth, 1, g);
        let n = (s.periods * 40.0).ceil() as usize;
        let times = (0..=n)
            .map(|k| s.periods * period * k as f64 / n as f64)
            .collect();
        Ok(Self {
            length,
            depth,
            amplitude: s.amplitude * depth,
            gravity: g,
            period,
            times,
            xcm: Vec::new(),
        })
    }
}

impl Probe for SloshProbe {
    /// The first mode's velocity at the instant its surface η = a cos(kx) sin(ωt) is flat:
    /// u = −aω sin(kx) cosh(kz)/sinh(kh), w = aω cos(kx) sinh(kz)/sinh(kh), z above the bed.
    fn initialise(&self, gen: &mut Generated) {
        let k = std::f64::consts::PI / self.length;
        let omega = (self.gravity * k * (k * self.depth).tanh()).sqrt();
        let c = self.amplitude * omega / (k * self.depth).sinh();
        let q = &mut gen.particles;
        for i in 0..q.len() {
            if q.kind[i] == Kind::Fluid {
                let (x, z) = (q.pos[i].x, q.pos[i].z);
                q.vel[i] = Vec3::new(
                    -c * (k * x).sin() * (k * z).cosh(),
                    0.0,
                    c * (k * x).cos() * (k * z).sinh(),
                );
            }
        }
    }
    fn times(&self) -> Vec<f64> {
        self.times.clone()
    }
    fn observe(&mut self, k: usize, s: &Solver) {
        let q = s.particles();
        let (mut m, mut mx) = (0.0, 0.0);
        for i in fluid(q) {
            m += q.mass[i];
            mx += q.mass[i] * q.pos[i].x;
        }
        self.xcm.push((self.times[k], mx / m));
    }
    fn metrics(&self) -> Vec<f64> {
        // The centre of mass swings about its initial position (the lattice is symmetric).
        let level = self.xcm.first().map_or(0.5 * self.length, |p| p.1);
        match metrics::zero_crossing_period(&self.xcm, level) {
            Some(f) => vec![(f.period - self.period).abs() / self.period, f.period],
            None => vec![f64::NAN, f64::NAN],
        }
    }
    /// The centre of mass x \[m\] at each instant \[s\].
    fn series(&self) -> Vec<(f64, f64)> {
        self.xcm.clone()
    }
}
