//! A grid as a file holds it: nodes in the file's own map coordinates, before any projection.

use crate::axis::{bracket, index_range};
use crate::{Dem, DemError, Units};
use runup_state::Raster;

/// What the map coordinates of a [`MapGrid`] are.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Crs {
    /// Longitude (x, east) and latitude (y, north) in degrees on WGS84 (or a datum close
    /// enough to it for a local frame: the shift between datums moves the whole grid, not its
    /// shape). Such grids are projected to a local metric frame.
    Geographic,
    /// Metres in a projected system (UTM, a national grid, a lab's frame): used as they are.
    Projected,
}

/// A regular grid of nodes in map coordinates, as read from a file.
///
/// Node `(col, row)` lies at map `(west + col·dx, south + row·dy)`: columns run east, rows run
/// north from the south row. `dx` and `dy` may differ (geographic grids usually have
/// `dy ≠ dx` in degrees).
#[derive(Clone, Debug, PartialEq)]
pub struct MapGrid {
    /// Number of node columns (west to east).
    pub ncols: usize,
    /// Number of node rows (south to north).
    pub nrows: usize,
    /// Node spacing along x \[map units\].
    pub dx: f64,
    /// Node spacing along y \[map units\].
    pub dy: f64,
    /// Map x of the south-west node.
    pub west: f64,
    /// Map y of the south-west node.
    pub south: f64,
    /// Values, row-major from the south row: `z[row * ncols + col]`; NaN where NODATA.
    pub z: Vec<f64>,
    /// What the coordinates are; `None` when the file does not say (then the scene's `dem.crs`
    /// or [`MapGrid::guess_crs`] decides).
    pub crs: Option<Crs>,
    /// The coordinate system's description as the file (or its `.prj`) gave it, if any.
    pub crs_text: Option<String>,
    /// EPSG code of the horizontal coordinate system, when the file (GeoKeys) or its `.prj`
    /// names one.
    pub epsg: Option<u16>,
    /// The units the file's coordinates and elevations were in; the grid itself is already in
    /// metres (see [`MapGrid::scale_units`]).
    pub units: Units,
}

impl MapGrid {
    /// Converts a grid read in `units` to metres: projected coordinates (origin and spacing,
    /// unless the grid is geographic) times `units.linear`, elevations times `units.vertical`;
    /// [`MapGrid::units`] records `units`.
    pub fn scale_units(&mut self, units: Units) {
        if self.crs != Some(Crs::Geographic) && units.linear != 1.0 {
            let f = units.linear;
            (self.west, self.south, self.dx, self.dy) =
                (self.west * f, self.south * f, self.dx * f, self.dy * f);
        }
        if units.vertical != 1.0 {
            for z in &mut self.z {
                *z *= units.vertical;
            }
        }
        self.units = units;
    }

    /// Value of node `(col, row)`; NaN where NODATA.
    ///
    /// # Panics
    /// If `col >= ncols` or `row >= nrows`.
    pub fn node(&self, col: usize, row: usize) -> f64 {
        assert!(
            col < self.ncols && row < self.nrows,
            "node ({col}, {row}) outside the grid"
        );
        self.z[row * self.ncols + col]
    }

    /// Map coordinates of node `(col, row)`.
    pub fn node_xy(&self, col: usize, row: usize) -> (f64, f64) {
        (
            self.west + col as f64 * self.dx,
            self.south + row as f64 * self.dy,
        )
    }

    /// `(xmin, xmax, ymin, ymax)` of the nodes, map coordinates.
    pub fn extent(&self) -> (f64, f64, f64, f64) {
        let (e, n) = self.node_xy(self.ncols - 1, self.nrows - 1);
        (self.west, e, self.south, n)
    }

    /// Bilinear interpolation between the 4 nodes around map `(x, y)`; `None` outside the
    /// nodes' hull (points within 10⁻⁶ cells of an edge count as on it, so that a projection's
    /// rounding does not drop edge nodes) or next to NODATA.
    pub fn value_at(&self, x: f64, y: f64) -> Option<f64> {
        let snap = |f: f64, n: usize| {
            let last = n as f64 - 1.0;
            if (-1e-6..0.0).contains(&f) {
                0.0
            } else if f > last && f < last + 1e-6 {
                last
            } else {
                f
            }
        };
        let fx = snap((x - self.west) / self.dx, self.ncols);
        let fy = snap((y - self.south) / self.dy, self.nrows);
        let (i0, i1, tx) = bracket(fx, self.ncols)?;
        let (j0, j1, ty) = bracket(fy, self.nrows)?;
        let at = |i: usize, j: usize| self.z[j * self.ncols + i];
        let (z00, z10, z01, z11) = (at(i0, j0), at(i1, j0), at(i0, j1), at(i1, j1));
        if [z00, z10, z01, z11].iter().any(|z| z.is_nan()) {
            return None;
        }
        let s = z00 + tx * (z10 - z00);
        let n = z01 + tx * (z11 - z01);
        Some(s + ty * (n - s))
    }

