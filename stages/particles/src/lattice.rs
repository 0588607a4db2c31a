//! Placement helpers: a clearance test that keeps fluid at least r0 from every boundary particle.

use runup_state::Vec3;

/// Bucket grid over boundary particle positions answering "is any of them closer than r?".
#[derive(Debug, Clone)]
pub struct Clearance {
    radius: f64,
    min: Vec3,
    dims: [usize; 3],
    start: Vec<u32>,
    points: Vec<Vec3>,
}

impl Clearance {
    /// Indexes `points` for queries of radius `radius` (cells of that size, counting sort).
    pub fn new(points: &[Vec3], radius: f64) -> Self {
        let mut min = Vec3::repeat(f64::INFINITY);
        let mut max = Vec3::repeat(f64::NEG_INFINITY);
        for p in points {
            min = min.inf(p);
            max = max.sup(p);
        }
        if points.is_empty() {
            min = Vec3::zeros();
            max = Vec3::zeros();
        }
        let dims = [0, 1, 2].map(|c| (((max[c] - min[c]) / radius).floor() as usize) + 1);
        let ncell = dims[0] * dims[1] * dims[2];
        let cell_of = |p: &Vec3| {
            let i = [0, 1, 2].map(|c| (((p[c] - min[c]) / radius) as usize).min(dims[c] - 1));
            i[0] + dims[0] * (i[1] + dims[1] * i[2])
        };
        let mut start = vec![0u32; ncell + 1];
        for p in points {
            start[cell_of(p) + 1] += 1;
        }
        for c in 0..ncell {
            start[c + 1] += start[c];
        }
        let mut fill = start.clone();
        let mut sorted = vec![Vec3::zeros(); points.len()];
        for p in points {
            let c = cell_of(p);
            sorted[fill[c] as usize] = *p;
            fill[c] += 1;
        }
        Self {
            radius,
            min,
            dims,
            start,
            points: sorted,
        }
    }

    /// True if no indexed point lies closer than the radius to `p` (a point exactly at the
    /// radius, to rounding, counts as clear).
    pub fn is_clear(&self, p: &Vec3) -> bool {
        let r2 = (self.radius * (1.0 - 1e-9)).powi(2);
        let mut lo = [0usize; 3];
        let mut hi = [0usize; 3];
        for c in 0..3 {
            let f = ((p[c] - self.min[c]) / self.radius).floor();
            if f < -1.0 || f > self.dims[c] as f64 {
                return true;
            }
            let i = f as i64;
            lo[c] = (i - 1).max(0) as usize;
            hi[c] = ((i + 1).max(0) as usize).min(self.dims[c] - 1);
        }
        for k in lo[2]..=hi[2] {
            for j in lo[1]..=hi[1] {
                let row = self.dims[0] * (j + self.dims[1] * k);
                let a = self.start[row + lo[0]] as usize;
                let b = self.start[row + hi[0] + 1] as usize;
                if self.points[a..b]
                    .iter()
                    .any(|q| (q - p).norm_squared() < r2)
                {
                    return false;
                }
            }
        }
        true
    }
}

/// Cell-centred lattice coordinates min + (i + ½)·dp that fit in [min, max].
pub(crate) fn centred(min: f64, max: f64, dp: f64) -> impl Iterator<Item = f64> {
    let n = ((max - min) / dp + 1e-9).floor().max(0.0) as usize;
    (0..n).map(move |i| min + (i as f64 + 0.5) * dp)
}

/// Node coordinates from `min` to `max` inclusive at a spacing no larger than `ds`; the last
/// node is `max` exactly (not `min + n·step`, which can land an ulp beyond it).
pub(crate) fn nodes(min: f64, max: f64, ds: f64) -> impl Iterator<Item = f64> {
    let n = ((max - min) / ds - 1e-9).ceil().max(1.0) as usize;
    let step = (max - min) / n as f64;
    (0..=n).map(move |i| if i == n { max } else { min + i as f64 * step })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clearance_matches_brute_force() {
        let pts: Vec<Vec3> = (0..200)
            .map(|i| {
                let t = i as f64 * 0.37;
                Vec3::new(t.sin() * 3.0, (1.3 * t).cos() * 2.0, (0.7 * t).sin())
            })
            .collect();
        let c = Clearance::new(&pts, 0.4);
        for i in 0..500 {
            let t = i as f64 * 0.113;
            let p = Vec3::new((2.1 * t).cos() * 3.5, t.sin() * 2.5, (0.3 * t).cos() * 1.5);
            let brute = pts.iter().all(|q| (q - p).norm() >= 0.4 * (1.0 - 1e-9));
            assert_eq!(c.is_clear(&p), brute, "at {p:?}");
        }
    }

    #[test]
    fn lattice_helpers() {
        let v: Vec<f64> = centred(0.0, 1.0, 0.25).collect();
        assert_eq!(v, vec![0.125, 0.375, 0.625, 0.875]);
        let n: Vec<f64> = nodes(0.0, 1.0, 0.3).collect();
        assert_eq!(n.len(), 5);
        assert_eq!(*n.last().unwrap(), 1.0);
        // The case of issue #27: 0 + 6·(0.3/6) is 0.30000000000000004 > 0.3.
        let n: Vec<f64> = nodes(0.0, 0.3, 0.05).collect();
        assert_eq!((n.len(), *n.last().unwrap()), (7, 0.3));
    }
}
