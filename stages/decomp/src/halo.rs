//! Halo particles of each subdomain, exactly from the positions.

use crate::Decomposition;
use runup_state::{Kind, Particles};

/// (rank, particle) for every particle within 2h (horizontally) of a rectangle of a rank
/// other than its owner; sorted by rank, then particle.
pub(crate) fn box_halo(d: &Decomposition, p: &Particles) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    let mut near = Vec::new();
    for j in 0..p.len() {
        near.clear();
        d.tree.near(p.pos[j].x, p.pos[j].y, d.support, &mut near);
        for &r in &near {
            if r as u32 != d.owner[j] {
                out.push((r as u32, j as u32));
            }
        }
    }
    out.sort_unstable();
    out
}

/// A cell list of cubes of side `cell` over all particles (counting sort).
struct Cells {
    min: [f64; 3],
    cell: f64,
    dims: [usize; 3],
    start: Vec<u32>,
    items: Vec<u32>,
}

impl Cells {
    fn new(p: &Particles, cell: f64) -> Self {
        let mut min = [f64::INFINITY; 3];
        let mut max = [f64::NEG_INFINITY; 3];
        for q in &p.pos {
            for c in 0..3 {
                min[c] = min[c].min(q[c]);
                max[c] = max[c].max(q[c]);
            }
        }
        let dims = [0, 1, 2].map(|c| (((max[c] - min[c]) / cell).floor() as usize + 1).max(1));
        let mut cells = Self {
            min,
            cell,
            dims,
            start: vec![0; dims[0] * dims[1] * dims[2] + 1],
            items: vec![0; p.len()],
        };
        let idx: Vec<usize> = p.pos.iter().map(|q| cells.index(cells.coords(q))).collect();
        for &k in &idx {
            cells.start[k + 1] += 1;
        }
        for k in 0..cells.start.len() - 1 {
            cells.start[k + 1] += cells.start[k];
        }
        let mut fill = cells.start.clone();
        for (i, &k) in idx.iter().enumerate() {
            cells.items[fill[k] as usize] = i as u32;
            fill[k] += 1;
        }
        cells
    }

    fn coords(&self, q: &runup_state::Vec3) -> [usize; 3] {
        [0, 1, 2].map(|c| {
            (((q[c] - self.min[c]) / self.cell).floor().max(0.0) as usize).min(self.dims[c] - 1)
        })
    }

    fn index(&self, c: [usize; 3]) -> usize {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }

    /// Calls `f(i)` for every particle in the 27 cells around `q`'s cell, until it returns
    /// true; returns whether one did.
    fn any_near(&self, q: &runup_state::Vec3, mut f: impl FnMut(usize) -> bool) -> bool {
        let c = self.coords(q);
        let range = |k: usize| k.saturating_sub(1)..=(k + 1);
        for z in range(c[2]).filter(|&z| z < self.dims[2]) {
            for y in range(c[1]).filter(|&y| y < self.dims[1]) {
                for x in range(c[0]).filter(|&x| x < self.dims[0]) {
                    let k = self.index([x, y, z]);
                    let (a, b) = (self.start[k] as usize, self.start[k + 1] as usize);
                    if self.items[a..b].iter().any(|&i| f(i as usize)) {
                        return true;
                    }
                }
            }
        }
        false
    }
}

/// The box-halo entries (rank, j) that rank actually reads: some particle i it owns lies
/// within 2h of j (3D, r < 2h) and i or j is fluid. Sorted by rank, then particle.
pub(crate) fn needed_halo(d: &Decomposition, p: &Particles) -> Vec<(u32, u32)> {
    let cells = Cells::new(p, d.support);
    let s2 = d.support * d.support;
    box_halo(d, p)
        .into_iter()
        .filter(|&(rank, j)| {
            let j = j as usize;
            let fluid_j = p.kind[j] == Kind::Fluid;
            cells.any_near(&p.pos[j], |i| {
                d.owner[i] == rank
                    && (fluid_j || p.kind[i] == Kind::Fluid)
                    && (p.pos[i] - p.pos[j]).norm_squared() < s2
            })
        })
        .collect()
}
