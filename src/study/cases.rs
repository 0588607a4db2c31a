//! The reference cases of `runup study`: what each measures in a run and which error metrics
//! it reports against which reference.
//!
//! A case reads its geometry from the prepared scene (so knobs may change it), optionally sets
//! the initial state ([`Probe::initialise`]), names the instants it samples, observes the
//! solver there and turns its samples into metrics with [`runup_diagnostics::metrics`].

use crate::scene::Prepared;
use anyhow::{anyhow, bail, Context, Result};
use runup_diagnostics::metrics;
use runup_particles::Generated;
use runup_solver::{CubicSpline, Solver};
use runup_state::{Kind, Particles, Vec3};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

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

/// Lobovsky et al. (2014) water-level probes: name, x \[m\], file under the reference data.
const LOBOVSKY_PROBES: [(&str, f64, &str); 4] = [
    ("h1", 0.300, "Fig16_WaterLevels_H1_2.dat"),
    ("h2", 0.865, "Fig16_WaterLevels_H2_3.dat"),
    ("h3", 1.114, "Fig16_WaterLevels_H3_3.dat"),
    ("h4", 1.3625, "Fig16_WaterLevels_H4_4.dat"),
];

/// Lobovsky et al. (2014) pressure sensor 1 on the downstream wall: x, z \[m\].
const LOBOVSKY_SENSOR1: (f64, f64) = (1.6043, 0.003);

/// A study's `[reference]`: the case and its parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "case", rename_all = "snake_case")]
pub enum Reference {
    /// Dam break (a tank with one water column at x = 0, width a, height 2a): surge front
    /// (largest x of any fluid particle) against Martin & Moyce (1952) and Koshizuka & Oka
    /// (1996), relative RMS over their measured instants that the tank can hold.
    DamBreak(DamBreak),
    /// Still water (a tank with one block filling its width): the pressure of every fluid
    /// particle against the exact hydrostatic profile of the Tait fluid, relative L2 over the
    /// sampled instants.
    Hydrostatic(Hydrostatic),
    /// Linear sloshing: the first standing mode of a tank given as an initial velocity field;
    /// period of the fluid's centre of mass from its zero crossings against
    /// ω² = g k tanh(k h).
    Sloshing(Sloshing),
    /// Lobovsky et al. (2014) dam break (H = 0.3 m, W = 0.6 m, tank 1.61 m): water levels at
    /// the four probes and the pressure at sensor 1, RMS against the measurements in
    /// `$RUNUP_REFERENCE_DATA/dam_break/lobovsky_2014/`.
    Lobovsky(Lobovsky),
    /// Solitary wave (Boussinesq profile built column by column in a tank of still water):
    /// celerity from its peak's arrival at five gauges over `distance`, and the height it
    /// keeps at the last, against sqrt(g (h + A)) and A.
    Solitary(Solitary),
    /// Solitary-wave runup on a plane beach (a tank with a floor profile and Goring's piston):
    /// the highest the water's edge climbs, against Synolakis' (1987) non-breaking law.
    Runup(super::runup::Runup),
}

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

/// What one case measures in one run.
pub trait Probe {
    /// Sets the initial state before the solver is built (e.g. a velocity field).
    fn initialise(&self, _gen: &mut Generated) {}
    /// The instants to observe, ascending \[s\].
    fn times(&self) -> Vec<f64>;
    /// Observes the solver, which stands at the instant `times()[k]`.
    fn observe(&mut self, k: usize, s: &Solver);
    /// The metrics, in the order of [`Reference::metric_names`] (NaN where not computable).
    fn metrics(&self) -> Vec<f64>;
    /// The observed series behind the first metric, (instant, value) in the case's units,
    /// for the self-convergence against the finest run (empty: none).
    fn series(&self) -> Vec<(f64, f64)> {
        Vec::new()
    }
}

