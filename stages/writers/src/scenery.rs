//! What the log shows besides particles: the terrain as a triangle mesh and the wave-maker as
//! a box, both in the scene's local frame.

use runup_dem::Dem;
use runup_state::{Kind, Particles, Vec3};

/// The terrain surface as an indexed triangle list, decimated to a bounded triangle count.
#[derive(Debug, Clone, PartialEq)]
pub struct TerrainMesh {
    /// Vertices, local \[m\].
    pub points: Vec<[f64; 3]>,
    /// Per-vertex colours, RGBA in [0, 1]: sand below sea level, green, brown, grey and white
    /// with height above it.
    pub colors: Vec<[f64; 4]>,
    /// Three vertex indices per triangle, counter-clockwise seen from above.
    pub indices: Vec<u32>,
    /// Every `step`-th DEM node in each direction is a vertex (the last row and column always).
    pub step: usize,
}

/// The node indices along an axis of `n` nodes when keeping every `step`-th and the last.
fn samples(n: usize, step: usize) -> Vec<usize> {
    let mut v: Vec<usize> = (0..n).step_by(step).collect();
    if v.last() != Some(&(n - 1)) {
        v.push(n - 1);
    }
    v
}

impl TerrainMesh {
    /// Triangulates `dem` with every `step`-th node, the smallest step giving at most
    /// `max_triangles` triangles (two per grid cell). Cells touching a NODATA node are left
    /// out. `None` if the DEM has fewer than 2×2 nodes or `max_triangles` is below 2.
    pub fn from_dem(dem: &Dem, max_triangles: usize, sea_level: f64) -> Option<Self> {
        let g = &dem.grid;
        if g.ncols < 2 || g.nrows < 2 || max_triangles < 2 {
            return None;
        }
        let cells = |s: usize| 2 * (g.ncols - 1).div_ceil(s) * (g.nrows - 1).div_ceil(s);
        let mut step = 1;
        while cells(step) > max_triangles {
            step += 1;
        }
        let (cols, rows) = (samples(g.ncols, step), samples(g.nrows, step));
        let (_, zmax) = dem.z_range();
        let relief = (zmax - sea_level).max(1.0);
        let mut points = Vec::with_capacity(cols.len() * rows.len());
        let mut colors = Vec::with_capacity(points.capacity());
        for &r in &rows {
            for &c in &cols {
                let (x, y) = dem.node_xy(c, r);
                let z = dem.node(c, r);
                points.push([x, y, if z.is_nan() { sea_level } else { z }]);
                colors.push(color((z - sea_level) / relief));
            }
        }
        let w = cols.len();
        let nan = |i: usize| dem.node(cols[i % w], rows[i / w]).is_nan();
        let mut indices = Vec::with_capacity(cells(step) * 3);
        for j in 0..rows.len() - 1 {
            for i in 0..w - 1 {
                let (a, b, c, d) = (
                    j * w + i,
                    j * w + i + 1,
                    (j + 1) * w + i,
                    (j + 1) * w + i + 1,
                );
                if [a, b, c, d].into_iter().any(nan) {
                    continue;
                }
                // Rows run north: (a, b, d) and (a, d, c) are counter-clockwise from above.
                for t in [a, b, d, a, d, c] {
                    indices.push(t as u32);
                }
            }
        }
        Some(Self {
            points,
            colors,
            indices,
            step,
        })
    }

    /// Number of triangles.
    pub fn triangles(&self) -> usize {
        self.indices.len() / 3
    }
}

/// A terrain colour for height `h` above sea level as a fraction of the relief (NaN: clear).
fn color(h: f64) -> [f64; 4] {
    if h.is_nan() {
        return [0.0, 0.0, 0.0, 0.0];
    }
    let stops: [(f64, [f64; 3]); 5] = [
        (-0.05, [0.76, 0.70, 0.50]), // sand (seabed and beach)
        (0.05, [0.36, 0.55, 0.27]),  // lowland green
        (0.4, [0.50, 0.42, 0.28]),   // brown
        (0.8, [0.55, 0.55, 0.55]),   // rock grey
        (1.0, [0.95, 0.95, 0.95]),   // peaks
    ];
    let h = h.clamp(stops[0].0, 1.0);
    let k = stops.iter().rposition(|s| s.0 <= h).unwrap_or(0).min(3);
    let (h0, c0) = stops[k];
    let (h1, c1) = stops[k + 1];
    let t = ((h - h0) / (h1 - h0)).clamp(0.0, 1.0);
    let mix = |i: usize| c0[i] + t * (c1[i] - c0[i]);
    [mix(0), mix(1), mix(2), 1.0]
}

/// The wave-maker as a box: the bounds of its particles in the frame of its line, and the
/// direction it moves in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PistonBox {
    /// Centre at displacement 0, local \[m\].
    pub centre: [f64; 3],
    /// Extent along the piston's line, along its stroke and vertically \[m\].
    pub size: [f64; 3],
    /// Unit stroke direction (horizontal); the box at displacement d is centred at
    /// `centre + d · normal`.
    pub normal: [f64; 3],
}

