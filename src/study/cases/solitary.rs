//! The solitary wave: its parameters and its probe (celerity and height along the flume).

use super::geometry::{column_level, tank_and_block};
use crate::study::probe::Probe;
use anyhow::{bail, Result};
use runup_diagnostics::metrics;
use runup_scene::Prepared;
use runup_solver::Solver;
use runup_state::{Generated, Kind, Vec3};
use serde::{Deserialize, Serialize};

/// `case = "solitary"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Solitary {
    /// Wave height A as a fraction of the still-water depth h.
    pub height: f64,
    /// Initial crest position x₀ \[m\].
    pub crest: f64,
    /// Propagation distance of the gauges past x₀ \[m\].
    pub distance: f64,
}

/// Solitary-wave celerity and height.
pub(super) struct SolitaryProbe {
    depth: f64,
    amp: f64,
    crest: f64,
    celerity: f64,
    k: f64,
    length: f64,
    width: f64,
    dp: f64,
    two_d: bool,
    cfg: runup_solver::SolverConfig,
    sound_speed: f64,
    gauges: Vec<f64>,
    times: Vec<f64>,
    readings: Vec<Vec<(f64, f64)>>,
}

impl SolitaryProbe {
    pub(super) fn new(p: &Prepared, w: &Solitary) -> Result<Self> {
        let (size, lo, hi) = tank_and_block(p, "solitary")?;
        if lo[0] != 0.0 || hi[0] != size[0] || lo[2] != 0.0 {
            bail!(
                "reference case solitary: the first water block must span the tank's length from \
                 its floor (min = [0, 0, 0], max = [Lx, Ly, h]); it is {lo:?}..{hi:?}"
            );
        }
        let depth = hi[2];
        let amp = w.height * depth;
        let g = p.scene.solver.gravity;
        let k = (3.0 * amp / (4.0 * depth.powi(3))).sqrt();
        let half = (20f64.sqrt()).acosh() / k;
        if w.crest < half || w.crest + w.distance + half > size[0] {
            bail!(
                "reference case solitary: the wave (half-length {half:.3} m where η = A/20) must \
                 fit between the walls: crest − half ≥ 0 and crest + distance + half ≤ {} m",
                size[0]
            );
        }
        let celerity = metrics::solitary_celerity(depth, amp, g);
        let gauges: Vec<f64> = (0..5)
            .map(|j| w.crest + w.distance * j as f64 / 4.0)
            .collect();
        let end = 1.3 * w.distance / celerity;
        let n = (end / 0.0025).ceil() as usize;
        let times = (0..=n).map(|j| end * j as f64 / n as f64).collect();
        Ok(Self {
            depth,
            amp,
            crest: w.crest,
            celerity,
            k,
            length: size[0],
            width: size[1],
            dp: p.generated.fluid_spacing,
            two_d: p.generated.dimensions == 2,
            cfg: p.scene.solver.clone(),
            sound_speed: p.derived.sound_speed,
            readings: vec![Vec::new(); gauges.len()],
            gauges,
            times,
        })
    }
}

impl Probe for SolitaryProbe {
    /// Replaces the still water by the wave: each column x of water h + η(x),
    /// η = A sech²(k(x − x₀)), filled with n = round((h + η)/dp) particles of height
    /// (h + η)/n at hydrostatic density, moving at u = c η/(h + η).
    fn initialise(&self, gen: &mut Generated) {
        let kinds = gen.particles.kind.clone();
        gen.particles.retain(|i| kinds[i] != Kind::Fluid);
        let rho0 = gen.rho0;
        let dp = self.dp;
        let nx = (self.length / dp).round() as usize;
        let ys: Vec<f64> = if self.two_d {
            vec![0.0]
        } else {
            let ny = (self.width / dp).round() as usize;
            (0..ny).map(|j| (j as f64 + 0.5) * dp).collect()
        };
        let area = if self.two_d { dp } else { dp * dp };
        for i in 0..nx {
            let x = (i as f64 + 0.5) * dp;
            let eta = self.amp / (self.k * (x - self.crest)).cosh().powi(2);
            let depth = self.depth + eta;
            let n = (depth / dp).round().max(1.0) as usize;
            let dz = depth / n as f64;
            let u = self.celerity * eta / depth;
            for &y in &ys {
                for l in 0..n {
                    let z = (l as f64 + 0.5) * dz;
                    let rho = runup_solver::hydrostatic_density(
                        &self.cfg,
                        rho0,
                        self.sound_speed,
                        depth - z,
                    );
                    gen.particles.push(
                        Kind::Fluid,
                        Vec3::new(x, y, z),
                        Vec3::new(u, 0.0, 0.0),
                        rho,
                        rho0 * area * dz,
                    );
                }
            }
        }
    }
    fn times(&self) -> Vec<f64> {
        self.times.clone()
    }
    fn observe(&mut self, k: usize, s: &Solver) {
        let q = s.particles();
        for (j, &x) in self.gauges.iter().enumerate() {
            self.readings[j].push((self.times[k], column_level(q, x, self.dp)));
        }
    }
    fn metrics(&self) -> Vec<f64> {
        let arrivals: Option<Vec<(f64, f64)>> = self
            .gauges
            .iter()
            .zip(&self.readings)
            .map(|(&x, r)| metrics::peak(r).map(|(t, _)| (x, t)))
            .collect();
        let c = arrivals.as_deref().and_then(metrics::celerity);
        let last = self.readings.last().and_then(|r| metrics::peak(r));
        vec![
            c.map_or(f64::NAN, |c| (c / self.celerity - 1.0).abs()),
            last.map_or(f64::NAN, |(_, h)| 1.0 - (h - self.depth) / self.amp),
        ]
    }
    /// The last gauge's surface elevation \[m\] against time \[s\].
    fn series(&self) -> Vec<(f64, f64)> {
        self.readings.last().cloned().unwrap_or_default()
    }
}
