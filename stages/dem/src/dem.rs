//! The terrain height field and its queries.

use crate::axis::{bracket, index_range};
use crate::{Georef, MapCrs, TransverseMercator};
use runup_state::Raster;

/// Terrain height field in a local metric frame. Nodes are cell centres.
///
/// Node `(col, row)` lies at local `(x0 + col·cell, y0 + row·cell)` of [`Dem::grid`]: columns
/// run east, rows run north from the south row. Grids read from a file (and those made by
/// [`Dem::from_fn`]) have `x0 = y0 = cell/2`, so the grid's lower-left corner is the local
/// origin.
#[derive(Clone, Debug, PartialEq)]
pub struct Dem {
    /// The nodes' geometry (`ncols × nrows` at spacing `cell`, node (0, 0) the south-west one)
    /// and the map coordinates of the local frame's origin (the grid's lower-left corner),
    /// kept for writing results back in map coordinates.
    pub grid: Raster,
    /// Elevation \[m, + up\], row-major from the south row: `z[grid.index(col, row)]`;
    /// `f64::NAN` where the file had NODATA.
    pub z: Vec<f64>,
    /// For DEMs read in longitude/latitude: the projection whose easting/northing
    /// the grid's `origin` is in (map coordinates are then lon/lat through it). `None` for
    /// projected DEMs, whose map coordinates are `origin + local`.
    pub projection: Option<TransverseMercator>,
    /// The map coordinate system the DEM came in (its file's `.prj`, EPSG code, units), to
    /// write results back in it; [`MapCrs::default`] for a DEM made in code.
    pub crs: MapCrs,
}

impl Dem {
    /// Elevation of node `(col, row)` (row counted from the south); NaN where NODATA.
    ///
    /// # Panics
    /// If `col >= ncols` or `row >= nrows`.
    pub fn node(&self, col: usize, row: usize) -> f64 {
        let g = &self.grid;
        assert!(
            col < g.ncols && row < g.nrows,
            "node ({col}, {row}) outside a {}×{} grid",
            g.ncols,
            g.nrows
        );
        self.z[g.index(col, row)]
    }

    /// Local coordinates of node `(col, row)` \[m\]. Defined for any indices (no bounds check).
    pub fn node_xy(&self, col: usize, row: usize) -> (f64, f64) {
        self.grid.centre(col, row)
    }

    /// Bilinear interpolation between the 4 nodes surrounding local `(x, y)`.
    ///
    /// `None` outside the node hull (see [`Dem::extent`]; its edges are inside), for non-finite
    /// coordinates, or if any of the 4 nodes is NODATA.
    pub fn height_at(&self, x: f64, y: f64) -> Option<f64> {
        let g = &self.grid;
        let (fx, fy) = g.position(x, y);
        let (i0, i1, tx) = bracket(fx, g.ncols)?;
        let (j0, j1, ty) = bracket(fy, g.nrows)?;
        let at = |i: usize, j: usize| self.z[g.index(i, j)];
        let (z00, z10, z01, z11) = (at(i0, j0), at(i1, j0), at(i0, j1), at(i1, j1));
        if [z00, z10, z01, z11].iter().any(|z| z.is_nan()) {
            return None;
        }
        let south = z00 + tx * (z10 - z00);
        let north = z01 + tx * (z11 - z01);
        Some(south + ty * (north - south))
    }

    /// `(xmin, xmax, ymin, ymax)` of the nodes, local \[m\].
    pub fn extent(&self) -> (f64, f64, f64, f64) {
        let g = &self.grid;
        let (xmax, ymax) = self.node_xy(g.ncols.saturating_sub(1), g.nrows.saturating_sub(1));
        (g.x0, xmax, g.y0, ymax)
    }

