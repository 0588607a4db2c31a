//! The scene's `[dem]` section and how it changes the elevations read.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::{read_grid, Crs, Dem, DemError, Format, Lattice, MapCrs, MapGrid, TransverseMercator};
use runup_state::Raster;

/// Scene section `[dem]`: which terrain to load and how to read its values.
///
/// ```toml
/// [dem]
/// path = "coast_default.asc"   # required
/// vertical_offset = 0.0        # default 0
/// elevation = "up"             # "up" (default) or "depth"
/// # format = "xyz"             # default: from the extension
/// # crs = "auto"               # "auto", "geographic" or "projected"
/// # nodata = -9999.0           # missing value in XYZ files (NaN always is)
/// # spacing = 10.0             # resample to this node spacing [m] (bilinear)
/// # crop = { frame = "map", x = [139.41, 139.43], y = [42.08, 42.14] }
/// # projection_centre = [139.42, 42.11]  # lon/lat of the local frame's TM centre
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DemConfig {
    /// DEM file to load (see [`Format`]). Required; a relative path is resolved by the scene
    /// loader.
    pub path: PathBuf,
    /// Added to every elevation after the sign is applied \[m\], e.g. to move the datum to the
    /// still-water level of the run. Default 0.
    #[serde(default)]
    pub vertical_offset: f64,
    /// What the file's values mean. Default `"up"`.
    #[serde(default)]
    pub elevation: Elevation,
    /// The file's format; default: told from the extension ([`Format::of_path`]).
    #[serde(default)]
    pub format: Option<Format>,
    /// What the file's coordinates are. Default `"auto"`: what the file (or its `.prj`) says,
    /// else [`MapGrid::guess_crs`].
    #[serde(default)]
    pub crs: CrsChoice,
    /// Value marking missing elevations in XYZ / topotype 1 files (other formats carry their
    /// own). Default none (NaN only).
    #[serde(default)]
    pub nodata: Option<f64>,
    /// Resample the DEM to this node spacing \[m\], bilinearly. Default: projected DEMs with
    /// square cells are used node for node; geographic DEMs are resampled to the smaller of
    /// their two node spacings in metres at the centre.
    #[serde(default)]
    pub spacing: Option<f64>,
    /// Keep only part of the DEM.
    #[serde(default)]
    pub crop: Option<CropConfig>,
    /// `[lon, lat]` of the centre of the transverse Mercator projection that makes the local
    /// frame of a geographic DEM. Default: the DEM's centre.
    #[serde(default)]
    pub projection_centre: Option<[f64; 2]>,
}

/// Scene key `dem.crs`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CrsChoice {
    /// What the file says, else a guess from the coordinates (the default).
    #[default]
    Auto,
    /// Longitude/latitude in degrees.
    Geographic,
    /// Metres, used as they are.
    Projected,
}

/// Scene key `dem.crop`: a box of the DEM to keep (edges included).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CropConfig {
    /// Which coordinates the box is in. Default `"map"`.
    #[serde(default)]
    pub frame: Frame,
    /// `[min, max]` along x (east; longitude for geographic DEMs in the map frame).
    pub x: [f64; 2],
    /// `[min, max]` along y (north; latitude for geographic DEMs in the map frame).
    pub y: [f64; 2],
}

/// Coordinates in which a scene gives positions.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Frame {
    /// The DEM file's own coordinates (lon/lat degrees, or projected metres).
    #[default]
    Map,
    /// The local metric frame (metres from the DEM's lower-left corner).
    Local,
}

/// Sign convention of the values in a DEM file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Elevation {
    /// Elevations, positive up (the default).
    #[default]
    Up,
    /// Depths, positive down (bathymetry): values are negated.
    Depth,
}

