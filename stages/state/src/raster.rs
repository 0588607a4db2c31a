//! The geometry of a regular grid in the local frame, shared by the DEM and the inundation maps.

/// A regular grid of square cells in the local metric frame, `ncols × nrows`, row-major from
/// the south row. Values sit at cell centres (a DEM's nodes): centre `(col, row)` lies at local
/// `(x0 + col·cell, y0 + row·cell)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Raster {
    /// Number of columns (west to east).
    pub ncols: usize,
    /// Number of rows (south to north).
    pub nrows: usize,
    /// Cell size (node spacing) \[m\].
    pub cell: f64,
    /// Local x of the centre of cell (0, 0), the south-west one \[m\].
    pub x0: f64,
    /// Local y of the centre of cell (0, 0), the south-west one \[m\].
    pub y0: f64,
    /// Map coordinates of the local frame's origin, kept for writing results back in map
    /// coordinates.
    pub origin: (f64, f64),
}

impl Raster {
    /// A grid whose lower-left corner is the local origin: `x0 = y0 = cell/2`.
    pub fn from_corner(ncols: usize, nrows: usize, cell: f64, origin: (f64, f64)) -> Raster {
        let half = cell / 2.0;
        Raster {
            ncols,
            nrows,
            cell,
            x0: half,
            y0: half,
            origin,
        }
    }

    /// Number of cells, `ncols · nrows`.
    pub fn len(&self) -> usize {
        self.ncols * self.nrows
    }

    /// Whether the grid has no cell.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Row-major index of cell `(col, row)`: `row · ncols + col` (no bounds check).
    pub fn index(&self, col: usize, row: usize) -> usize {
        row * self.ncols + col
    }

    /// Local x of the centres of column `col` \[m\]: `x0 + col·cell`.
    pub fn x(&self, col: usize) -> f64 {
        self.x0 + col as f64 * self.cell
    }

    /// Local y of the centres of row `row` \[m\]: `y0 + row·cell`.
    pub fn y(&self, row: usize) -> f64 {
        self.y0 + row as f64 * self.cell
    }

    /// Local `(x, y)` of the centre of cell `(col, row)` \[m\] (no bounds check).
    pub fn centre(&self, col: usize, row: usize) -> (f64, f64) {
        (self.x(col), self.y(row))
    }

    /// Local `(x, y)` of the grid's lower-left corner \[m\]: half a cell south-west of the
    /// centre of cell (0, 0).
    pub fn corner(&self) -> (f64, f64) {
        (self.x0 - self.cell / 2.0, self.y0 - self.cell / 2.0)
    }

    /// Fractional `(col, row)` of local `(x, y)`: `((x − x0)/cell, (y − y0)/cell)`, so cell
    /// centres fall on whole numbers. Unbounded (may be negative or past the last cell).
    pub fn position(&self, x: f64, y: f64) -> (f64, f64) {
        ((x - self.x0) / self.cell, (y - self.y0) / self.cell)
    }

    /// `(col, row)` of the cell containing local `(x, y)` (the nearest centre), unbounded: may
    /// be negative or past the last cell.
    pub fn nearest(&self, x: f64, y: f64) -> (isize, isize) {
        let (fc, fr) = self.position(x, y);
        (fc.round() as isize, fr.round() as isize)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centres_indices_and_corner() {
        let g = Raster::from_corner(4, 3, 10.0, (1000.0, 2000.0));
        assert_eq!((g.x0, g.y0, g.len()), (5.0, 5.0, 12));
        assert!(!g.is_empty());
        assert_eq!(g.centre(3, 2), (35.0, 25.0));
        assert_eq!(g.index(3, 2), 11);
        assert_eq!(g.corner(), (0.0, 0.0));
        assert_eq!(g.position(20.0, 5.0), (1.5, 0.0));
        assert_eq!(g.nearest(21.0, -4.0), (2, -1));
    }
}
