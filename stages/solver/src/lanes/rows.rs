//! A window's rows of cells, cached for consecutive particles of one cell.

use super::*;

/// The most rows a window has (reach ≤ 3).
pub(super) const MAX_ROWS: usize = 49;

/// One cell's rows of one list: (lo, hi, r_y and r_z of the particle's cell corner relative
/// to the row's), cached for the particles of a cell, which follow each other.
#[derive(Clone, Copy)]
pub(super) struct Rows {
    pub(super) cell: usize,
    pub(super) n: usize,
    pub(super) rows: [(u32, u32, f32, f32); MAX_ROWS],
}

impl Default for Rows {
    fn default() -> Self {
        Self {
            cell: usize::MAX,
            n: 0,
            rows: [(0, 0, 0.0, 0.0); MAX_ROWS],
        }
    }
}

impl Rows {
    /// The rows of `list` around linear cell `cell`, unless these are already that cell's
    /// (consecutive places share cells: the cell's coordinates, two integer divisions, are
    /// worked out only on a change), or none where [`CellList::near`] says the window is
    /// empty.
    #[inline(always)]
    pub(super) fn fill(&mut self, grid: &CellGrid, list: &CellList, cell: usize, side: [f64; 3]) {
        if cell == self.cell {
            return;
        }
        self.cell = cell;
        if !list.near(cell) {
            self.n = 0;
            return;
        }
        let c = grid.coords_of(cell);
        let mut n = 0;
        let rows = &mut self.rows;
        grid.for_each_row(list, c, |lo, hi, y, z| {
            let dy = ((c[1] as f64 - y as f64) * side[1]) as f32;
            let dz = ((c[2] as f64 - z as f64) * side[2]) as f32;
            rows[n] = (lo as u32, hi as u32, dy, dz);
            n += 1;
        });
        self.n = n;
    }

    #[inline(always)]
    pub(super) fn rows(&self) -> &[(u32, u32, f32, f32)] {
        &self.rows[..self.n]
    }
}