    /// `(min, max)` elevation over the non-NaN nodes; `(NaN, NaN)` if there are none.
    pub fn z_range(&self) -> (f64, f64) {
        let (lo, hi) = self
            .z
            .iter()
            .filter(|z| !z.is_nan())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &z| {
                (lo.min(z), hi.max(z))
            });
        if lo > hi {
            (f64::NAN, f64::NAN)
        } else {
            (lo, hi)
        }
    }

    /// A synthetic DEM with `z = f(x, y)` at every node, for tests and tools.
    ///
    /// `x0 = y0 = cell/2` (the lower-left corner is local `(0, 0)`) and `origin = (0, 0)`.
    pub fn from_fn(ncols: usize, nrows: usize, cell: f64, f: impl Fn(f64, f64) -> f64) -> Dem {
        let grid = Raster::from_corner(ncols, nrows, cell, (0.0, 0.0));
        let z = (0..nrows)
            .flat_map(|row| (0..ncols).map(move |col| (col, row)))
            .map(|(col, row)| f(grid.x(col), grid.y(row)))
            .collect();
        Dem {
            grid,
            z,
            projection: None,
            crs: MapCrs::default(),
        }
    }

    /// One line for `runup check`: grid size, spacing, local extent, elevations and how the
    /// local frame sits in map coordinates.
    pub fn describe(&self) -> String {
        let (x0, x1, y0, y1) = self.extent();
        let (z0, z1) = self.z_range();
        let frame = match &self.projection {
            Some(tm) => format!(
                "lon/lat projected by transverse Mercator about ({:.6}°, {:.6}°)",
                tm.lon0, tm.lat0
            ),
            None => format!(
                "map = local + ({}, {})",
                self.grid.origin.0, self.grid.origin.1
            ),
        };
        let u = self.crs.units;
        let units = if u == crate::Units::METRES {
            String::new()
        } else {
            format!(
                "; the file's coordinates in {}, elevations in {}, converted to metres",
                crate::units::describe(u.linear),
                crate::units::describe(u.vertical)
            )
        };
        format!(
            "{} × {} nodes at {:.3} m; local x ∈ [{x0:.1}, {x1:.1}] m, y ∈ [{y0:.1}, {y1:.1}] m; \
             z ∈ [{z0:.2}, {z1:.2}] m; {frame}{units}",
            self.grid.ncols, self.grid.nrows, self.grid.cell
        )
    }

    /// What it takes to write grids of the local frame back in the DEM's map coordinates.
    pub fn georef(&self) -> Georef {
        Georef {
            crs: self.crs.clone(),
            projection: self.projection,
        }
    }

    /// Local `(x, y)` \[m\] of a point in the DEM's map coordinates (lon/lat degrees for
    /// geographic DEMs, see [`Dem::projection`]).
    pub fn map_to_local(&self, x: f64, y: f64) -> (f64, f64) {
        let (e, n) = match &self.projection {
            Some(tm) => tm.forward(x, y),
            None => (x, y),
        };
        (e - self.grid.origin.0, n - self.grid.origin.1)
    }

    /// Map coordinates of local `(x, y)` \[m\]: the inverse of [`Dem::map_to_local`].
    pub fn local_to_map(&self, x: f64, y: f64) -> (f64, f64) {
        let (e, n) = (x + self.grid.origin.0, y + self.grid.origin.1);
        match &self.projection {
            Some(tm) => tm.inverse(e, n),
            None => (e, n),
        }
    }

    /// Keeps the nodes inside local `x ∈ [x0, x1]`, `y ∈ [y0, y1]` (edges included), moving
    /// the local origin so that the kept grid's lower-left corner is `(0, 0)` again. `None` if
    /// no node is inside.
    pub fn crop(&self, x: (f64, f64), y: (f64, f64)) -> Option<Dem> {
        let g = &self.grid;
        let half = g.cell / 2.0;
        let cols = index_range(x.0, x.1, g.x0, g.cell, g.ncols)?;
        let rows = index_range(y.0, y.1, g.y0, g.cell, g.nrows)?;
        let z = rows
            .clone()
            .flat_map(|r| &self.z[g.index(cols.start, r)..g.index(cols.end, r)])
            .copied()
            .collect();
        let (west, south) = self.node_xy(cols.start, rows.start);
        let (lx, ly) = (west - half, south - half);
        let origin = (g.origin.0 + lx, g.origin.1 + ly);
        Some(Dem {
            grid: Raster::from_corner(cols.len(), rows.len(), g.cell, origin),
            z,
            projection: self.projection,
            crs: self.crs.clone(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane(x: f64, y: f64) -> f64 {
        3.0 + 0.25 * x - 0.5 * y
    }

    #[test]
    fn from_fn_places_nodes_at_cell_centres() {
        let dem = Dem::from_fn(4, 3, 10.0, plane);
        assert_eq!((dem.grid.ncols, dem.grid.nrows, dem.z.len()), (4, 3, 12));
        assert_eq!(dem.node_xy(0, 0), (5.0, 5.0));
        assert_eq!(dem.node_xy(3, 2), (35.0, 25.0));
        assert_eq!(dem.extent(), (5.0, 35.0, 5.0, 25.0));
        assert_eq!(dem.node(3, 2), plane(35.0, 25.0));
        assert_eq!(dem.z[2 * 4 + 3], dem.node(3, 2));
    }

    #[test]
    fn height_at_is_exact_on_a_plane() {
        let dem = Dem::from_fn(5, 4, 2.0, plane);
        let (xmin, xmax, ymin, ymax) = dem.extent();
        for i in 0..=20 {
            for j in 0..=20 {
                let x = xmin + (xmax - xmin) * i as f64 / 20.0;
                let y = ymin + (ymax - ymin) * j as f64 / 20.0;
                let z = dem.height_at(x, y).expect("inside the hull");
                assert!((z - plane(x, y)).abs() < 1e-12, "({x}, {y}): {z}");
            }
        }
    }

    #[test]
    fn height_at_is_none_outside_the_hull_or_near_nodata() {
        let mut dem = Dem::from_fn(3, 3, 1.0, plane);
        let (xmin, xmax, ymin, ymax) = dem.extent();
        assert!(dem.height_at(xmin - 1e-9, ymin).is_none());
        assert!(dem.height_at(xmax + 1e-9, ymin).is_none());
        assert!(dem.height_at(xmin, ymax + 1e-9).is_none());
        assert!(dem.height_at(f64::NAN, 1.0).is_none());
        assert!(dem.height_at(xmax, ymax).is_some());
        dem.z[8] = f64::NAN; // north-east node (2, 2)
        assert!(dem.height_at(2.0, 2.0).is_none()); // in the cell it corners
        assert!(dem.height_at(xmax, ymax).is_none()); // on it
        assert!(dem.height_at(1.0, 2.4).is_some()); // in the next cell west
    }

    /// Issue #27's case: 7 rows at 0.05 m from 0 put the last node at 6·0.05 = 0.3, but
    /// 0.3 / 0.05 = 5.999999999999999 and 0.30000000000000004 / 0.05 = 6.000000000000001: the
    /// edge node within rounding is the node.
    #[test]
    fn edge_nodes_within_rounding_are_on_the_grid() {
        let dem = Dem::from_fn(7, 7, 0.05, |x, y| x + y);
        let (x0, x1, y0, y1) = dem.extent();
        let step = (y1 - y0) / 6.0;
        let y = y0 + 6.0 * step;
        assert!(dem.height_at(x0, y).is_some(), "y = {y}, y1 = {y1}");
        for k in 0..=6 {
            let x = x0 + k as f64 * (x1 - x0) / 6.0;
            assert!(
                dem.height_at(x, y1 + 2.0 * f64::EPSILON).is_some(),
                "x = {x}"
            );
        }
        assert!(dem.height_at(x1 + 1e-9, y0).is_none());
    }

    #[test]
    fn single_node_grid_answers_only_at_its_node() {
        let dem = Dem::from_fn(1, 1, 4.0, |_, _| 7.0);
        assert_eq!(dem.height_at(2.0, 2.0), Some(7.0));
        assert_eq!(dem.height_at(2.1, 2.0), None);
        assert_eq!(dem.extent(), (2.0, 2.0, 2.0, 2.0));
    }

    #[test]
    fn z_range_skips_nan() {
        let mut dem = Dem::from_fn(3, 1, 1.0, |x, _| x);
        dem.z[2] = f64::NAN;
        assert_eq!(dem.z_range(), (0.5, 1.5));
        dem.z.fill(f64::NAN);
        let (lo, hi) = dem.z_range();
        assert!(lo.is_nan() && hi.is_nan());
    }
}
