//! Cell-linked list with dense cells, built by counting sort each step.
//!
//! Cells are cubes of side ≥ the interaction radius, numbered x-fastest, so the three cells of
//! a row (x−1, x, x+1) are one contiguous range of the sorted particle order: a particle's
//! candidates are 9 ranges, not 27 cells.

use runup_state::Vec3;

/// Dense cell grid over a fixed box; `order` lists particle slots sorted by cell (stable, so
/// the order within a cell is by slot — deterministic whatever the thread count).
#[derive(Debug, Clone, Default)]
pub struct CellGrid {
    origin: Vec3,
    inv_cell: [f64; 3],
    dims: [usize; 3],
    /// `cell_start[c]..cell_start[c + 1]` indexes `order` for cell c.
    pub cell_start: Vec<u32>,
    /// Particle slots in cell order.
    pub order: Vec<u32>,
    /// Prefix count of fluid particles over cells: fluid in cells [a, b) is
    /// `fluid_start[b] − fluid_start[a]`.
    fluid_start: Vec<u32>,
    cell_of: Vec<u32>,
}

impl CellGrid {
    /// A grid covering [min, max] with cells of side at least `cell`.
    pub fn new(min: Vec3, max: Vec3, cell: f64) -> Self {
        let dims = [0, 1, 2].map(|c| (((max[c] - min[c]) / cell).floor() as usize).max(1));
        let ncell = dims[0]
            .checked_mul(dims[1])
            .and_then(|n| n.checked_mul(dims[2]))
            .filter(|&n| n < u32::MAX as usize)
            .expect("cell grid too large: the domain is too big for the smoothing length");
        // Stretch the cells so the grid spans the box exactly (each side stays ≥ `cell`).
        let inv_cell = [0, 1, 2].map(|c| 1.0 / ((max[c] - min[c]) / dims[c] as f64).max(cell));
        Self {
            origin: min,
            inv_cell,
            dims,
            cell_start: vec![0; ncell + 1],
            order: Vec::new(),
            fluid_start: vec![0; ncell + 1],
            cell_of: Vec::new(),
        }
    }

    /// Cells along each axis.
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// Integer cell coordinates of a position (clamped into the grid).
    #[inline]
    pub fn coords(&self, p: &Vec3) -> [usize; 3] {
        [0, 1, 2].map(|c| {
            let f = ((p[c] - self.origin[c]) * self.inv_cell[c]).floor();
            (f.max(0.0) as usize).min(self.dims[c] - 1)
        })
    }

    /// Linear index of cell coordinates.
    #[inline]
    pub fn index(&self, i: [usize; 3]) -> usize {
        i[0] + self.dims[0] * (i[1] + self.dims[1] * i[2])
    }

    /// Sorts the particle slots by cell (counting sort, O(N + cells)) and counts the fluid
    /// particles (`is_fluid(slot)`) per cell.
    pub fn build(&mut self, pos: &[Vec3], is_fluid: impl Fn(usize) -> bool) {
        let mut cell_of = std::mem::take(&mut self.cell_of);
        cell_of.clear();
        cell_of.extend(pos.iter().map(|p| self.index(self.coords(p)) as u32));
        self.cell_of = cell_of;
        self.cell_start.fill(0);
        for &c in &self.cell_of {
            self.cell_start[c as usize + 1] += 1;
        }
        for c in 1..self.cell_start.len() {
            self.cell_start[c] += self.cell_start[c - 1];
        }
        self.order.resize(pos.len(), 0);
        // Scatter with a running cursor per cell; `cell_start` is shifted back afterwards.
        for (slot, &c) in self.cell_of.iter().enumerate() {
            let k = &mut self.cell_start[c as usize];
            self.order[*k as usize] = slot as u32;
            *k += 1;
        }
        for c in (1..self.cell_start.len()).rev() {
            self.cell_start[c] = self.cell_start[c - 1];
        }
        self.cell_start[0] = 0;
        self.fluid_start.fill(0);
        for (slot, &c) in self.cell_of.iter().enumerate() {
            if is_fluid(slot) {
                self.fluid_start[c as usize + 1] += 1;
            }
        }
        for c in 1..self.fluid_start.len() {
            self.fluid_start[c] += self.fluid_start[c - 1];
        }
    }

    /// Whether any fluid particle lies in the 27 cells around cell `i`.
    #[inline]
    pub fn fluid_near(&self, i: [usize; 3]) -> bool {
        let x0 = i[0].saturating_sub(1);
        let x1 = (i[0] + 1).min(self.dims[0] - 1);
        for z in i[2].saturating_sub(1)..=(i[2] + 1).min(self.dims[2] - 1) {
            for y in i[1].saturating_sub(1)..=(i[1] + 1).min(self.dims[1] - 1) {
                let a = self.fluid_start[self.index([x0, y, z])];
                let b = self.fluid_start[self.index([x1, y, z]) + 1];
                if b > a {
                    return true;
                }
            }
        }
        false
    }

    /// Calls `f(range)` for the 9 contiguous ranges of sorted positions around cell `i`.
    #[inline]
    pub fn for_each_neighbour_range(&self, i: [usize; 3], mut f: impl FnMut(usize, usize)) {
        let x0 = i[0].saturating_sub(1);
        let x1 = (i[0] + 1).min(self.dims[0] - 1);
        for z in i[2].saturating_sub(1)..=(i[2] + 1).min(self.dims[2] - 1) {
            for y in i[1].saturating_sub(1)..=(i[1] + 1).min(self.dims[1] - 1) {
                let a = self.cell_start[self.index([x0, y, z])] as usize;
                let b = self.cell_start[self.index([x1, y, z]) + 1] as usize;
                f(a, b);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every pair within the radius is found exactly once, as brute force finds them.
    #[test]
    fn finds_all_pairs() {
        let pts: Vec<Vec3> = (0..400)
            .map(|i| {
                let t = i as f64;
                Vec3::new(
                    (t * 0.618).fract() * 5.0,
                    (t * 0.414).fract() * 3.0,
                    (t * 0.732).fract() * 2.0,
                )
            })
            .collect();
        let r = 0.7;
        let mut g = CellGrid::new(Vec3::zeros(), Vec3::new(5.0, 3.0, 2.0), r);
        g.build(&pts, |i| i % 3 == 0);
        for (a, p) in pts.iter().enumerate() {
            let mut found = Vec::new();
            g.for_each_neighbour_range(g.coords(p), |lo, hi| {
                for &b in &g.order[lo..hi] {
                    if (pts[b as usize] - p).norm() < r {
                        found.push(b as usize);
                    }
                }
            });
            found.sort_unstable();
            let near = found.iter().any(|&b| b % 3 == 0);
            if near {
                assert!(g.fluid_near(g.coords(p)));
            }
            let brute: Vec<usize> = (0..pts.len())
                .filter(|&b| (pts[b] - p).norm() < r)
                .collect();
            assert_eq!(found, brute, "particle {a}");
        }
    }
}