impl DemConfig {
    /// Checks the values serde cannot; the message names the key, e.g.
    /// `"dem.vertical_offset: must be finite"`.
    pub fn validate(&self) -> Result<(), String> {
        if self.path.as_os_str().is_empty() {
            return Err("dem.path: must not be empty".into());
        }
        if let Some(s) = self.spacing {
            if !(s.is_finite() && s > 0.0) {
                return Err(format!(
                    "dem.spacing = {s}: must be a positive number of metres"
                ));
            }
        }
        if let Some(c) = &self.crop {
            for (k, v) in [("x", c.x), ("y", c.y)] {
                if !(v[0].is_finite() && v[1].is_finite() && v[0] < v[1]) {
                    return Err(format!(
                        "dem.crop.{k} = {v:?}: must be [min, max] with finite min < max"
                    ));
                }
            }
        }
        if let Some([lon, lat]) = self.projection_centre {
            if !(lon.is_finite() && lat.abs() < 89.0) {
                return Err(format!(
                    "dem.projection_centre = [{lon}, {lat}]: needs a finite longitude and a \
                     latitude within ±89°"
                ));
            }
        }
        if !self.vertical_offset.is_finite() {
            return Err(format!(
                "dem.vertical_offset: must be finite, got {}",
                self.vertical_offset
            ));
        }
        Ok(())
    }
}

/// Applies `cfg`'s sign convention and vertical offset to every elevation (NaN stays NaN).
pub fn apply(mut dem: Dem, cfg: &DemConfig) -> Dem {
    let sign = match cfg.elevation {
        Elevation::Up => 1.0,
        Elevation::Depth => -1.0,
    };
    for z in &mut dem.z {
        *z = sign * *z + cfg.vertical_offset;
    }
    dem
}

/// Reads the DEM at `cfg.path` and makes it the scene's terrain: crop in map coordinates,
/// into the local metric frame ([`to_local`]), crop in local coordinates, then [`apply`] the
/// sign convention and offset.
pub fn load(cfg: &DemConfig) -> Result<Dem, DemError> {
    let grid = read_grid(&cfg.path, cfg.format, cfg.nodata)?;
    prepare(grid, cfg)
}

/// [`load`] on a grid already read; `cfg.path` names it in errors.
pub fn prepare(mut grid: MapGrid, cfg: &DemConfig) -> Result<Dem, DemError> {
    let file = cfg.path.display().to_string();
    let crs = match cfg.crs {
        CrsChoice::Auto => grid.crs.unwrap_or_else(|| grid.guess_crs()),
        CrsChoice::Geographic => Crs::Geographic,
        CrsChoice::Projected => Crs::Projected,
    };
    let extent = span(&grid);
    let crop_err = |c: &CropConfig| DemError::Config {
        file: file.clone(),
        key: "dem.crop",
        what: format!(
            "the box x = {:?}, y = {:?} ({:?} frame) holds no DEM node; the DEM spans {}",
            c.x, c.y, c.frame, extent
        ),
    };
    if let Some(c) = cfg.crop.as_ref().filter(|c| c.frame == Frame::Map) {
        grid = grid
            .crop((c.x[0], c.x[1]), (c.y[0], c.y[1]))
            .ok_or_else(|| crop_err(c))?;
        grid.require_data(&file)?;
    }
    let local_crop = cfg.crop.as_ref().filter(|c| c.frame == Frame::Local);
    let mut dem = to_local(grid, crs, cfg.spacing, cfg.projection_centre, &file)?;
    if let Some(c) = local_crop {
        let (a, b, e, d) = dem.extent();
        dem = dem
            .crop((c.x[0], c.x[1]), (c.y[0], c.y[1]))
            .ok_or_else(|| DemError::Config {
                file: file.clone(),
                key: "dem.crop",
                what: format!(
                    "the box x = {:?}, y = {:?} (local frame) holds no DEM node; the DEM's \
                     nodes span x ∈ [{a}, {b}], y ∈ [{e}, {d}] m in the local frame",
                    c.x, c.y
                ),
            })?;
    }
    if dem.z.iter().all(|z| z.is_nan()) {
        return Err(DemError::Invalid {
            file,
            what: "no elevation data left after cropping and resampling; check dem.crop".into(),
        });
    }
    Ok(apply(dem, cfg))
}

fn span(g: &MapGrid) -> String {
    let (a, b, c, d) = g.extent();
    format!("x ∈ [{a}, {b}], y ∈ [{c}, {d}] in map coordinates")
}

