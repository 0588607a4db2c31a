//! A tank's floor profile sampled along itself: boundary layers parallel to the bed, half a
//! spacing and then whole spacings below it, so the fluid slides over a smooth plane, not the
//! lattice's staircase (whose steps, a spacing high at any resolution, act on the one-particle
//! sheet at the tip of a runup like a rough bed and stop it short).

use crate::solids::Floor;
use std::collections::HashMap;

/// The profile between the tank's walls x = 0 and x = `lx`, as a polyline `[x, z]`.
pub(crate) fn polyline(floor: &Floor, lx: f64) -> Vec<[f64; 2]> {
    let mut v = vec![[0.0, floor.at(0.0)]];
    v.extend(
        floor
            .points()
            .iter()
            .filter(|p| p[0] > 0.0 && p[0] < lx)
            .copied(),
    );
    v.push([lx, floor.at(lx)]);
    v
}

/// Distance from `(x, z)` to the polyline `line`.
pub(crate) fn distance(line: &[[f64; 2]], x: f64, z: f64) -> f64 {
    line.windows(2)
        .map(|s| segment_distance(s[0], s[1], x, z))
        .fold(f64::INFINITY, f64::min)
}

fn segment_distance(a: [f64; 2], b: [f64; 2], x: f64, z: f64) -> f64 {
    let (tx, tz) = (b[0] - a[0], b[1] - a[1]);
    let len2 = tx * tx + tz * tz;
    let u = (((x - a[0]) * tx + (z - a[1]) * tz) / len2).clamp(0.0, 1.0);
    (x - a[0] - u * tx).hypot(z - a[1] - u * tz)
}

/// Boundary positions `[x, z]` under `line`: `layers` layers at depths (l + ½)·`bs` below it,
/// under points spaced evenly (≈ `bs`) along the whole line, so collinear pieces sample as one;
/// a fan of points around each vertex where the bed bends upward, and, where it bends down,
/// points nearer another segment than their depth or closer than 0.6·`bs` to one kept earlier
/// dropped.
pub(crate) fn fitted(line: &[[f64; 2]], bs: f64, layers: usize) -> Vec<[f64; 2]> {
    // Unit tangents and cumulative arc length of the segments.
    let mut tangent = Vec::with_capacity(line.len() - 1);
    let mut start = vec![0.0];
    for w in line.windows(2) {
        let (tx, tz) = (w[1][0] - w[0][0], w[1][1] - w[0][1]);
        let len = tx.hypot(tz);
        tangent.push((tx / len, tz / len));
        start.push(start.last().unwrap() + len);
    }
    let total = *start.last().unwrap();
    let m = (total / bs).round().max(1.0) as usize;
    let step = total / m as f64;
    let mut kept = Dedup::new(0.6 * bs);
    for l in 0..layers {
        let d = (l as f64 + 0.5) * bs;
        for k in 0..m {
            let u = (k as f64 + 0.5) * step;
            let s = (start.partition_point(|&c| c <= u) - 1).min(tangent.len() - 1);
            let (tx, tz) = tangent[s];
            // Into the bed: the tangent turned clockwise.
            let (nx, nz) = (tz, -tx);
            let along = u - start[s];
            let a = line[s];
            let q = [a[0] + tx * along + nx * d, a[1] + tz * along + nz * d];
            // Where the bed bends down, the layers of its two sides cross: a point nearer
            // another segment than its depth is that segment's.
            let nearer = line.windows(2).enumerate().any(|(o, w)| {
                o != s && segment_distance(w[0], w[1], q[0], q[1]) < d * (1.0 - 1e-9)
            });
            if !nearer {
                kept.push(q);
            }
        }
        // Where the bed bends up, a fan around the vertex joins the two sides' layers.
        for (s, t) in tangent.windows(2).enumerate() {
            let ((tx, tz), (ux, uz)) = (t[0], t[1]);
            let turn = (tx * uz - tz * ux).atan2(tx * ux + tz * uz);
            let n = (turn * d / bs).round() as usize;
            if turn <= 0.0 || n == 0 {
                continue;
            }
            let v = line[s + 1];
            let a0 = (-tx).atan2(tz);
            for j in 1..=n {
                let ang = a0 + turn * j as f64 / (n + 1) as f64;
                kept.push([v[0] + d * ang.cos(), v[1] + d * ang.sin()]);
            }
        }
    }
    kept.points
}

/// Points kept in order, each farther than `r` from all kept before it.
struct Dedup {
    r: f64,
    cells: HashMap<(i64, i64), Vec<usize>>,
    points: Vec<[f64; 2]>,
}

impl Dedup {
    fn new(r: f64) -> Self {
        Self {
            r,
            cells: HashMap::new(),
            points: Vec::new(),
        }
    }

    fn push(&mut self, q: [f64; 2]) {
        let c = (
            (q[0] / self.r).floor() as i64,
            (q[1] / self.r).floor() as i64,
        );
        for i in -1..=1 {
            for j in -1..=1 {
                if let Some(v) = self.cells.get(&(c.0 + i, c.1 + j)) {
                    if v.iter().any(|&k| {
                        let p = self.points[k];
                        (p[0] - q[0]).hypot(p[1] - q[1]) < self.r
                    }) {
                        return;
                    }
                }
            }
        }
        self.cells.entry(c).or_default().push(self.points.len());
        self.points.push(q);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Flat, a 1:3 beach, flat again: every layer lies at its depth below the bed, no two
    /// points closer than 0.6 spacings, and along the slope the points are one spacing apart.
    #[test]
    fn layers_follow_the_profile() {
        let floor = Floor::new(&[[1.0, 0.0], [1.9, 0.3]]);
        let line = polyline(&floor, 2.5);
        let bs = 0.01;
        let pts = fitted(&line, bs, 3);
        for p in &pts {
            let d = distance(&line, p[0], p[1]) / bs;
            assert!(p[1] < floor.at(p[0]), "{p:?} above the bed");
            assert!(
                (0.5 - 1e-6..=2.5 + 1e-6).contains(&d),
                "{p:?} at depth {d} spacings"
            );
        }
        for (i, p) in pts.iter().enumerate() {
            for q in &pts[i + 1..] {
                assert!((p[0] - q[0]).hypot(p[1] - q[1]) >= 0.6 * bs - 1e-12);
            }
        }
        // The first layer along 0.8 m of x on the 1:3 slope: 0.8·√10/3 / 0.01 = 84 points.
        let first = pts
            .iter()
            .filter(|p| p[0] > 1.05 && p[0] < 1.85)
            .filter(|p| (distance(&line, p[0], p[1]) - 0.5 * bs).abs() < 1e-9)
            .count();
        let expect = (0.8 * 10f64.sqrt() / 3.0 / bs) as usize;
        assert!(first.abs_diff(expect) <= 2, "{first} vs {expect}");
        // On the level start the first layer is evenly spaced, one spacing apart (to 1%).
        let mut xs: Vec<f64> = pts
            .iter()
            .filter(|p| p[0] < 0.9 && (p[1] + 0.5 * bs).abs() < 1e-9)
            .map(|p| p[0])
            .collect();
        xs.sort_by(f64::total_cmp);
        assert_eq!(xs.len(), 90);
        assert!(xs
            .windows(2)
            .all(|w| ((w[1] - w[0]) / bs - 1.0).abs() < 0.01));
    }
}
