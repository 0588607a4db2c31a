//! End-of-run products: the inundation grids (ESRI ASCII, GeoTIFF and `.prj` in the DEM's map
//! coordinates, PNG maps), the paper's figures as PNGs and `report.md` with the run's key numbers.

use crate::gauges_csv::read_gauges_csv;
use crate::plot::{heat_map, line_chart, line_chart_marked, HeatGrid, Series};
use crate::reference::Reference;
use crate::{OutputSink, WriteError};
use runup_dem::Georef;
use runup_state::InundationMaps;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Size of the line charts \[px\].
pub const CHART_SIZE: (u32, u32) = (900, 500);
/// Size of the inundation maps \[px\].
pub const MAP_SIZE: (u32, u32) = (800, 900);

/// The layers written for the inundation maps: (file stem, title, unit label).
pub const INUNDATION_LAYERS: [(&str, &str, &str); 4] = [
    ("inundation_max_depth", "Maximum flow depth", "depth [m]"),
    ("inundation_max_speed", "Maximum speed", "speed [m/s]"),
    ("inundation_arrival", "First arrival time", "time [s]"),
    ("inundation_time_wet", "Total time wet", "time [s]"),
];

fn layer(m: &InundationMaps, k: usize) -> &[f64] {
    match k {
        0 => &m.max_depth,
        1 => &m.max_speed,
        2 => &m.arrival,
        _ => &m.time_wet,
    }
}

/// Writes the inundation maps into `dir`, for each of [`INUNDATION_LAYERS`]:
///
/// - `STEM.asc`, an ESRI ASCII grid, and `STEM.tif`, a float32 GeoTIFF
///   ([`runup_dem::write_geotiff`]: GeoKeys, NODATA), both in the DEM's own map coordinates
///   ([`runup_dem::Georef::map_raster`]: the same cells for a projected DEM, in the file's
///   linear unit; for a lon/lat DEM a lon/lat grid on the file's node lattice, back-projected
///   from the local frame); NODATA −9999 where not land or never wet; ASCII values to 0.001;
/// - `STEM.prj`, the coordinate system's WKT ([`runup_dem::MapCrs::prj_text`]: the DEM's own
///   `.prj`, or WGS84 for a lon/lat DEM that named none), when there is one;
/// - `STEM.png`, a map of [`MAP_SIZE`] in the local frame.
///
/// `georef` is the DEM's ([`runup_dem::Dem::georef`]); `None` (a tank floor, a 2D flume)
/// writes the local frame with no coordinate system. Returns the files written.
pub fn write_inundation_files(
    dir: &Path,
    m: &InundationMaps,
    georef: Option<&Georef>,
) -> Result<Vec<PathBuf>, WriteError> {
    let mut files = Vec::new();
    let g = &m.grid;
    let corner = (
        g.origin.0 + g.x0 - g.cell / 2.0,
        g.origin.1 + g.y0 - g.cell / 2.0,
    );
    let none = Georef::default();
    let georef = georef.unwrap_or(&none);
    let prj = georef.crs.prj_text();
    for (k, (stem, title, unit)) in INUNDATION_LAYERS.iter().enumerate() {
        let values = layer(m, k);
        let raster = georef.map_raster(&m.grid, values);
        let asc = dir.join(format!("{stem}.asc"));
        let mut text = Vec::new();
        runup_dem::write_ascii_raster(&raster, &mut text).map_err(|e| WriteError::io(&asc, e))?;
        crate::write_atomic(&asc, &text)?;
        files.push(asc);
        if let Some(prj) = &prj {
            let path = dir.join(format!("{stem}.prj"));
            crate::write_atomic(&path, format!("{}\n", prj.trim()).as_bytes())?;
            files.push(path);
        }
        let tif = dir.join(format!("{stem}.tif"));
        let mut bytes = std::io::Cursor::new(Vec::new());
        runup_dem::write_geotiff(&raster, &georef.crs, &mut bytes)
            .map_err(|e| WriteError::io(&tif, e))?;
        crate::write_atomic(&tif, bytes.get_ref())?;
        files.push(tif);
        let png = dir.join(format!("{stem}.png"));
        let heat = HeatGrid {
            ncols: g.ncols,
            nrows: g.nrows,
            cell: g.cell,
            corner,
            values,
            land: Some(&m.land),
        };
        heat_map(
            &png,
            MAP_SIZE,
            &format!("{title} (t ≤ {:.1} s)", m.sim_time),
            ("easting [m]", "northing [m]"),
            unit,
            &heat,
        )?;
        files.push(png);
    }
    Ok(files)
}