/// Puts a grid into the local metric frame, whose origin is the lower-left corner of the
/// result (node (0, 0) at `(s/2, s/2)` for node spacing `s`).
///
/// - Projected grids with square cells and no `spacing` are used node for node (no
///   interpolation): the grid's `origin` is the map position of the lower-left corner.
/// - Other projected grids are resampled to `spacing` (default: the smaller of dx, dy).
/// - Geographic grids are projected with a [`TransverseMercator`] centred at `centre`
///   (default: the grid's centre) and resampled to `spacing` (default: the smaller node
///   spacing in metres at the centre) over the largest axis-aligned rectangle inside the
///   projected grid (meridians converge, so the projected outline is not a rectangle).
///
/// Resampling is bilinear in the source grid's own coordinates, at the source position of each
/// new node (for geographic grids: its longitude/latitude); a new node next to a NODATA node is
/// NODATA. Bilinear keeps a plane exact and never overshoots the source values.
pub fn to_local(
    grid: MapGrid,
    crs: Crs,
    spacing: Option<f64>,
    centre: Option<[f64; 2]>,
    file: &str,
) -> Result<Dem, DemError> {
    let mut map_crs = MapCrs::of_file(
        crs,
        grid.crs,
        grid.crs_text.as_deref(),
        grid.epsg,
        grid.units,
    );
    match crs {
        Crs::Projected => {
            let square = (grid.dx - grid.dy).abs() <= 1e-9 * grid.dx.max(grid.dy);
            let mut dem = if spacing.is_none() && square {
                grid.into_dem_exact()
            } else {
                let s = spacing.unwrap_or(grid.dx.min(grid.dy));
                let (x0, x1, y0, y1) = grid.extent();
                let size = resampled_size(&grid, (x0, x1), (y0, y1), s, spacing.is_some(), file)?;
                resample(&grid, size, (x0, y0), s, None, |x, y| (x, y))
            };
            dem.crs = map_crs;
            Ok(dem)
        }
        Crs::Geographic => {
            let (x0, x1, y0, y1) = grid.extent();
            if !(x0 >= -540.0 && x1 <= 540.0 && y0 >= -89.0 && y1 <= 89.0) {
                return Err(DemError::Config {
                    file: file.into(),
                    key: "dem.crs",
                    what: format!(
                        "the DEM was taken as geographic but spans x ∈ [{x0}, {x1}], y ∈ \
                         [{y0}, {y1}], which are not longitudes/latitudes; set \
                         dem.crs = \"projected\""
                    ),
                });
            }
            let [lon_c, lat_c] = centre.unwrap_or([(x0 + x1) / 2.0, (y0 + y1) / 2.0]);
            let tm = TransverseMercator::new(lon_c, lat_c);
            let metres_x = tm.forward(lon_c + grid.dx / 2.0, lat_c).0
                - tm.forward(lon_c - grid.dx / 2.0, lat_c).0;
            let metres_y = tm.forward(lon_c, lat_c + grid.dy / 2.0).1
                - tm.forward(lon_c, lat_c - grid.dy / 2.0).1;
            let s = spacing.unwrap_or(metres_x.min(metres_y));
            // The largest axis-aligned rectangle inside the projected outline.
            let (mut e0, mut e1) = (f64::NEG_INFINITY, f64::INFINITY);
            let (mut n0, mut n1) = (f64::NEG_INFINITY, f64::INFINITY);
            for r in 0..grid.nrows {
                let (_, lat) = grid.node_xy(0, r);
                e0 = e0.max(tm.forward(x0, lat).0);
                e1 = e1.min(tm.forward(x1, lat).0);
            }
            for c in 0..grid.ncols {
                let (lon, _) = grid.node_xy(c, 0);
                n0 = n0.max(tm.forward(lon, y0).1);
                n1 = n1.min(tm.forward(lon, y1).1);
            }
            if !(e0 < e1 && n0 < n1) {
                return Err(DemError::Invalid {
                    file: file.into(),
                    what: "the grid is too small to project (fewer than 2 × 2 nodes)".into(),
                });
            }
            let size = resampled_size(&grid, (e0, e1), (n0, n1), s, spacing.is_some(), file)?;
            map_crs.lattice = Some(Lattice {
                west: grid.west,
                south: grid.south,
                step: grid.dx.min(grid.dy),
                spacing: s,
            });
            let mut dem = resample(&grid, size, (e0, n0), s, Some(tm), |e, n| tm.inverse(e, n));
            dem.crs = map_crs;
            Ok(dem)
        }
    }
}