impl Reference {
    /// The metric columns this case reports; the first is the one plotted and fitted.
    pub fn metric_names(&self) -> &'static [&'static str] {
        match self {
            Reference::DamBreak(_) => &["front_rms_mm", "front_rms_ko"],
            Reference::Hydrostatic(_) => &["pressure_l2", "max_speed_rel"],
            Reference::Sloshing(_) => &["period_error", "period_s"],
            Reference::Solitary(_) => &["celerity_error", "height_loss"],
            Reference::Runup(_) => &[
                "runup_error",
                "runup_rd",
                "law_rd",
                "toe_height",
                "runup_error_toe",
            ],
            Reference::Lobovsky(_) => &[
                "level_rms_h1",
                "level_rms_h2",
                "level_rms_h3",
                "level_rms_h4",
                "pressure_rms_s1",
            ],
        }
    }

    /// What each metric is, for the report.
    pub fn about(&self) -> &'static str {
        match self {
            Reference::DamBreak(_) => {
                "front_rms_mm, front_rms_ko: relative RMS of the surge front x/a against Martin & \
                 Moyce (1952, a = 2.25 in) and Koshizuka & Oka (1996), over their measured \
                 instants before the front reaches the far wall"
            }
            Reference::Hydrostatic(_) => {
                "pressure_l2: relative L2 error of the fluid particles' pressure against the exact \
                 hydrostatic profile of the Tait fluid (bed pressure ρ0 g H); max_speed_rel: \
                 largest |v| / sqrt(gH) at the sampled instants"
            }
            Reference::Sloshing(_) => {
                "period_error: |T − T_lin| / T_lin of the first sloshing mode, T from a \
                 least-squares fit of the zero crossings of the fluid's centre of mass, T_lin \
                 from ω² = g k tanh(k h); period_s: T"
            }
            Reference::Solitary(_) => {
                "celerity_error: |c / sqrt(g(h + A)) − 1|, c the least-squares speed of the \
                 peak's arrival at five gauges over the distance; height_loss: 1 − (peak − h)/A \
                 at the last gauge (gauge: top of the fluid column within dp, + dp/2)"
            }
            Reference::Runup(_) => {
                "runup_error: |R/R_law − 1|, R the highest elevation above still water of the \
                 water's edge on the beach (bed under the sheet's last particle in touch with \
                 it), R_law = 2.831 √(cot β) (H/d)^{5/4} d (Synolakis 1987) for the piston's H; \
                 runup_rd, law_rd: R/d and R_law/d; toe_height: the highest surface at the \
                 beach's toe over H; runup_error_toe: |R/R_law − 1| with the H measured at the \
                 toe"
            }
            Reference::Lobovsky(_) => {
                "level_rms_hN: RMS of h/H against Lobovsky et al. (2014) probe HN; \
                 pressure_rms_s1: RMS of p/(ρ0 g H) at sensor 1 (x = 1.6043 m, z = 3 mm), \
                 both over their records up to the end time"
            }
        }
    }

    /// Checks the parameters (not the scene); errors name the key.
    pub fn validate(&self) -> Result<()> {
        match self {
            Reference::DamBreak(_) | Reference::Lobovsky(_) => Ok(()),
            Reference::Runup(r) => r.validate(),
            Reference::Solitary(w) => {
                if !(w.height > 0.0 && w.height <= 0.6) {
                    bail!("reference.height = {}: A/h in (0, 0.6]", w.height);
                }
                if !(w.crest > 0.0 && w.distance > 0.0) {
                    bail!("reference.crest and reference.distance must be positive [m]");
                }
                Ok(())
            }
            Reference::Hydrostatic(h) => {
                if !(h.from >= 0.0 && h.to >= h.from && h.to.is_finite()) {
                    bail!(
                        "reference.from = {}, reference.to = {}: need 0 ≤ from ≤ to",
                        h.from,
                        h.to
                    );
                }
                if h.samples == 0 {
                    bail!("reference.samples = 0: sample at least one instant");
                }
                Ok(())
            }
            Reference::Sloshing(s) => {
                if !(s.amplitude > 0.0 && s.amplitude < 0.5) {
                    bail!(
                        "reference.amplitude = {}: a fraction of the depth in (0, 0.5)",
                        s.amplitude
                    );
                }
                if !(s.periods >= 1.5 && s.periods.is_finite()) {
                    bail!(
                        "reference.periods = {}: at least 1.5 (three zero crossings)",
                        s.periods
                    );
                }
                Ok(())
            }
        }
    }

    /// The probe of one run of the prepared scene; errors say what the scene lacks.
    pub fn probe(&self, p: &Prepared) -> Result<Box<dyn Probe>> {
        match self {
            Reference::DamBreak(_) => Ok(Box::new(FrontProbe::new(p)?)),
            Reference::Hydrostatic(h) => Ok(Box::new(PressureProbe::new(p, h)?)),
            Reference::Sloshing(s) => Ok(Box::new(SloshProbe::new(p, s)?)),
            Reference::Lobovsky(l) => Ok(Box::new(LobovskyProbe::new(p, l)?)),
            Reference::Solitary(w) => Ok(Box::new(SolitaryProbe::new(p, w)?)),
            Reference::Runup(r) => r.probe(p),
        }
    }
}