/// Writes the inundation files when the maps arrive (on the writer thread).
#[derive(Debug)]
pub struct InundationFiles {
    dir: PathBuf,
    georef: Option<Georef>,
    /// Files written.
    pub files: Vec<PathBuf>,
}

impl InundationFiles {
    /// Files go into `dir`, in the local frame with no coordinate system until
    /// [`InundationFiles::with_georef`].
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        Self {
            dir: dir.into(),
            georef: None,
            files: Vec::new(),
        }
    }

    /// Writes the maps in the DEM's map coordinates (`georef` from [`runup_dem::Dem::georef`]).
    pub fn with_georef(mut self, georef: Option<Georef>) -> Self {
        self.georef = georef;
        self
    }
}

impl OutputSink for InundationFiles {
    fn inundation(&mut self, maps: &InundationMaps) -> Result<(), WriteError> {
        self.files = write_inundation_files(&self.dir, maps, self.georef.as_ref())?;
        Ok(())
    }

    fn finish(&mut self) -> Result<(), WriteError> {
        Ok(())
    }
}

/// The key inundation numbers of a run, as `report.md` states them and `summary.json`
/// carries them (`inundation`), so a sweep can tabulate them.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct InundationStats {
    /// Max runup: the highest ground of a wet land cell above still water \[m\]; None if no land
    /// cell was wet.
    pub max_runup_m: Option<f64>,
    /// Local (x, y) centre of that cell \[m\].
    pub runup_at: Option<[f64; 2]>,
    /// First time any land cell was wet \[s\].
    pub first_arrival_s: Option<f64>,
    /// Land cells that were ever wet.
    pub wet_cells: usize,
    /// Land cells of the grid.
    pub land_cells: usize,
    /// Area of the wet land cells (cells × cell²) \[m²\].
    pub wet_area_m2: f64,
    /// Largest horizontal distance of a wet land cell from the initial shoreline \[m\].
    pub max_penetration_m: Option<f64>,
}

impl InundationStats {
    /// The numbers of `m`, runup measured above `sea_level`.
    pub fn of(m: &InundationMaps, sea_level: f64) -> Self {
        let wet: Vec<f64> = m
            .arrival
            .iter()
            .copied()
            .filter(|a| a.is_finite())
            .collect();
        let first = wet.iter().copied().fold(f64::INFINITY, f64::min);
        Self {
            max_runup_m: m.runup.map(|(_, _, z)| z - sea_level),
            runup_at: m.runup.map(|(x, y, _)| [x, y]),
            first_arrival_s: first.is_finite().then_some(first),
            wet_cells: wet.len(),
            land_cells: m.land.iter().filter(|&&l| l).count(),
            wet_area_m2: wet.len() as f64 * m.grid.cell * m.grid.cell,
            max_penetration_m: m.penetration.map(|(_, _, d)| d),
        }
    }
}

/// What the report needs besides the files in the output folder.
#[derive(Debug, Clone)]
pub struct ReportInput {
    /// Scene name.
    pub scene: String,
    /// Still-water level \[m\].
    pub sea_level: f64,
    /// Fluid particles at the start.
    pub fluid_initial: u64,
    /// The inundation maps, if computed.
    pub inundation: Option<InundationMaps>,
    /// The scene's reference values (`[diagnostics] reference`), drawn over the energy and
    /// wave-speed figures and compared in a table.
    pub reference: Option<Reference>,
}

/// What [`write_report`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct WrittenReport {
    /// The path of `report.md`.
    pub path: PathBuf,
    /// The RMS relative difference from the scene's reference values at the times the run
    /// reached (None without a reference, or when it reached none).
    pub reference_rms_relative: Option<f64>,
}