/// Most nodes a DEM resampled to the default spacing may hold, as a multiple of the file's
/// nodes (a grid near the pole in degrees, or with cells 64 times longer than wide, needs
/// `dem.spacing`); small files may always make [`MIN_RESAMPLED`] nodes.
const RESAMPLE_GROWTH: f64 = 64.0;
/// Nodes a resampled DEM may hold whatever the file's size (a file of 12 nodes spread over
/// 2²⁰ took a second to prepare, for nothing a real DEM needs).
const MIN_RESAMPLED: f64 = (1u64 << 16) as f64;
/// Most nodes of any resampled DEM (2 GiB of elevations): past it, a coarser `dem.spacing` or
/// a `dem.crop`.
const MAX_RESAMPLED: f64 = (1u64 << 28) as f64;

/// The `(columns, rows)` of nodes at spacing `s` over `x`, `y` (nodes at `x.0 + i·s` up to
/// `x.1`, a tolerance keeping a node that lands on the far edge), refused before anything is
/// allocated when they are more than the limits above allow; `explicit` says whether `s` is
/// the scene's `dem.spacing` (else the default, from the file's cells).
fn resampled_size(
    grid: &MapGrid,
    x: (f64, f64),
    y: (f64, f64),
    s: f64,
    explicit: bool,
    file: &str,
) -> Result<(usize, usize), DemError> {
    let count = |(a, b): (f64, f64)| ((b - a) / s + 1e-9).floor() + 1.0;
    let (nc, nr) = (count(x), count(y));
    let nodes = nc * nr;
    let source = grid.ncols as f64 * grid.nrows as f64;
    let limit = if explicit {
        MAX_RESAMPLED
    } else {
        (RESAMPLE_GROWTH * source).clamp(MIN_RESAMPLED, MAX_RESAMPLED)
    };
    if nc >= 1.0 && nr >= 1.0 && nodes.is_finite() && nodes <= limit {
        return Ok((nc as usize, nr as usize));
    }
    let why = if explicit {
        format!("dem.spacing = {s} m")
    } else {
        format!(
            "the default spacing, the smaller side of the file's {} × {} cells ({s} m)",
            grid.dx, grid.dy
        )
    };
    Err(DemError::Config {
        file: file.into(),
        key: "dem.spacing",
        what: format!(
            "resampling the {} × {} nodes of the file to {why} would make a grid of {nc:.0} × \
             {nr:.0} nodes, more than the {limit:.0} allowed; set a coarser dem.spacing (or a \
             dem.crop)",
            grid.ncols, grid.nrows
        ),
    })
}

