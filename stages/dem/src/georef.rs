//! A DEM's own coordinate system, kept with the terrain so that results on the local metric
//! grid (the inundation maps) can be written back in it: [`MapCrs`], [`Georef`] and
//! [`MapRaster`].

use crate::{formats, Crs, TransverseMercator, Units};
use runup_state::Raster;

/// What a DEM's map coordinates are, as its file (and `.prj`) said and the scene decided.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MapCrs {
    /// Geographic or projected, as the scene took the DEM (`dem.crs`, the file, or the guess);
    /// `None` for a DEM made in code.
    pub kind: Option<Crs>,
    /// The `.prj` text the DEM came with (WKT or the ESRI key-value form), when it describes
    /// the same kind of system as `kind`.
    pub prj: Option<String>,
    /// EPSG code of the horizontal system (GeoKeys or `.prj`), when known.
    pub epsg: Option<u16>,
    /// The file's units; the DEM itself is in metres.
    pub units: Units,
    /// For geographic DEMs: the file's node lattice, which results are written on.
    pub lattice: Option<Lattice>,
}

/// The node lattice of a geographic DEM file and the metric spacing it was resampled to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lattice {
    /// Longitude of the file's south-west node \[degrees\].
    pub west: f64,
    /// Latitude of the file's south-west node \[degrees\].
    pub south: f64,
    /// The smaller of the file's two node spacings \[degrees\].
    pub step: f64,
    /// The node spacing of the DEM in the local frame \[m\].
    pub spacing: f64,
}

/// Everything needed to put a grid of the local frame back into a DEM's map coordinates: its
/// [`MapCrs`] and, for geographic DEMs, the projection of the local frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Georef {
    /// The DEM's coordinate system.
    pub crs: MapCrs,
    /// The transverse Mercator of a geographic DEM's local frame (see [`crate::Dem::projection`]).
    pub projection: Option<TransverseMercator>,
}

/// Cell values on a north-up grid of square cells in a DEM's map coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct MapRaster {
    /// Number of columns (west to east).
    pub ncols: usize,
    /// Number of rows (south to north).
    pub nrows: usize,
    /// Cell size \[map units: degrees, or the file's linear unit\].
    pub cell: f64,
    /// Map coordinates of the grid's lower-left (south-west) corner.
    pub corner: (f64, f64),
    /// Values, row-major from the south row; NaN where there is none.
    pub values: Vec<f64>,
}

/// The WKT runup writes for a geographic DEM whose file gave none: WGS84, the datum the local
/// frame's projection assumes (EPSG:4326, in GDAL's WKT1 form).
pub const WGS84_WKT: &str = "GEOGCS[\"WGS 84\",DATUM[\"WGS_1984\",SPHEROID[\"WGS 84\",6378137,\
298.257223563,AUTHORITY[\"EPSG\",\"7030\"]],AUTHORITY[\"EPSG\",\"6326\"]],PRIMEM[\"Greenwich\",0,\
AUTHORITY[\"EPSG\",\"8901\"]],UNIT[\"degree\",0.0174532925199433,AUTHORITY[\"EPSG\",\"9122\"]],\
AXIS[\"Latitude\",NORTH],AXIS[\"Longitude\",EAST],AUTHORITY[\"EPSG\",\"4326\"]]";

impl MapCrs {
    /// The coordinate system of a grid read with `file_crs` (what the file said), `prj_text`,
    /// `epsg` and `units`, taken by the scene as `kind`: the file's description is kept only
    /// when it agrees with `kind`, and `prj_text` only when it is a coordinate system text
    /// (WKT or the key-value form).
    pub fn of_file(
        kind: Crs,
        file_crs: Option<Crs>,
        prj_text: Option<&str>,
        epsg: Option<u16>,
        units: Units,
    ) -> MapCrs {
        let agrees = file_crs.is_none_or(|c| c == kind);
        let prj = prj_text
            .filter(|t| agrees && formats::crs_of_prj(t).is_some())
            .map(str::to_string);
        MapCrs {
            kind: Some(kind),
            prj,
            epsg: epsg.filter(|_| agrees),
            units: if agrees { units } else { Units::METRES },
            lattice: None,
        }
    }

    /// The `.prj` text to write beside results: the DEM's own `.prj`, else for a geographic
    /// DEM [`WGS84_WKT`] (runup's projection assumes WGS84; an EPSG code other than 4326
    /// without a `.prj` gets no text, as runup cannot write its WKT), else none (a projected
    /// DEM whose file named no system: its frame is unknown).
    pub fn prj_text(&self) -> Option<String> {
        if let Some(p) = &self.prj {
            return Some(p.clone());
        }
        match (self.kind, self.epsg) {
            (Some(Crs::Geographic), None | Some(4326)) => Some(WGS84_WKT.to_string()),
            _ => None,
        }
    }
}

