//! The Lobovsky et al. (2014) dam break: its parameters, and its probe (water levels at four
//! probes and the pressure on the downstream wall, against the experiment's files).

use super::geometry::{column_level, fluid, tank_and_block};
use crate::study::probe::Probe;
use anyhow::{anyhow, bail, Context, Result};
use runup_diagnostics::metrics;
use runup_scene::Prepared;
use runup_solver::{CubicSpline, Solver};
use runup_state::Particles;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Lobovsky et al. (2014) water-level probes: name, x \[m\], file under the reference data.
const LOBOVSKY_PROBES: [(&str, f64, &str); 4] = [
    ("h1", 0.300, "Fig16_WaterLevels_H1_2.dat"),
    ("h2", 0.865, "Fig16_WaterLevels_H2_3.dat"),
    ("h3", 1.114, "Fig16_WaterLevels_H3_3.dat"),
    ("h4", 1.3625, "Fig16_WaterLevels_H4_4.dat"),
];

/// Lobovsky et al. (2014) pressure sensor 1 on the downstream wall: x, z \[m\].
const LOBOVSKY_SENSOR1: (f64, f64) = (1.6043, 0.003);

/// `case = "lobovsky"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Lobovsky {
    /// Simulated until t·sqrt(g/H) = this (the pressure record ends at 7.15).
    #[serde(default = "default_lobovsky_end")]
    pub end: f64,
}

fn default_lobovsky_end() -> f64 {
    7.0
}

/// The folder of the Lobovsky et al. (2014) files, from `RUNUP_REFERENCE_DATA`.
pub fn lobovsky_folder() -> Option<PathBuf> {
    std::env::var_os("RUNUP_REFERENCE_DATA")
        .map(|d| PathBuf::from(d).join("dam_break").join("lobovsky_2014"))
}

/// Reads a two-column whitespace file with `#` comments: (x, y) rows.
pub(super) fn read_columns(path: &Path) -> Result<(String, Vec<(f64, f64)>)> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read reference data {}", path.display()))?;
    let mut header = String::new();
    let mut rows = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let l = line.trim();
        if let Some(c) = l.strip_prefix('#') {
            if header.is_empty() {
                header = c.trim().to_string();
            }
            continue;
        }
        if l.is_empty() {
            continue;
        }
        let mut it = l.split_whitespace().map(str::parse::<f64>);
        match (it.next(), it.next()) {
            (Some(Ok(x)), Some(Ok(y))) => rows.push((x, y)),
            _ => bail!(
                "{}:{}: expected two numbers (t·sqrt(g/H), value), found {l:?}",
                path.display(),
                n + 1
            ),
        }
    }
    Ok((header, rows))
}

/// Lobovsky et al. (2014) water levels and wall pressure.
pub(super) struct LobovskyProbe {
    depth: f64,
    scale: f64,
    dp: f64,
    rho0: f64,
    gravity: f64,
    kernel: CubicSpline,
    times: Vec<f64>,
    levels: Vec<Vec<(f64, f64)>>,
    pressure: Vec<(f64, f64)>,
    reference_levels: Vec<Vec<(f64, f64)>>,
    reference_pressure: Vec<(f64, f64)>,
}

impl LobovskyProbe {
    pub(super) fn new(p: &Prepared, l: &Lobovsky) -> Result<Self> {
        let dir = lobovsky_folder().ok_or_else(|| {
            anyhow!(
                "reference case lobovsky reads the measurements from \
                 $RUNUP_REFERENCE_DATA/dam_break/lobovsky_2014/: set RUNUP_REFERENCE_DATA to the \
                 shared data folder (see its SOURCES.md)"
            )
        })?;
        let (size, lo, hi) = tank_and_block(p, "lobovsky")?;
        let close = |a: f64, b: f64| (a - b).abs() < 1e-6;
        if !(close(size[0], 1.61) && close(hi[0] - lo[0], 0.6) && close(hi[2] - lo[2], 0.3))
            || lo[0] != 0.0
        {
            bail!(
                "reference case lobovsky: the experiment's tank is 1.61 m long with a column \
                 0.6 m wide and 0.3 m high at x = 0; this scene's tank is {size:?}, its column \
                 {lo:?}..{hi:?}"
            );
        }
        let mut reference_levels = Vec::new();
        for (_, _, file) in LOBOVSKY_PROBES {
            reference_levels.push(read_columns(&dir.join(file))?.1);
        }
        // Sensor 1 is the file whose header says so.
        let mut reference_pressure = None;
        for k in 1..=5 {
            let path = dir.join(format!("Fig18_peak_event_5_sensors_{k}.dat"));
            let (header, rows) = read_columns(&path)?;
            if header == "sensor 1" {
                reference_pressure = Some(rows);
            }
        }
        let reference_pressure = reference_pressure.ok_or_else(|| {
            anyhow!(
                "{}: no Fig18_peak_event_5_sensors_*.dat has the header \"# sensor 1\"",
                dir.display()
            )
        })?;
        let (depth, g) = (0.3, p.scene.solver.gravity);
        let scale = (g / depth).sqrt();
        let n = (l.end / 0.02).ceil() as usize;
        let times = (0..=n)
            .map(|k| l.end * k as f64 / n as f64 / scale)
            .collect();
        Ok(Self {
            depth,
            scale,
            dp: p.generated.fluid_spacing,
            rho0: p.generated.rho0,
            gravity: g,
            kernel: CubicSpline::new(p.derived.h),
            times,
            levels: vec![Vec::new(); LOBOVSKY_PROBES.len()],
            pressure: Vec::new(),
            reference_levels,
            reference_pressure,
        })
    }

    /// Kernel-weighted (Shepard) mean fluid pressure around a wall point (x, z) \[Pa\], by the
    /// distance in the x–z plane (in 3D every y counts: the tank is read as a slab).
    fn wall_pressure(&self, q: &Particles, (x, z): (f64, f64)) -> f64 {
        let (mut w, mut wp) = (0.0, 0.0);
        let support = self.kernel.support();
        for i in fluid(q) {
            let dx = q.pos[i].x - x;
            let dz = q.pos[i].z - z;
            let r = (dx * dx + dz * dz).sqrt();
            if r < support {
                let wi = self.kernel.w(r) * q.mass[i] / q.rho[i];
                w += wi;
                wp += wi * q.pressure[i];
            }
        }
        if w > 0.0 {
            wp / w
        } else {
            0.0
        }
    }
}

impl Probe for LobovskyProbe {
    fn times(&self) -> Vec<f64> {
        self.times.clone()
    }
    fn observe(&mut self, k: usize, s: &Solver) {
        let q = s.particles();
        let tn = self.times[k] * self.scale;
        for (j, (_, x, _)) in LOBOVSKY_PROBES.iter().enumerate() {
            let h = column_level(q, *x, self.dp) / self.depth;
            self.levels[j].push((tn, h));
        }
        let p = self.wall_pressure(q, LOBOVSKY_SENSOR1) / (self.rho0 * self.gravity * self.depth);
        self.pressure.push((tn, p));
    }
    fn metrics(&self) -> Vec<f64> {
        let mut m: Vec<f64> = self
            .levels
            .iter()
            .zip(&self.reference_levels)
            .map(|(sim, r)| metrics::rms_error(sim, r).unwrap_or(f64::NAN))
            .collect();
        m.push(metrics::rms_error(&self.pressure, &self.reference_pressure).unwrap_or(f64::NAN));
        m
    }
}