/// A regular grid of `size` nodes at spacing `s` from `start` (in the plane the result is
/// georeferenced in), with values interpolated in `grid` at `to_map` of each node.
fn resample(
    grid: &MapGrid,
    (nc, nr): (usize, usize),
    start: (f64, f64),
    s: f64,
    projection: Option<TransverseMercator>,
    to_map: impl Fn(f64, f64) -> (f64, f64),
) -> Dem {
    let mut z = Vec::with_capacity(nc * nr);
    for j in 0..nr {
        for i in 0..nc {
            let (mx, my) = to_map(start.0 + i as f64 * s, start.1 + j as f64 * s);
            z.push(grid.value_at(mx, my).unwrap_or(f64::NAN));
        }
    }
    let half = s / 2.0;
    Dem {
        grid: Raster::from_corner(nc, nr, s, (start.0 - half, start.1 - half)),
        z,
        projection,
        crs: MapCrs::default(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg(text: &str) -> Result<DemConfig, toml::de::Error> {
        toml::from_str(text)
    }

    #[test]
    fn defaults_are_up_and_no_offset() {
        let c = cfg(r#"path = "a.asc""#).unwrap();
        assert_eq!(c.path, PathBuf::from("a.asc"));
        assert_eq!(c.vertical_offset, 0.0);
        assert_eq!(c.elevation, Elevation::Up);
        assert_eq!(c.validate(), Ok(()));
    }

    #[test]
    fn unknown_keys_and_values_are_rejected_by_name() {
        let err = cfg("path = \"a.asc\"\nvertical_ofset = 1.0").unwrap_err();
        assert!(err.to_string().contains("vertical_ofset"), "{err}");
        let err = cfg("path = \"a.asc\"\nelevation = \"down\"").unwrap_err();
        assert!(err.to_string().contains("down"), "{err}");
        assert!(cfg("vertical_offset = 1.0").is_err()); // path is required
    }

    #[test]
    fn validate_names_the_key() {
        let mut c = cfg("path = \"a.asc\"\nvertical_offset = nan").unwrap();
        assert!(c
            .validate()
            .unwrap_err()
            .starts_with("dem.vertical_offset: must be finite"));
        c.vertical_offset = 0.0;
        c.path = PathBuf::new();
        assert!(c.validate().unwrap_err().starts_with("dem.path:"));
    }

    #[test]
    fn serializes_back_to_the_same_config() {
        let c = cfg("path = \"b.asc\"\nvertical_offset = -1.5\nelevation = \"depth\"").unwrap();
        assert_eq!(cfg(&toml::to_string(&c).unwrap()).unwrap(), c);
    }

    #[test]
    fn apply_negates_depths_then_offsets() {
        let mut dem = Dem::from_fn(2, 1, 1.0, |x, _| x * 10.0); // 5, 15
        dem.z[1] = f64::NAN;
        let depth = cfg("path = \"d.asc\"\nvertical_offset = 2.0\nelevation = \"depth\"").unwrap();
        let out = apply(dem.clone(), &depth);
        assert_eq!(out.z[0], -3.0);
        assert!(out.z[1].is_nan());
        let up = cfg("path = \"d.asc\"\nvertical_offset = 2.0").unwrap();
        assert_eq!(apply(dem, &up).z[0], 7.0);
    }

    /// A 41 × 31 lon/lat grid at 42° N with a plane in lon/lat.
    fn lonlat_grid() -> MapGrid {
        let (nc, nr) = (41, 31);
        let plane = |lon: f64, lat: f64| 1000.0 * (lon - 139.0) - 2000.0 * (lat - 42.0);
        let (dx, dy) = (0.0005, 0.0004);
        MapGrid {
            ncols: nc,
            nrows: nr,
            dx,
            dy,
            west: 139.0,
            south: 42.0,
            z: (0..nr)
                .flat_map(|r| {
                    (0..nc).map(move |c| plane(139.0 + c as f64 * dx, 42.0 + r as f64 * dy))
                })
                .collect(),
            crs: None,
            crs_text: None,
            epsg: None,
            units: crate::Units::METRES,
        }
    }

    #[test]
    fn geographic_grids_are_projected_and_resampled_bilinearly() {
        let c = cfg("path = \"g.xyz\"\nspacing = 10.0").unwrap();
        let dem = prepare(lonlat_grid(), &c).unwrap();
        assert_eq!(dem.grid.cell, 10.0);
        assert!(dem.projection.is_some());
        // 0.02° of longitude at 42° N is ~1655 m, 0.012° of latitude ~1333 m; the inscribed
        // rectangle is a little smaller (node extent: half a cell in from the rectangle).
        let (_, xmax, _, ymax) = dem.extent();
        assert!(
            xmax > 1600.0 && xmax < 1665.0 && ymax > 1300.0 && ymax < 1340.0,
            "{xmax} {ymax}"
        );
        // Every node holds the plane at its own longitude/latitude, to what bilinear
        // interpolation of a plane in lon/lat gives (exact up to rounding).
        for r in (0..dem.grid.nrows).step_by(7) {
            for col in (0..dem.grid.ncols).step_by(7) {
                let (x, y) = dem.node_xy(col, r);
                let (lon, lat) = dem.local_to_map(x, y);
                let want = 1000.0 * (lon - 139.0) - 2000.0 * (lat - 42.0);
                assert!((dem.node(col, r) - want).abs() < 1e-6, "{col} {r}");
            }
        }
    }

    #[test]
    fn crops_in_map_and_local_frames() {
        let c = cfg("path = \"g.xyz\"\ncrs = \"projected\"\n\
                     crop = { x = [139.005, 139.01], y = [42.0, 42.0041] }")
        .unwrap();
        let dem = prepare(lonlat_grid(), &c);
        // Taken as projected, 0.0005 × 0.0004 cells are resampled to 0.0004 spacing.
        let dem = dem.unwrap();
        assert_eq!(dem.grid.cell, 0.0004);
        let c = cfg(
            "path = \"g.xyz\"\ncrop = { frame = \"local\", x = [0.0, 500.0], y = [100.0, 300.0] }",
        )
        .unwrap();
        let full = prepare(lonlat_grid(), &cfg("path = \"g.xyz\"").unwrap()).unwrap();
        let part = prepare(lonlat_grid(), &c).unwrap();
        assert!(part.grid.ncols < full.grid.ncols && part.grid.nrows < full.grid.nrows);
        // The kept nodes are the same terrain at the same map position.
        let (x, y) = part.node_xy(0, 0);
        let (lon, lat) = part.local_to_map(x, y);
        let (fx, fy) = full.map_to_local(lon, lat);
        assert!((full.height_at(fx, fy).unwrap() - part.node(0, 0)).abs() < 1e-6);
        let c = cfg("path = \"g.xyz\"\ncrop = { x = [10.0, 11.0], y = [0.0, 1.0] }").unwrap();
        let m = prepare(lonlat_grid(), &c).unwrap_err().to_string();
        assert!(
            m.starts_with("g.xyz: dem.crop:") && m.contains("no DEM node"),
            "{m}"
        );
    }

    /// Found by fuzzing (a 4 × 3 GeoTIFF whose ModelPixelScale was nearly 0 in x and 10 in y):
    /// resampling to the smaller side made a grid whose node count overflowed (a panic, or
    /// gigabytes from a file of a few hundred bytes). Such grids, and infinite extents, are refused by name
    /// before anything is allocated; a few more nodes than the file's are still fine.
    #[test]
    fn resampling_refuses_runaway_grids_before_allocating() {
        let grid = |dx: f64, dy: f64| MapGrid {
            ncols: 2,
            nrows: 2,
            dx,
            dy,
            west: 0.0,
            south: 0.0,
            z: vec![1.0, 2.0, 3.0, 4.0],
            crs: Some(Crs::Projected),
            crs_text: None,
            epsg: None,
            units: crate::Units::METRES,
        };
        let c = cfg("path = \"t.tif\"").unwrap();
        for (dx, dy) in [(1e7, 1e-3), (1e300, 1.0), (f64::MAX, 1.0)] {
            let m = prepare(grid(dx, dy), &c).unwrap_err().to_string();
            assert!(
                m.starts_with("t.tif: dem.spacing: resampling the 2 × 2 nodes")
                    && m.contains("set a coarser dem.spacing"),
                "{m}"
            );
        }
        let m = prepare(grid(1e7, 1e-3), &c).unwrap_err().to_string();
        assert!(
            m.contains("would make a grid of 10000000001 × 2 nodes, more than the 65536"),
            "{m}"
        );
        let m = prepare(
            grid(1.0, 1.0),
            &cfg("path = \"t.tif\"\nspacing = 1e-5").unwrap(),
        )
        .unwrap_err()
        .to_string();
        assert!(m.contains("dem.spacing = 0.00001 m"), "{m}");
        // Cells 4 times longer than wide: 2 × 5 nodes.
        let dem = prepare(grid(4.0, 1.0), &c).unwrap();
        assert_eq!((dem.grid.ncols, dem.grid.nrows), (5, 2));
    }
}
