//! Closed triangle meshes from STL files (via `stl_io`), with an inside test by ray parity.

use runup_state::Vec3;
use std::path::Path;

/// A closed triangle mesh, binned in the x–y plane for inside tests.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    triangles: Vec<[Vec3; 3]>,
    min: Vec3,
    max: Vec3,
    /// Bins of an x–y grid (`nx` × `ny` over the bounds): triangle indices whose projection
    /// overlaps each bin.
    bins: Vec<Vec<u32>>,
    nx: usize,
    ny: usize,
}

impl Mesh {
    /// Reads a binary or ASCII STL file.
    pub fn read(path: &Path) -> Result<Self, String> {
        let mut f = std::fs::File::open(path).map_err(|e| format!("cannot open: {e}"))?;
        let reader = stl_io::create_stl_reader(&mut f).map_err(|e| format!("not STL: {e}"))?;
        let mut triangles = Vec::new();
        for (k, t) in reader.enumerate() {
            let t = t.map_err(|e| format!("facet {k}: {e}"))?;
            let v = t
                .vertices
                .map(|v| Vec3::new(f64::from(v[0]), f64::from(v[1]), f64::from(v[2])));
            if v.iter().any(|p| !p.iter().all(|c| c.is_finite())) {
                return Err(format!("facet {k} has a non-finite vertex"));
            }
            triangles.push(v);
        }
        Self::new(triangles)
    }

    /// A mesh of `triangles`; refuses an empty or open one (an edge not shared by exactly two
    /// triangles), which has no inside.
    pub fn new(triangles: Vec<[Vec3; 3]>) -> Result<Self, String> {
        if triangles.is_empty() {
            return Err("the mesh has no triangles".into());
        }
        let mut edges = std::collections::HashMap::new();
        let key = |p: &Vec3| p.map(f64::to_bits);
        for t in &triangles {
            for e in 0..3 {
                let (a, b) = (key(&t[e]), key(&t[(e + 1) % 3]));
                let k = if a.as_slice() < b.as_slice() {
                    (a, b)
                } else {
                    (b, a)
                };
                *edges.entry(k).or_insert(0u32) += 1;
            }
        }
        let open = edges.values().filter(|&&n| n != 2).count();
        if open > 0 {
            return Err(format!(
                "the mesh is not closed: {open} edges are not shared by exactly two facets \
                 (a solid needs a watertight surface; repair it, e.g. in MeshLab)"
            ));
        }
        Ok(Self::binned(triangles))
    }

    fn binned(triangles: Vec<[Vec3; 3]>) -> Self {
        let mut min = Vec3::repeat(f64::INFINITY);
        let mut max = Vec3::repeat(f64::NEG_INFINITY);
        for p in triangles.iter().flatten() {
            min = min.inf(p);
            max = max.sup(p);
        }
        let n = ((triangles.len() as f64).sqrt().ceil() as usize).clamp(1, 256);
        let (nx, ny) = (n, n);
        let mut bins = vec![Vec::new(); nx * ny];
        let cell = |v: f64, lo: f64, hi: f64, n: usize| {
            let f = if hi > lo { (v - lo) / (hi - lo) } else { 0.0 };
            ((f * n as f64) as usize).min(n - 1)
        };
        for (k, t) in triangles.iter().enumerate() {
            let lo = t[0].inf(&t[1]).inf(&t[2]);
            let hi = t[0].sup(&t[1]).sup(&t[2]);
            for j in cell(lo.y, min.y, max.y, ny)..=cell(hi.y, min.y, max.y, ny) {
                for i in cell(lo.x, min.x, max.x, nx)..=cell(hi.x, min.x, max.x, nx) {
                    bins[j * nx + i].push(k as u32);
                }
            }
        }
        Self {
            triangles,
            min,
            max,
            bins,
            nx,
            ny,
        }
    }

    /// The mesh scaled by `scale` about the origin, then moved by `offset`.
    pub fn transformed(self, scale: f64, offset: Vec3) -> Self {
        let t = self
            .triangles
            .into_iter()
            .map(|t| t.map(|p| p * scale + offset))
            .collect();
        Self::binned(t)
    }