    /// The coordinate system when the file does not say: geographic if every node lies in
    /// longitude \[-180, 360\] × latitude \[-90, 90\] and the spacing is under a degree,
    /// projected otherwise. A lab-scale metric grid can look geographic: such scenes set
    /// `dem.crs = "projected"`.
    pub fn guess_crs(&self) -> Crs {
        let (x0, x1, y0, y1) = self.extent();
        let lonlat = x0 >= -180.0 && x1 <= 360.0 && y0 >= -90.0 && y1 <= 90.0;
        if lonlat && self.dx < 1.0 && self.dy < 1.0 {
            Crs::Geographic
        } else {
            Crs::Projected
        }
    }

    /// Keeps the nodes inside `x ∈ [x0, x1]`, `y ∈ [y0, y1]` (map coordinates, edges included).
    /// `None` if no node is inside.
    pub fn crop(&self, (x0, x1): (f64, f64), (y0, y1): (f64, f64)) -> Option<MapGrid> {
        let cols = index_range(x0, x1, self.west, self.dx, self.ncols)?;
        let rows = index_range(y0, y1, self.south, self.dy, self.nrows)?;
        let z = rows
            .clone()
            .flat_map(|r| self.z[r * self.ncols + cols.start..r * self.ncols + cols.end].iter())
            .copied()
            .collect();
        let (west, south) = self.node_xy(cols.start, rows.start);
        Some(MapGrid {
            ncols: cols.len(),
            nrows: rows.len(),
            west,
            south,
            z,
            crs_text: self.crs_text.clone(),
            ..*self
        })
    }

    /// The grid as a [`Dem`] in the local frame without resampling: node (0, 0) at
    /// `(dx/2, dx/2)`, the grid's `origin` at the lower-left corner. Needs square cells.
    pub(crate) fn into_dem_exact(self) -> Dem {
        debug_assert!((self.dx - self.dy).abs() <= 1e-9 * self.dx);
        let half = self.dx / 2.0;
        let origin = (self.west - half, self.south - half);
        Dem {
            grid: Raster::from_corner(self.ncols, self.nrows, self.dx, origin),
            z: self.z,
            projection: None,
            crs: crate::MapCrs::default(),
        }
    }

    /// The grid of a [`Dem`] in the usual local frame (as [`crate::parse_esri_ascii`] gives
    /// it), in its map coordinates `origin + local`; the coordinate system is left unknown.
    pub fn from_dem(dem: Dem) -> MapGrid {
        let g = &dem.grid;
        MapGrid {
            ncols: g.ncols,
            nrows: g.nrows,
            dx: g.cell,
            dy: g.cell,
            west: g.origin.0 + g.x0,
            south: g.origin.1 + g.y0,
            z: dem.z,
            crs: None,
            crs_text: None,
            epsg: None,
            units: Units::METRES,
        }
    }

    /// Checks that some node has data; `file` names the source in the error.
    pub(crate) fn require_data(&self, file: &str) -> Result<(), DemError> {
        if self.z.iter().all(|z| z.is_nan()) {
            return Err(DemError::Invalid {
                file: file.into(),
                what: format!(
                    "no elevation data: all {} nodes are NODATA; check the export (or the \
                     nodata value)",
                    self.z.len()
                ),
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> MapGrid {
        MapGrid {
            ncols: 4,
            nrows: 3,
            dx: 0.5,
            dy: 0.25,
            west: 10.0,
            south: 40.0,
            z: (0..12).map(f64::from).collect(),
            crs: None,
            crs_text: None,
            epsg: None,
            units: Units::METRES,
        }
    }

    #[test]
    fn value_at_interpolates_on_non_square_cells() {
        let g = grid();
        assert_eq!(g.value_at(10.0, 40.0), Some(0.0));
        assert_eq!(g.value_at(11.5, 40.5), Some(11.0));
        // Halfway along x between nodes 0 and 1, a quarter up to row 1: 0.5 + 0.5·4.
        assert_eq!(g.value_at(10.25, 40.125), Some(2.5));
        assert_eq!(g.value_at(11.6, 40.0), None);
        assert_eq!(g.guess_crs(), Crs::Geographic);
    }

    #[test]
    fn crop_keeps_the_nodes_in_the_box() {
        let g = grid().crop((10.4, 11.0), (40.25, 41.0)).unwrap();
        assert_eq!((g.ncols, g.nrows), (2, 2));
        assert_eq!((g.west, g.south), (10.5, 40.25));
        assert_eq!(g.z, vec![5.0, 6.0, 9.0, 10.0]);
        assert!(grid().crop((20.0, 21.0), (40.0, 41.0)).is_none());
    }
}
