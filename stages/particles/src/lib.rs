//! Particle generation: boundary particles on the terrain surface (or a tank), a fluid lattice
//! filling the water at hydrostatic density, domain walls and a piston wave-maker.
//!
//! The stage owns the scene's `[particles]` and `[wavemaker]` sections.

mod bed;
mod coast;
mod config;
mod fill;
mod lattice;
mod mesh;
mod ocean;
mod placement;
mod record;
mod solids;
mod tank;
mod transect;
mod wavemaker;

pub use config::{
    AimConfig, FloorSampling, FluidBox, LineFrame, ParticlesConfig, Setup, TankConfig, WallsConfig,
    WavemakerConfig,
};
pub use lattice::Clearance;
pub use mesh::Mesh;
pub use placement::mean_shoreline;
pub use record::{parse_elevation, piston_transfer, read_elevation, wavenumber_depth};
pub use solids::{validate_floor, Axis, Floor, Shape, ShapeKind, SolidConfig};
pub use transect::{flume, TransectConfig};
pub use wavemaker::{build_motion, parse_series, read_series, MotionKind, Paddle, WavemakerError};

use runup_dem::Dem;
use runup_state::{Generated, Kind, Motion, Particles, PistonLine, Vec3};

/// Errors from particle generation.
#[derive(Debug, thiserror::Error)]
pub enum GenerateError {
    /// A `coast` setup was given no DEM.
    #[error("particles.setup = \"coast\" needs a [dem] section naming the terrain file")]
    MissingDem,
    /// The generated scene would have no fluid.
    #[error("no fluid particles were generated: {0}")]
    NoFluid(String),
    /// The wave-maker line is degenerate.
    #[error("wavemaker.start and wavemaker.end must differ (they define the piston's line)")]
    DegenerateWavemaker,
    /// The wave-maker's motion cannot be built (series file, parameters).
    #[error(transparent)]
    Wavemaker(#[from] WavemakerError),
    /// The wave-maker cannot be placed as the scene asks.
    #[error("{0}")]
    Placement(String),
}

/// Generates the particles of a scene. `dem` is required for [`Setup::Coast`]; `wavemaker`
/// is the scene's section with its motion (from [`motion`]).
///
/// `hydrostatic` maps a depth below the free surface \[m\] to the initial density (the solver's
/// equation of state inverted at ρ0·g·depth), so this stage does not depend on the solver.
/// `support` is the kernel's support radius 2h \[m\]: walls, seabed and piston are stacked that
/// deep so fluid next to them has a full kernel support.
pub fn generate(
    cfg: &ParticlesConfig,
    wavemaker: Option<(&WavemakerConfig, &Motion)>,
    dem: Option<&Dem>,
    hydrostatic: &dyn Fn(f64) -> f64,
    support: f64,
) -> Result<Generated, GenerateError> {
    let (w, m) = (wavemaker.map(|x| x.0), wavemaker.map(|x| x.1));
    if let Some(f) = flume(cfg, dem)? {
        return generate(&f, wavemaker, None, hydrostatic, support);
    }
    let mut g = match (cfg.setup, &cfg.tank) {
        (Setup::Coast, _) => {
            let dem = dem.ok_or(GenerateError::MissingDem)?;
            coast::generate(cfg, w, m, dem, hydrostatic, support)
        }
        (Setup::Tank, Some(tank)) => tank::generate(cfg, tank, w, m, hydrostatic, support),
        (Setup::Tank, None) => Err(GenerateError::NoFluid(
            "particles.setup = \"tank\" needs a [particles.tank] section".into(),
        )),
    }?;
    g.report.warnings.extend(cfg.thin_walls_warning(support));
    Ok(g)
}

/// Where the paddle of `w` stands: a point of its line at the still-water level, its stroke
/// normal and the still-water depth in front of it. Tank: the level is the top of the fluid box
/// under the line's midpoint (else the highest box top) over the floor z = 0. Coast: the level
/// is `particles.sea_level` and the depth the mean of sea level − terrain over the line's nodes
/// (at the boundary spacing) that lie under water.
pub fn paddle(
    cfg: &ParticlesConfig,
    w: &WavemakerConfig,
    dem: Option<&Dem>,
) -> Result<Paddle, GenerateError> {
    if let Some(f) = flume(cfg, dem)? {
        return paddle(&f, w, None);
    }
    let line = match cfg.setup {
        Setup::Coast => placement::piston_line(w, dem, cfg.sea_level)?,
        Setup::Tank => placement::piston_line(w, None, water_depth(cfg, None))?,
    };
    let normal = stroke_normal(&line)?;
    let a = Vec3::new(line.start[0], line.start[1], 0.0);
    let b = Vec3::new(line.end[0], line.end[1], 0.0);
    let mid = (a + b) * 0.5;
    let (level, depth) = match (cfg.setup, &cfg.tank, dem) {
        (Setup::Tank, Some(t), _) => {
            let bed = Floor::new(&t.floor).at(mid.x);
            let under = t
                .fluid
                .iter()
                .filter(|f| (0..2).all(|c| f.min[c] <= mid[c] && mid[c] <= f.max[c]))
                .map(|f| f.max[2])
                .fold(f64::NEG_INFINITY, f64::max);
            let level = if under.is_finite() {
                under
            } else {
                water_depth(cfg, dem)
            };
            (level, level - bed)
        }
        (Setup::Coast, _, Some(d)) => {
            let sea = cfg.sea_level;
            let len = (b - a).norm();
            let wet: Vec<f64> = lattice::nodes(0.0, len, cfg.boundary_spacing())
                .map(|s| a + (b - a) * (s / len))
                .filter_map(|q| d.height_at(q.x, q.y))
                .filter(|&z| z < sea)
                .map(|z| sea - z)
                .collect();
            let depth = if wet.is_empty() {
                0.0
            } else {
                wet.iter().sum::<f64>() / wet.len() as f64
            };
            (sea, depth)
        }
        _ => (0.0, 0.0),
    };
    Ok(Paddle {
        origin: Vec3::new(a.x, a.y, level),
        normal,
        depth,
    })
}

/// The motion of the scene's wave-maker `w` (reads the series file of `motion = "series"`);
/// `gravity` [m/s²] is the solver's.
pub fn motion(
    cfg: &ParticlesConfig,
    w: &WavemakerConfig,
    dem: Option<&Dem>,
    gravity: f64,
) -> Result<Motion, GenerateError> {
    let paddle = paddle(cfg, w, dem)?;
    Ok(build_motion(w, &paddle, gravity)?)
}

/// Appends a boundary or piston particle at rest at `q`, at density ρ0 and mass ρ0·bs³.
pub(crate) fn push_wall(p: &mut Particles, kind: Kind, q: Vec3, cfg: &ParticlesConfig) {
    let mass = cfg.rho0 * cfg.boundary_spacing().powi(i32::from(cfg.dimensions));
    p.push(kind, q, Vec3::zeros(), cfg.rho0, mass);
}

/// Height of the water column the scene starts with \[m\]: for a coast, sea level above the
/// lowest terrain; for a tank, the highest fluid box top. [`Generated::water_depth`] holds it.
pub fn water_depth(cfg: &ParticlesConfig, dem: Option<&Dem>) -> f64 {
    if let Ok(Some(f)) = flume(cfg, dem) {
        return water_depth(&f, None);
    }
    match (cfg.setup, &cfg.tank, dem) {
        (Setup::Tank, Some(t), _) => t.fluid.iter().map(|b| b.max[2]).fold(0.0, f64::max),
        (Setup::Coast, _, Some(d)) => (cfg.sea_level - d.z_range().0).max(0.0),
        _ => 0.0,
    }
}

/// Whether `q` lies behind the piston's face: on the back side of its line and within its
/// span, unless the scene keeps water behind it (`wavemaker.water_behind`).
pub(crate) fn shadowed(
    w: &WavemakerConfig,
    line: &PistonLine,
    start: &Vec3,
    normal: &Vec3,
    q: &Vec3,
) -> bool {
    if w.water_behind {
        return false;
    }
    let d = q - start;
    let along = Vec3::new(normal.y, -normal.x, 0.0);
    let len =
        ((line.end[0] - line.start[0]).powi(2) + (line.end[1] - line.start[1]).powi(2)).sqrt();
    let s = d.dot(&along);
    d.dot(normal) < 0.0 && (0.0..=len).contains(&s)
}

/// The left-hand horizontal normal of the line start → end (the piston's stroke direction).
pub(crate) fn stroke_normal(line: &PistonLine) -> Result<Vec3, GenerateError> {
    let d = Vec3::new(
        line.end[0] - line.start[0],
        line.end[1] - line.start[1],
        0.0,
    );
    let n = d.norm();
    if n.is_nan() || n <= 0.0 {
        return Err(GenerateError::DegenerateWavemaker);
    }
    Ok(Vec3::new(-d.y / n, d.x / n, 0.0))
}