    /// Axis-aligned bounds `(min, max)` \[m\].
    pub fn bounds(&self) -> (Vec3, Vec3) {
        (self.min, self.max)
    }

    /// Number of triangles.
    pub fn len(&self) -> usize {
        self.triangles.len()
    }

    /// Whether the mesh has no triangles (never, once built).
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    /// Whether `q` lies inside: a vertical ray upwards from `q` crosses the surface an odd
    /// number of times (edges and vertices count on one side only, so a ray through a shared
    /// edge is counted once).
    pub fn contains(&self, q: &Vec3) -> bool {
        if (0..3).any(|c| q[c] < self.min[c] || q[c] > self.max[c]) {
            return false;
        }
        let cell = |v: f64, lo: f64, hi: f64, n: usize| {
            let f = if hi > lo { (v - lo) / (hi - lo) } else { 0.0 };
            ((f * n as f64) as usize).min(n - 1)
        };
        let bin = cell(q.y, self.min.y, self.max.y, self.ny) * self.nx
            + cell(q.x, self.min.x, self.max.x, self.nx);
        let mut crossings = 0u32;
        for &k in &self.bins[bin] {
            let [a, b, c] = self.triangles[k as usize];
            // Edge functions in the x–y plane, with a top-left style tie rule.
            let edge = |p: &Vec3, r: &Vec3| (r.x - p.x) * (q.y - p.y) - (r.y - p.y) * (q.x - p.x);
            let (w0, w1, w2) = (edge(&b, &c), edge(&c, &a), edge(&a, &b));
            let area = w0 + w1 + w2;
            if area == 0.0 {
                continue; // a vertical facet: the ray grazes it
            }
            let inside = |w: f64, p: &Vec3, r: &Vec3| {
                let w = w * area.signum();
                w > 0.0 || (w == 0.0 && (r.y > p.y || (r.y == p.y && r.x < p.x)))
            };
            if inside(w0, &b, &c) && inside(w1, &c, &a) && inside(w2, &a, &b) {
                let z = (w0 * a.z + w1 * b.z + w2 * c.z) / area;
                if z > q.z {
                    crossings += 1;
                }
            }
        }
        crossings % 2 == 1
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The 12 triangles of the box [min, max].
    pub(crate) fn box_triangles(min: Vec3, max: Vec3) -> Vec<[Vec3; 3]> {
        let c = |i: usize| {
            Vec3::new(
                if i & 1 == 0 { min.x } else { max.x },
                if i & 2 == 0 { min.y } else { max.y },
                if i & 4 == 0 { min.z } else { max.z },
            )
        };
        let quads = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        quads
            .iter()
            .flat_map(|q| [[c(q[0]), c(q[1]), c(q[2])], [c(q[0]), c(q[2]), c(q[3])]])
            .collect()
    }

    #[test]
    fn a_box_mesh_contains_what_the_box_does() {
        let (lo, hi) = (Vec3::new(0.1, 0.2, 0.3), Vec3::new(1.1, 0.9, 0.8));
        let m = Mesh::new(box_triangles(lo, hi)).unwrap();
        let mut n = 0;
        for i in 0..23 {
            for j in 0..23 {
                for k in 0..23 {
                    // A lattice that passes exactly through the mesh's shared diagonals too.
                    let q = Vec3::new(i as f64 * 0.05, j as f64 * 0.05, k as f64 * 0.05);
                    let strict = (0..3).all(|c| q[c] > lo[c] + 1e-12 && q[c] < hi[c] - 1e-12);
                    let outside = (0..3).any(|c| q[c] < lo[c] - 1e-12 || q[c] > hi[c] + 1e-12);
                    if strict {
                        assert!(m.contains(&q), "{q:?} is inside");
                        n += 1;
                    }
                    if outside {
                        assert!(!m.contains(&q), "{q:?} is outside");
                    }
                }
            }
        }
        assert!(n > 1000);
    }

    #[test]
    fn an_open_mesh_is_refused() {
        let mut t = box_triangles(Vec3::zeros(), Vec3::repeat(1.0));
        t.pop();
        let e = Mesh::new(t).unwrap_err();
        assert!(e.contains("not closed"), "{e}");
    }
}