impl PistonBox {
    /// The bounds of the [`Kind::Piston`] particles of `p` (at displacement 0) moving along the
    /// horizontal unit vector `normal`; `None` without piston particles.
    pub fn from_particles(p: &Particles, normal: Vec3) -> Option<Self> {
        let along = Vec3::new(normal.y, -normal.x, 0.0);
        let axes = [along, normal, Vec3::z()];
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for (q, _) in p
            .pos
            .iter()
            .zip(&p.kind)
            .filter(|(_, &k)| k == Kind::Piston)
        {
            for c in 0..3 {
                let s = q.dot(&axes[c]);
                lo[c] = lo[c].min(s);
                hi[c] = hi[c].max(s);
            }
        }
        if lo[0] > hi[0] {
            return None;
        }
        let mid = |c: usize| 0.5 * (lo[c] + hi[c]);
        let centre = along * mid(0) + normal * mid(1) + Vec3::z() * mid(2);
        Some(Self {
            centre: [centre.x, centre.y, centre.z],
            size: [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]],
            normal: [normal.x, normal.y, normal.z],
        })
    }

    /// Rotation about z taking the box's x axis to the piston's line: `along = (n_y, −n_x)`.
    pub fn yaw(&self) -> f64 {
        (-self.normal[0]).atan2(self.normal[1])
    }

    /// Centre at displacement `d` \[m\].
    pub fn centre_at(&self, d: f64) -> [f64; 3] {
        [0, 1, 2].map(|c| self.centre[c] + d * self.normal[c])
    }

    /// Whether `q` lies in the box at displacement `d`, allowing `tol` \[m\] on every side.
    pub fn contains(&self, q: [f64; 3], d: f64, tol: f64) -> bool {
        let c = self.centre_at(d);
        let n = self.normal;
        let axes = [[n[1], -n[0], 0.0], n, [0.0, 0.0, 1.0]];
        (0..3).all(|k| {
            let s: f64 = (0..3).map(|i| (q[i] - c[i]) * axes[k][i]).sum();
            s.abs() <= 0.5 * self.size[k] + tol
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mesh_is_bounded_and_follows_the_dem() {
        let dem = Dem::from_fn(101, 51, 10.0, |x, y| 0.01 * x - 0.02 * y);
        let full = TerrainMesh::from_dem(&dem, usize::MAX, 0.0).unwrap();
        assert_eq!(full.step, 1);
        assert_eq!(full.triangles(), 2 * 100 * 50);
        assert_eq!(full.points.len(), 101 * 51);
        let small = TerrainMesh::from_dem(&dem, 1000, 0.0).unwrap();
        assert!(small.triangles() <= 1000, "{}", small.triangles());
        assert!(
            small.triangles() > 250,
            "needlessly coarse: {}",
            small.triangles()
        );
        // Every vertex lies on the DEM (a plane, so also every triangle), corners kept.
        for p in &small.points {
            assert!((p[2] - (0.01 * p[0] - 0.02 * p[1])).abs() < 1e-12);
        }
        assert_eq!(small.points[0], [5.0, 5.0, 0.05 - 0.1]);
        assert_eq!(small.points.last().unwrap()[..2], [1005.0, 505.0]);
        // Counter-clockwise from above: positive signed area.
        for t in small.indices.chunks(3) {
            let [a, b, c] = [0, 1, 2].map(|k| small.points[t[k] as usize]);
            let area = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]);
            assert!(area > 0.0);
        }
    }

    #[test]
    fn nodata_cells_are_left_out() {
        let mut dem = Dem::from_fn(3, 3, 1.0, |_, _| 1.0);
        dem.z[4] = f64::NAN; // the centre node touches all 4 cells
        let m = TerrainMesh::from_dem(&dem, 100, 0.0).unwrap();
        assert_eq!(m.triangles(), 0);
        dem.z[4] = 1.0;
        dem.z[0] = f64::NAN; // a corner touches one cell
        assert_eq!(
            TerrainMesh::from_dem(&dem, 100, 0.0).unwrap().triangles(),
            6
        );
    }

    #[test]
    fn piston_box_bounds_its_particles_as_they_move() {
        let normal = Vec3::new(0.6, 0.8, 0.0);
        let along = Vec3::new(0.8, -0.6, 0.0);
        let mut p = Particles::default();
        for i in 0..10 {
            for k in 0..3 {
                let q = Vec3::new(100.0, 50.0, -20.0)
                    + along * (5.0 * i as f64)
                    + normal * (2.0 * k as f64)
                    + Vec3::z() * (3.0 * (i % 4) as f64);
                p.push(Kind::Piston, q, Vec3::zeros(), 1000.0, 1.0);
            }
        }
        p.push(
            Kind::Fluid,
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::zeros(),
            1.0,
            1.0,
        );
        let b = PistonBox::from_particles(&p, normal).unwrap();
        assert!((b.size[0] - 45.0).abs() < 1e-9 && (b.size[1] - 4.0).abs() < 1e-9);
        assert!((b.size[2] - 9.0).abs() < 1e-9);
        let d = 7.5;
        for (q, k) in p.pos.iter().zip(&p.kind) {
            let moved = q + normal * d;
            let inside = b.contains([moved.x, moved.y, moved.z], d, 1e-9);
            assert_eq!(inside, *k == Kind::Piston);
            assert!(!b.contains([q.x, q.y, q.z], d, 1e-9) || *k != Kind::Piston);
        }
        // The yaw turns the box's x axis onto the line.
        let (s, c) = b.yaw().sin_cos();
        assert!((c - along.x).abs() < 1e-12 && (s - along.y).abs() < 1e-12);
        assert!(PistonBox::from_particles(&Particles::default(), normal).is_none());
    }
}