impl Georef {
    /// `values` on the local-frame `grid` as a raster in the DEM's map coordinates.
    ///
    /// Projected (or unknown) systems, and geographic ones without a projection: the same
    /// cells, the corner at the grid's `origin` plus its local corner, coordinates and cell
    /// size divided back into the file's linear unit.
    /// Geographic DEMs: a lon/lat grid on the file's own node lattice (its west/south node,
    /// spacing the smaller of its two node spacings times the grid's cell over the DEM's
    /// metric spacing: the file's own lattice when the grid has the DEM's cells), covering the
    /// local grid; each lon/lat cell takes the value of the local cell its centre projects into
    /// (nearest cell, so NODATA edges and arrival times are not blended), NaN outside.
    pub fn map_raster(&self, grid: &Raster, values: &[f64]) -> MapRaster {
        let (cx, cy) = grid.corner();
        let (Some(tm), Some(Crs::Geographic)) = (self.projection, self.crs.kind) else {
            let f = self.crs.units.linear;
            let corner = (grid.origin.0 + cx, grid.origin.1 + cy);
            return MapRaster {
                ncols: grid.ncols,
                nrows: grid.nrows,
                cell: grid.cell / f,
                corner: if f == 1.0 {
                    corner
                } else {
                    (corner.0 / f, corner.1 / f)
                },
                values: values.to_vec(),
            };
        };
        // Without the file's lattice (a Georef made by hand): cells of the grid's size in
        // degrees of latitude, on a lattice from (0°, 0°).
        let lattice = self.crs.lattice.unwrap_or(Lattice {
            west: 0.0,
            south: 0.0,
            step: 1.0 / 111_320.0,
            spacing: 1.0,
        });
        let step = lattice.step * grid.cell / lattice.spacing;
        // The lon/lat box of the local grid's outline.
        let (w, h) = (grid.ncols as f64 * grid.cell, grid.nrows as f64 * grid.cell);
        let (mut lon0, mut lon1) = (f64::INFINITY, f64::NEG_INFINITY);
        let (mut lat0, mut lat1) = (f64::INFINITY, f64::NEG_INFINITY);
        const EDGE: usize = 32;
        for k in 0..=EDGE {
            let t = k as f64 / EDGE as f64;
            for (x, y) in [(t * w, 0.0), (t * w, h), (0.0, t * h), (w, t * h)] {
                let (e, n) = (grid.origin.0 + cx + x, grid.origin.1 + cy + y);
                let (lon, lat) = tm.inverse(e, n);
                (lon0, lon1) = (lon0.min(lon), lon1.max(lon));
                (lat0, lat1) = (lat0.min(lat), lat1.max(lat));
            }
        }
        let index = |v: f64, from: f64| (v - from) / step;
        let (i0, i1) = (
            index(lon0, lattice.west).floor() as i64,
            index(lon1, lattice.west).ceil() as i64,
        );
        let (j0, j1) = (
            index(lat0, lattice.south).floor() as i64,
            index(lat1, lattice.south).ceil() as i64,
        );
        let (ncols, nrows) = ((i1 - i0 + 1) as usize, (j1 - j0 + 1) as usize);
        let mut out = Vec::with_capacity(ncols * nrows);
        for j in j0..=j1 {
            let lat = lattice.south + j as f64 * step;
            for i in i0..=i1 {
                let lon = lattice.west + i as f64 * step;
                let (e, n) = tm.forward(lon, lat);
                let c = ((e - grid.origin.0 - cx) / grid.cell).floor();
                let r = ((n - grid.origin.1 - cy) / grid.cell).floor();
                let inside = c >= 0.0 && r >= 0.0 && c < grid.ncols as f64 && r < grid.nrows as f64;
                out.push(if inside {
                    values[grid.index(c as usize, r as usize)]
                } else {
                    f64::NAN
                });
            }
        }
        MapRaster {
            ncols,
            nrows,
            cell: step,
            corner: (
                lattice.west + i0 as f64 * step - step / 2.0,
                lattice.south + j0 as f64 * step - step / 2.0,
            ),
            values: out,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projected_rasters_keep_their_cells_and_go_back_to_feet() {
        let grid = Raster::from_corner(3, 2, 3.048, (1000.0 * 0.3048, 2000.0 * 0.3048));
        let mut g = Georef::default();
        let r = g.map_raster(&grid, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert_eq!((r.ncols, r.nrows, r.cell), (3, 2, 3.048));
        assert_eq!(r.corner, (304.8, 609.6));
        g.crs.units.linear = 0.3048;
        let r = g.map_raster(&grid, &[1.0; 6]);
        assert!((r.cell - 10.0).abs() < 1e-12 && (r.corner.0 - 1000.0).abs() < 1e-9);
        assert!((r.corner.1 - 2000.0).abs() < 1e-9);
    }

    #[test]
    fn prj_text_falls_back_to_wgs84_only_for_geographic_dems() {
        let mut c = MapCrs::of_file(Crs::Geographic, None, None, None, Units::METRES);
        assert_eq!(c.prj_text().as_deref(), Some(WGS84_WKT));
        c.epsg = Some(4269);
        assert_eq!(c.prj_text(), None);
        let c = MapCrs::of_file(
            Crs::Projected,
            Some(Crs::Geographic),
            Some("GEOGCS[\"x\"]"),
            Some(4326),
            Units::METRES,
        );
        assert_eq!((c.prj_text(), c.epsg), (None, None));
        let c = MapCrs::of_file(
            Crs::Geographic,
            None,
            Some("SRTM"),
            Some(4326),
            Units::METRES,
        );
        assert_eq!(c.prj, None);
    }
}