/// Columns of `diagnostics.csv` by header name.
struct Table {
    names: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Table {
    fn read(path: &Path) -> Result<Self, WriteError> {
        let text = std::fs::read_to_string(path).map_err(|e| WriteError::io(path, e))?;
        let mut lines = text.lines();
        let names: Vec<String> = lines
            .next()
            .unwrap_or_default()
            .split(',')
            .map(str::to_string)
            .collect();
        let rows = lines
            .map(|l| {
                l.split(',')
                    .map(|c| c.parse::<f64>().unwrap_or(f64::NAN))
                    .collect::<Vec<_>>()
            })
            .filter(|r| r.len() == names.len())
            .collect();
        Ok(Self { names, rows })
    }

    fn col(&self, name: &str) -> Vec<f64> {
        match self.names.iter().position(|n| n == name) {
            Some(i) => self.rows.iter().map(|r| r[i]).collect(),
            None => vec![f64::NAN; self.rows.len()],
        }
    }

    fn series(&self, label: &str, x: &str, y: &str, scale: f64) -> Series {
        Series {
            label: label.into(),
            points: self
                .col(x)
                .into_iter()
                .zip(self.col(y))
                .map(|(a, b)| (a, b * scale))
                .collect(),
        }
    }
}

/// The average wave speed of the flow the particles resolve, sqrt(2 (KE − particle-scale KE)
/// / M) = wave_speed · sqrt(1 − fluctuating / KE), by row (NaN where a column is missing).
fn resolved_wave_speed(d: &Table) -> Series {
    let (ke, fluct) = (d.col("kinetic_energy"), d.col("fluctuating_kinetic_energy"));
    let mut s = d.series(
        "resolved flow (less the particle scale)",
        "sim_time",
        "wave_speed",
        1.0,
    );
    for ((p, k), f) in s.points.iter_mut().zip(ke).zip(fluct) {
        p.1 *= if k > 0.0 {
            (1.0 - f / k).max(0.0).sqrt()
        } else {
            1.0
        };
    }
    s
}

/// A gauge's first arrival: the first time |η − η₀| reaches 10 % of its largest departure
/// from η₀ (η₀ its first reading; for a gauge dry at first, the first time it is wet).
fn gauge_arrival(rows: &[[f64; 5]]) -> Option<f64> {
    let first = rows.first()?;
    if first[1].is_nan() {
        return rows.iter().find(|r| r[1].is_finite()).map(|r| r[0]);
    }
    let eta0 = first[1];
    let max = rows
        .iter()
        .filter(|r| r[1].is_finite())
        .map(|r| (r[1] - eta0).abs())
        .fold(0.0, f64::max);
    if max <= 0.0 {
        return None;
    }
    rows.iter()
        .find(|r| r[1].is_finite() && (r[1] - eta0).abs() >= 0.1 * max)
        .map(|r| r[0])
}

/// Writes the figures (`energy.png` — the paper's Fig. 4, `wave_speed.png` — Fig. 5,
/// `energy_budget.png`, `gauges.png` when there are gauges) of [`CHART_SIZE`] from the output
/// folder's `diagnostics.csv` and `gauges.csv` (whole runs, resumed parts included), and
/// `report.md` linking them and the inundation maps with the key numbers. Returns the path of
/// `report.md` and the reference's RMS difference.
pub fn write_report(dir: &Path, input: &ReportInput) -> Result<WrittenReport, WriteError> {
    let d = Table::read(&dir.join("diagnostics.csv"))?;
    // The SI prefix that keeps the energies' tick labels short.
    let top = [
        "kinetic_energy",
        "potential_energy",
        "total_energy",
        "paddle_work",
    ]
    .iter()
    .flat_map(|c| d.col(c))
    .filter(|v| v.is_finite())
    .fold(0.0, |m: f64, v| m.max(v.abs()));
    let (mj, unit) = [
        (1e15, "PJ"),
        (1e12, "TJ"),
        (1e9, "GJ"),
        (1e6, "MJ"),
        (1e3, "kJ"),
    ]
    .into_iter()
    .find(|&(s, _)| top >= s)
    .map_or((1.0, "J"), |(s, u)| (1.0 / s, u));
    let energy_label = format!("energy [{unit}]");
    // The reference's points of `columns`, each in the colour of its curve.
    let marks = |columns: &[(&str, &str)], scale: f64| -> Vec<(usize, Series)> {
        let Some(r) = &input.reference else {
            return Vec::new();
        };
        columns
            .iter()
            .enumerate()
            .filter(|(_, (c, _))| !r.points(c).is_empty())
            .map(|(k, (c, label))| {
                let points = r.points(c).iter().map(|p| (p.time, p.value * scale));
                let label = format!("reference: {label}");
                (
                    k,
                    Series {
                        label,
                        points: points.collect(),
                    },
                )
            })
            .collect()
    };
    line_chart_marked(
        &dir.join("energy.png"),
        CHART_SIZE,
        "Fluid energy (Fig. 4)",
        "time [s]",
        &energy_label,
        &[
            d.series("kinetic", "sim_time", "kinetic_energy", mj),
            d.series("potential", "sim_time", "potential_energy", mj),
            d.series("total", "sim_time", "total_energy", mj),
            d.series(
                "kinetic, particle scale (< 2h)",
                "sim_time",
                "fluctuating_kinetic_energy",
                mj,
            ),
        ],
        &marks(
            &[
                ("kinetic_energy", "kinetic"),
                ("potential_energy", "potential"),
                ("total_energy", "total"),
            ],
            mj,
        ),
    )?;
    line_chart_marked(
        &dir.join("wave_speed.png"),
        CHART_SIZE,
        "Average wave speed sqrt(2 KE / M) (Fig. 5)",
        "time [s]",
        "speed [m/s]",
        &[
            d.series("wave speed", "sim_time", "wave_speed", 1.0),
            resolved_wave_speed(&d),
        ],
        &marks(&[("wave_speed", "wave speed")], 1.0),
    )?;
    line_chart(
        &dir.join("energy_budget.png"),
        CHART_SIZE,
        "Energy budget",
        "time [s]",
        &energy_label,
        &[
            d.series("paddle work", "sim_time", "paddle_work", mj),
            d.series("dissipated", "sim_time", "dissipated", mj),
            d.series("internal", "sim_time", "internal_energy", mj),
            d.series("residual", "sim_time", "budget_residual", mj),
        ],
    )?;
    let gauges_path = dir.join("gauges.csv");
    let gauges = if gauges_path.exists() {
        read_gauges_csv(&gauges_path)?
    } else {
        Vec::new()
    };
    if !gauges.is_empty() {
        let series: Vec<Series> = gauges
            .iter()
            .map(|(name, rows)| Series {
                label: name.clone(),
                points: rows.iter().map(|r| (r[0], r[1])).collect(),
            })
            .collect();
        line_chart(
            &dir.join("gauges.png"),
            CHART_SIZE,
            "Wave gauges: free-surface elevation",
            "time [s]",
            "elevation [m]",
            &series,
        )?;
    }

    let last = |name: &str| d.col(name).last().copied().unwrap_or(f64::NAN);
    let max = |name: &str| d.col(name).into_iter().fold(f64::NAN, f64::max);
    let mut r = String::new();
    let w = &mut r;
    // Writing into a String cannot fail.
    let _ = writeln!(w, "# runup report: {}\n", input.scene);
    let _ = writeln!(
        w,
        "Simulated to t = {:.3} s ({} diagnostics rows).\n",
        last("sim_time"),
        d.rows.len()
    );
    let _ = writeln!(w, "## Inundation\n");
    match &input.inundation {
        None => {
            let _ = writeln!(
                w,
                "No inundation maps (the scene has no DEM, or they are off).\n"
            );
        }
        Some(m) => {
            let to_map = |x: f64, y: f64| (x + m.grid.origin.0, y + m.grid.origin.1);
            // Coordinates to 0.1 m on a coast, 4 significant digits in a small tank.
            let c = |v: f64| {
                if v.abs() >= 100.0 {
                    format!("{v:.1}")
                } else {
                    format!("{v:.4}")
                }
            };
            match m.runup {
                Some((x, y, z)) => {
                    let (e, n) = to_map(x, y);
                    let _ = writeln!(
                        w,
                        "- **Max runup: {} m** above still water ({} m elevation) at map ({}, \
                         {}), local ({}, {})",
                        c(z - input.sea_level),
                        c(z),
                        c(e),
                        c(n),
                        c(x),
                        c(y)
                    );
                }
                None => {
                    let _ = writeln!(w, "- **Max runup:** no land cell was wet");
                }
            }
            if let Some((x, y, dist)) = m.penetration {
                let (e, n) = to_map(x, y);
                let _ = writeln!(
                    w,
                    "- **Max inland penetration: {} m** from the initial shoreline, at map \
                     ({}, {})",
                    c(dist),
                    c(e),
                    c(n)
                );
            }
            let st = InundationStats::of(m, input.sea_level);
            let area = st.wet_area_m2;
            let area = if area >= 1e5 {
                format!("{:.3} km²", area * 1e-6)
            } else {
                format!("{area:.4} m²")
            };
            let _ = writeln!(
                w,
                "- Land cells wet: {} of {} ({area} flooded; grid {}×{} cells of {} m)",
                st.wet_cells, st.land_cells, m.grid.ncols, m.grid.nrows, m.grid.cell
            );
            if let Some(first) = st.first_arrival_s {
                let _ = writeln!(w, "- First arrival on land: t = {first:.2} s");
            }
            let md = m.max_depth.iter().copied().fold(f64::NAN, f64::max);
            let ms = m.max_speed.iter().copied().fold(f64::NAN, f64::max);
            if md.is_finite() {
                let _ = writeln!(
                    w,
                    "- Largest flow depth on land {md:.2} m; largest speed on land {ms:.2} m/s"
                );
            }
            let _ = writeln!(w);
            for (stem, title, _) in INUNDATION_LAYERS {
                let _ = writeln!(
                    w,
                    "![{title}]({stem}.png) ([grid]({stem}.asc), [GeoTIFF]({stem}.tif))\n"
                );
            }
        }
    }
    if !gauges.is_empty() {
        let _ = writeln!(w, "## Gauges\n");
        let _ = writeln!(
            w,
            "| gauge | arrival [s] | max η [m] | min η [m] |\n|---|---|---|---|"
        );
        for (name, rows) in &gauges {
            let etas = rows.iter().map(|r| r[1]).filter(|e| e.is_finite());
            let hi = etas.clone().fold(f64::NAN, f64::max);
            let lo = etas.fold(f64::NAN, f64::min);
            let arr = gauge_arrival(rows).map_or("—".to_string(), |t| format!("{t:.2}"));
            let _ = writeln!(w, "| {name} | {arr} | {hi:.3} | {lo:.3} |");
        }
        let _ = writeln!(
            w,
            "\nArrival: the first time |η − η₀| reaches 10 % of the gauge's largest departure \
             from its first reading η₀.\n\n![Gauges](gauges.png)\n"
        );
    }
    let _ = writeln!(w, "## Energy budget\n");
    let (wk, dis) = (last("paddle_work"), last("dissipated"));
    let e_end = last("kinetic_energy") + last("potential_energy") + last("internal_energy");
    let e_start = d
        .rows
        .first()
        .map(|row| {
            let at = |n: &str| d.names.iter().position(|c| c == n).map_or(0.0, |i| row[i]);
            at("kinetic_energy") + at("potential_energy") + at("internal_energy")
        })
        .unwrap_or(f64::NAN);
    let _ = writeln!(w, "- Paddle work: {:.4e} J", wk);
    let _ = writeln!(
        w,
        "- Energy at the end relative to the start (KE + PE + internal): {:.4e} J; kinetic \
         {:.4e} J, potential {:.4e} J, internal {:.4e} J",
        e_end - e_start,
        last("kinetic_energy"),
        last("potential_energy"),
        last("internal_energy")
    );
    let ke = last("kinetic_energy");
    let _ = writeln!(
        w,
        "- Kinetic energy at the particle scale (velocities about each 2h cell's mean: \
         disorder, not waves) at the end: {:.4e} J, {:.1} % of the kinetic energy; average \
         wave speed {:.3} m/s, {:.3} m/s of the resolved flow",
        last("fluctuating_kinetic_energy"),
        100.0 * last("fluctuating_kinetic_energy") / ke,
        last("wave_speed"),
        resolved_wave_speed(&d)
            .points
            .last()
            .map_or(f64::NAN, |p| p.1)
    );
    let _ = writeln!(
        w,
        "- Dissipated (viscosity, density diffusion, damping, extrapolated walls): {:.4e} J \
         (rate at the end {:.4e} W)",
        dis,
        last("dissipation_rate")
    );
    let scale = if wk > 0.0 { wk } else { f64::NAN };
    let _ = writeln!(
        w,
        "- Budget residual |E(0) + W − D − E(t)|: {:.4e} J at the end ({:.2} % of the paddle \
         work), largest {:.4e} J ({:.2} %)",
        last("budget_residual"),
        100.0 * last("budget_residual") / scale,
        max("budget_residual"),
        100.0 * max("budget_residual") / scale
    );
    let lost = last("lost_particles");
    let _ = writeln!(
        w,
        "- Particles lost: {lost} of {} ({:.1} %); the energy they carried off is in the residual\n",
        input.fluid_initial,
        100.0 * lost / input.fluid_initial.max(1) as f64
    );
    let _ = writeln!(
        w,
        "![Energy (Fig. 4)](energy.png)\n\n![Wave speed (Fig. 5)](wave_speed.png)\n\n\
         ![Energy budget](energy_budget.png)"
    );
    let mut reference_rms_relative = None;
    if let Some(reference) = &input.reference {
        let cmp = reference.compare(|c| d.series("", "sim_time", c, 1.0).points);
        reference_rms_relative = crate::reference::rms_relative(&cmp);
        let _ = write!(w, "\n{}", crate::reference::markdown(reference, &cmp));
    }
    let path = dir.join("report.md");
    crate::write_atomic(&path, r.as_bytes())?;
    Ok(WrittenReport {
        path,
        reference_rms_relative,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use runup_dem::{Crs, MapCrs, Units};
    use runup_state::Raster;

    fn maps() -> InundationMaps {
        let grid = Raster::from_corner(3, 2, 10.0, (500_000.0, 6_000_000.0));
        let depth = vec![0.5, f64::NAN, 1.25, 2.0, 0.0, 3.5];
        InundationMaps {
            sim_time: 10.0,
            grid,
            ground: vec![1.0; 6],
            land: vec![true; 6],
            max_depth: depth.clone(),
            max_speed: depth.clone(),
            arrival: depth.clone(),
            time_wet: depth,
            runup: None,
            penetration: None,
        }
    }

    /// Each layer is written as `.asc`, `.prj` (the DEM's text) and `.tif`, and the GeoTIFF
    /// reads back (runup's reader) on the same cells in the DEM's CRS, values to float32
    /// (exact for these), NODATA as NaN.
    #[test]
    fn layers_are_written_as_ascii_prj_and_geotiff_in_the_dems_crs() {
        let dir = tempfile::tempdir().unwrap();
        let georef = Georef {
            crs: MapCrs {
                kind: Some(Crs::Projected),
                prj: Some(
                    "Projection UTM\nZone 56\nDatum WGS84\nUnits METERS\nYshift 10000000".into(),
                ),
                epsg: Some(32756),
                units: Units::METRES,
                lattice: None,
            },
            projection: None,
        };
        let files = write_inundation_files(dir.path(), &maps(), Some(&georef)).unwrap();
        assert_eq!(files.len(), 4 * INUNDATION_LAYERS.len());
        let stem = dir.path().join("inundation_max_depth");
        let prj = std::fs::read_to_string(stem.with_extension("prj")).unwrap();
        assert_eq!(
            prj,
            "Projection UTM\nZone 56\nDatum WGS84\nUnits METERS\nYshift 10000000\n"
        );
        let asc = std::fs::read_to_string(stem.with_extension("asc")).unwrap();
        assert!(asc.starts_with("ncols 3\nnrows 2\nxllcorner 500000\nyllcorner 6000000\n"));
        let g = runup_dem::read_grid(&stem.with_extension("tif"), None, None).unwrap();
        assert_eq!((g.ncols, g.nrows, g.dx), (3, 2, 10.0));
        assert_eq!((g.west, g.south), (500_005.0, 6_000_005.0));
        assert_eq!((g.crs, g.epsg), (Some(Crs::Projected), Some(32756)));
        assert_eq!((g.node(0, 0), g.node(2, 1)), (0.5, 3.5));
        assert!(g.node(1, 0).is_nan());
        // No DEM (a tank): the local frame, no `.prj`, a GeoTIFF without a coordinate system.
        let dir = tempfile::tempdir().unwrap();
        let files = write_inundation_files(dir.path(), &maps(), None).unwrap();
        assert_eq!(files.len(), 3 * INUNDATION_LAYERS.len());
        let g = runup_dem::read_grid(&dir.path().join("inundation_arrival.tif"), None, None);
        assert_eq!(g.unwrap().crs, None);
    }
}