/// The scene's tank and its first water block: (tank size, block min, block max).
fn tank_and_block(p: &Prepared, case: &str) -> Result<([f64; 3], [f64; 3], [f64; 3])> {
    let tank = p.scene.particles.tank.as_ref().ok_or_else(|| {
        anyhow!("reference case {case} needs a tank scene (particles.setup = \"tank\")")
    })?;
    let b = tank
        .fluid
        .first()
        .ok_or_else(|| anyhow!("reference case {case}: particles.tank.fluid is empty"))?;
    Ok((tank.size, b.min, b.max))
}

fn fluid(q: &Particles) -> impl Iterator<Item = usize> + '_ {
    (0..q.len()).filter(|&i| q.kind[i] == Kind::Fluid)
}

/// Dam-break surge front.
struct FrontProbe {
    a: f64,
    scale: f64,
    /// (T, reference Z, which: 0 MM, 1 KO), by T.
    points: Vec<(f64, f64, usize)>,
    /// Measured Z at each point.
    front: Vec<f64>,
}

impl FrontProbe {
    fn new(p: &Prepared) -> Result<Self> {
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
struct PressureProbe {
    times: Vec<f64>,
    exact: metrics::TaitHydrostatic,
    pairs: Vec<(f64, f64)>,
    vmax: f64,
    scale: f64,
}

impl PressureProbe {
    fn new(p: &Prepared, h: &Hydrostatic) -> Result<Self> {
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
struct SloshProbe {
    length: f64,
    depth: f64,
    amplitude: f64,
    gravity: f64,
    period: f64,
    times: Vec<f64>,
    xcm: Vec<(f64, f64)>,
}

impl SloshProbe {
    fn new(p: &Prepared, s: &Sloshing) -> Result<Self> {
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

/// The folder of the Lobovsky et al. (2014) files, from `RUNUP_REFERENCE_DATA`.
pub fn lobovsky_folder() -> Option<PathBuf> {
    std::env::var_os("RUNUP_REFERENCE_DATA")
        .map(|d| PathBuf::from(d).join("dam_break").join("lobovsky_2014"))
}

/// Reads a two-column whitespace file with `#` comments: (x, y) rows.
fn read_columns(path: &Path) -> Result<(String, Vec<(f64, f64)>)> {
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
struct LobovskyProbe {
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
    fn new(p: &Prepared, l: &Lobovsky) -> Result<Self> {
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

/// Water level at x over a floor at z = 0: the top of the fluid column connected to the floor
/// (particles within dp of x in x, stacked with gaps under 1.5 dp), plus dp/2; 0 if dry.
fn column_level(q: &Particles, x: f64, dp: f64) -> f64 {
    let mut z: Vec<f64> = fluid(q)
        .filter(|&i| (q.pos[i].x - x).abs() < dp)
        .map(|i| q.pos[i].z)
        .collect();
    z.sort_by(f64::total_cmp);
    let mut top = None;
    for &zi in &z {
        let limit = top.map_or(1.5 * dp, |t: f64| t + 1.5 * dp);
        if zi > limit {
            break;
        }
        top = Some(zi);
    }
    top.map_or(0.0, |t| t + 0.5 * dp)
}

/// Solitary-wave celerity and height.
struct SolitaryProbe {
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
    fn new(p: &Prepared, w: &Solitary) -> Result<Self> {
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
