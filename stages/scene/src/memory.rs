//! The memory a scene will need, estimated from its keys before anything is generated, and the
//! refusal of a scene that would not fit (`--max-memory`, else the machine's memory).
//!
//! The counts are lattice counts in f64 (so a spacing of 1e-300 gives a huge number, not an
//! overflow): the fluid boxes' (or, on a coast, the water column's) volume over dp³, the tank's
//! walls and floor (or the DEM's area) over bs² times the wall layers, and the inundation
//! grid's cells. Bytes per particle are those measured on each path (`runup check`'s "solver
//! arrays" plus the generation's copies), so the estimate is within a factor of about 2.

use crate::config::Scene;
use runup_dem::Dem;
use runup_particles::Setup;
use runup_solver::PairPrecision;

/// Solver bytes per particle on the f32 path (measured 166 B of arrays, 360 B of resident
/// memory per particle in a 171k-particle tank, 2026-12-24).
const F32_BYTES: f64 = 400.0;
/// Solver bytes per particle on the f64 path besides the neighbour lists.
const F64_BYTES: f64 = 300.0;
/// Bytes of the f64 path's neighbour lists per neighbour (measured 1,339 B of arrays per
/// particle at 79 neighbours in the same tank).
const LIST_BYTES: f64 = 14.0;
/// Bytes a boundary particle holds on the f64 path (no neighbour list of its own: measured
/// ~190 B in the default scene, 93% of whose particles are boundary).
const F64_BOUNDARY_BYTES: f64 = 200.0;
/// Bytes an inundation cell holds (the accumulators and the maps written at the end).
const CELL_BYTES: f64 = 64.0;

/// What a scene will hold, estimated before it is generated.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// Fluid particles (lattice count).
    pub fluid: f64,
    /// Boundary particles (walls, floor, terrain: area over bs² times the layers).
    pub boundary: f64,
    /// Cells of the inundation grid (0 without one).
    pub cells: f64,
    /// Bytes per fluid particle on the scene's path.
    pub per_fluid: f64,
    /// Bytes per boundary particle on the scene's path.
    pub per_boundary: f64,
    /// Total bytes.
    pub bytes: f64,
}

/// Estimates what `scene` will hold (`dem`: the prepared DEM of a coast).
pub fn estimate(scene: &Scene, dem: Option<&Dem>) -> Estimate {
    let pc = &scene.particles;
    let dp = pc.fluid_spacing;
    let bs = pc.boundary_spacing();
    let h = scene.solver.smoothing_length(dp);
    let layers = (2.0 * h / bs).ceil().max(1.0);
    // A tank's floor and walls (`particles.wall_layers`).
    let walls = pc.wall_layers(2.0 * h) as f64;
    let flat = pc.dimensions == 2;
    let (mut fluid, mut boundary, mut area) = (0.0, 0.0, 0.0);
    match (pc.setup, &pc.tank, dem) {
        (Setup::Tank, Some(t), _) => {
            let [sx, sy, sz] = t.size;
            for b in &t.fluid {
                let n = |k: usize| ((b.max[k] - b.min[k]) / dp).max(0.0);
                fluid += if flat {
                    n(0) * n(2)
                } else {
                    n(0) * n(1) * n(2)
                };
            }
            boundary = if flat {
                (sx + 2.0 * sz) / bs * walls
            } else {
                (sx * sy + 2.0 * (sx + sy) * sz) / (bs * bs) * walls
            };
            area = if flat { sx * dp } else { sx * sy };
        }
        (Setup::Coast, _, Some(d)) => {
            let g = &d.grid;
            let cell_area = g.cell * g.cell;
            let column: f64 =
                d.z.iter()
                    .filter(|z| z.is_finite())
                    .map(|z| (pc.sea_level - z).max(0.0))
                    .sum();
            fluid = column * cell_area / (dp * dp * dp);
            area = g.ncols as f64 * g.nrows as f64 * cell_area;
            boundary = area / (bs * bs) * layers;
        }
        _ => {}
    }
    // Solids: their bounding box's surface, a support deep (a mesh's size is in its file:
    // not counted).
    for s in &pc.solids {
        let d = 2.0 * s.radius.unwrap_or(0.0);
        let e = match (s.min, s.max) {
            (Some(a), Some(b)) => [b[0] - a[0], b[1] - a[1], b[2] - a[2]],
            _ => [d, d, s.length.or(s.height).unwrap_or(d)],
        };
        let [a, b, c] = e.map(|x| x.abs().max(bs));
        boundary += 2.0 * (a * b + b * c + a * c) / (bs * bs) * layers;
    }
    let inu = &scene.diagnostics.inundation;
    let cell = inu.cell.or(dem.map(|d| d.grid.cell)).unwrap_or(dp);
    let cells = if area > 0.0 {
        area / (cell * cell)
    } else {
        0.0
    };
    let (per_fluid, per_boundary) = match scene.solver.pair_precision {
        PairPrecision::F32 => (F32_BYTES, F32_BYTES),
        PairPrecision::F64 => {
            let r = 2.0 * h / dp;
            let neighbours = if flat {
                std::f64::consts::PI * r * r
            } else {
                4.0 / 3.0 * std::f64::consts::PI * r * r * r
            };
            (F64_BYTES + LIST_BYTES * neighbours, F64_BOUNDARY_BYTES)
        }
    };
    let bytes = fluid * per_fluid + boundary * per_boundary + cells * CELL_BYTES;
    Estimate {
        fluid,
        boundary,
        cells,
        per_fluid,
        per_boundary,
        bytes,
    }
}

/// The machine's memory in bytes (`MemTotal` of `/proc/meminfo`), if it can be read.
pub fn machine_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// `bytes` as GiB (or MiB below one GiB), for messages.
pub fn human(bytes: f64) -> String {
    if bytes >= (1u64 << 30) as f64 {
        format!("{:.3} GiB", bytes / (1u64 << 30) as f64)
    } else {
        format!("{:.1} MiB", bytes / (1u64 << 20) as f64)
    }
}

/// Refuses a scene whose estimate exceeds `limit` bytes (`from`: where the limit came from),
/// naming the estimate, its parts and the keys that change it.
pub fn refuse_over(e: &Estimate, limit: u64, from: &str) -> Result<(), String> {
    if e.bytes.is_finite() && e.bytes <= limit as f64 {
        return Ok(());
    }
    Err(format!(
        "this scene needs about {} ({:.3e} fluid particles at ~{:.0} B, {:.3e} boundary at ~{:.0} \
         B, {:.3e} inundation cells), more than {} ({from}); make `particles.fluid_spacing` (and \
         `particles.boundary_spacing`) coarser — twice the spacing needs about an eighth —, \
         crop the DEM (`dem.crop`), make `diagnostics.inundation.cell` coarser, or allow more \
         with `--max-memory`",
        human(e.bytes),
        e.fluid,
        e.per_fluid,
        e.boundary,
        e.per_boundary,
        e.cells,
        human(limit as f64),
    ))
}
