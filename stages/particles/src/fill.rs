//! Solids on the tank's lattice: every lattice node inside the floor or a solid that lies within
//! one kernel support of open space becomes a boundary particle, so fluid beside any face has a
//! full support and (when the spacings are equal) the boundary lattice continues the fluid's,
//! with no hole and no gap on a slope.
//!
//! "Within one support of open space" is an exact Euclidean distance transform of the node
//! grid (Felzenszwalb & Huttenlocher 2012), linear in the number of nodes.

use crate::solids::{Floor, Shape};
use runup_state::Vec3;

/// What the fill made: boundary particle positions and, for each, its owner (0: the floor,
/// k ≥ 1: solid k − 1); and each solid's wetted faces.
#[derive(Debug, Default)]
pub(crate) struct Filled {
    pub pos: Vec<Vec3>,
    pub owner: Vec<usize>,
    /// For solid k − 1 at index k − 1: the faces of its nodes' lattice cells that look onto
    /// open space (the staircase surface the fluid sees).
    pub faces: Vec<Vec<runup_state::Face>>,
}

/// Which region holds `q`: `Some(0)` the floor (below `floor(q.x)`), `Some(k)` solid k − 1
/// (solids first), `None` open space.
pub(crate) fn owner_of(q: &Vec3, floor: &Floor, solids: &[Shape]) -> Option<usize> {
    if let Some(k) = solids.iter().position(|s| s.contains(q)) {
        return Some(k + 1);
    }
    (q.z < floor.at(q.x)).then_some(0)
}

/// Fills the floor and `solids` on the node grid `xs` × `ys` × `zs` (the tank's interior
/// nodes; outside them lie the walls, which are not open space). Nodes deeper than `support`
/// below the surface are left out.
pub(crate) fn fill(
    xs: &[f64],
    ys: &[f64],
    zs: &[f64],
    floor: &Floor,
    solids: &[Shape],
    support: f64,
) -> Filled {
    if floor.is_flat() && solids.is_empty() {
        return Filled::default();
    }
    // The grid only needs to reach one support above the highest solid or bed.
    let top = solids
        .iter()
        .map(|s| s.bounds().1.z)
        .fold(floor.top(), f64::max);
    let nz = zs.partition_point(|&z| z <= top + support).min(zs.len());
    let (nx, ny) = (xs.len(), ys.len());
    let n = nx * ny * nz;
    let at = |i: usize, j: usize, k: usize| i + nx * (j + ny * k);
    let mut owner = vec![None; n];
    let mut d2 = vec![0.0f64; n];
    for (k, &z) in zs.iter().enumerate().take(nz) {
        for (j, &y) in ys.iter().enumerate() {
            for (i, &x) in xs.iter().enumerate() {
                let o = owner_of(&Vec3::new(x, y, z), floor, solids);
                owner[at(i, j, k)] = o;
                d2[at(i, j, k)] = if o.is_some() { f64::INFINITY } else { 0.0 };
            }
        }
    }
    // Squared distance to the nearest open node, one axis at a time.
    let step = |v: &[f64]| if v.len() > 1 { v[1] - v[0] } else { 1.0 };
    let (sx, sy, sz) = (step(xs), step(ys), step(zs));
    let mut line = Vec::new();
    let mut out = Vec::new();
    let mut pass = |len: usize, s: f64, index: &dyn Fn(usize, usize) -> usize, lines: usize| {
        for l in 0..lines {
            line.clear();
            line.extend((0..len).map(|t| d2[index(l, t)]));
            out.resize(len, 0.0);
            edt_1d(&line, s, &mut out);
            for (t, &v) in out.iter().enumerate() {
                d2[index(l, t)] = v;
            }
        }
    };
    pass(nx, sx, &|l, t| at(t, l % ny, l / ny), ny * nz);
    if ny > 1 {
        pass(ny, sy, &|l, t| at(l % nx, t, l / nx), nx * nz);
    }
    pass(nz, sz, &|l, t| at(l % nx, (l / nx) % ny, t), nx * ny);
    let reach = support * support * (1.0 + 1e-9);
    let mut f = Filled {
        faces: vec![Vec::new(); solids.len()],
        ..Filled::default()
    };
    let steps = [sx, sy, sz];
    // Area of a cell face across axis c (per metre of width in 2D).
    let area = |c: usize| match (c, ny > 1) {
        (0, true) => sy * sz,
        (1, _) => sx * sz,
        (2, true) => sx * sy,
        (0, false) => sz,
        _ => sx,
    };
    for (k, &z) in zs.iter().enumerate().take(nz) {
        for (j, &y) in ys.iter().enumerate() {
            for (i, &x) in xs.iter().enumerate() {
                let c = at(i, j, k);
                let Some(o) = owner[c] else { continue };
                if d2[c] > reach {
                    continue;
                }
                let q = Vec3::new(x, y, z);
                f.pos.push(q);
                f.owner.push(o);
                if o == 0 {
                    continue;
                }
                let ijk = [i as i64, j as i64, k as i64];
                let dims = [nx as i64, ny as i64, nz as i64];
                for axis in 0..3 {
                    if axis == 1 && ny == 1 {
                        continue;
                    }
                    for side in [-1i64, 1] {
                        let mut m = ijk;
                        m[axis] += side;
                        // Beyond the grid: the walls (not open) on the sides, open above.
                        let open = if m[axis] < 0 || m[axis] >= dims[axis] {
                            axis == 2 && side > 0
                        } else {
                            owner[at(m[0] as usize, m[1] as usize, m[2] as usize)].is_none()
                        };
                        if open {
                            let mut normal = Vec3::zeros();
                            normal[axis] = side as f64;
                            f.faces[o - 1].push(runup_state::Face {
                                pos: q + normal * (0.5 * steps[axis]),
                                normal,
                                area: area(axis),
                            });
                        }
                    }
                }
            }
        }
    }
    f
}

/// One-dimensional squared distance transform: `out[p] = min_q f[q] + (s·(p − q))²` (lower
/// envelope of parabolas; infinite entries are never a source).
fn edt_1d(f: &[f64], s: f64, out: &mut [f64]) {
    let n = f.len();
    let src: Vec<usize> = (0..n).filter(|&q| f[q].is_finite()).collect();
    if src.is_empty() {
        out.iter_mut().for_each(|o| *o = f64::INFINITY);
        return;
    }
    let s2 = s * s;
    let meet = |a: usize, b: usize| {
        // Where the parabolas from a < b cross, in index units.
        let (fa, fb) = (f[a] / s2, f[b] / s2);
        ((fb + (b * b) as f64) - (fa + (a * a) as f64)) / (2.0 * (b as f64 - a as f64))
    };
    let mut v = Vec::with_capacity(src.len());
    let mut z: Vec<f64> = Vec::with_capacity(src.len() + 1);
    for &q in &src {
        while let Some(&last) = v.last() {
            let cross = meet(last, q);
            if cross <= z[z.len() - 1] {
                v.pop();
                z.pop();
            } else {
                break;
            }
        }
        if v.is_empty() {
            z.push(f64::NEG_INFINITY);
        } else {
            z.push(meet(v[v.len() - 1], q));
        }
        v.push(q);
    }
    z.push(f64::INFINITY);
    let mut k = 0;
    for (p, o) in out.iter_mut().enumerate() {
        while z[k + 1] < p as f64 {
            k += 1;
        }
        let d = (p as f64 - v[k] as f64) * s;
        *o = f[v[k]] + d * d;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edt_matches_brute_force() {
        let f: Vec<f64> = (0..40)
            .map(|i| {
                if (i * 7) % 5 == 0 {
                    (i % 3) as f64 * 0.01
                } else {
                    f64::INFINITY
                }
            })
            .collect();
        let mut out = vec![0.0; f.len()];
        edt_1d(&f, 0.1, &mut out);
        for (p, &o) in out.iter().enumerate() {
            let brute = (0..f.len())
                .map(|q| f[q] + ((p as f64 - q as f64) * 0.1).powi(2))
                .fold(f64::INFINITY, f64::min);
            assert!((o - brute).abs() < 1e-12, "{p}: {o} vs {brute}");
        }
    }

    /// A 1:2 slope filled on a 2D grid: every node under the bed within the support of an
    /// open node is kept, none deeper, and the layer is never thinner than the support.
    #[test]
    fn a_slope_is_filled_one_support_deep() {
        let dp = 0.1;
        let xs: Vec<f64> = (0..40).map(|i| (i as f64 + 0.5) * dp).collect();
        let zs: Vec<f64> = (0..30).map(|i| (i as f64 + 0.5) * dp).collect();
        let floor = Floor::new(&[[0.0, 0.0], [4.0, 2.0]]);
        let support = 0.26;
        let f = fill(&xs, &[0.0], &zs, &floor, &[], support);
        let open: Vec<Vec3> = xs
            .iter()
            .flat_map(|&x| zs.iter().map(move |&z| Vec3::new(x, 0.0, z)))
            .filter(|q| owner_of(q, &floor, &[]).is_none())
            .collect();
        for q in &f.pos {
            let d = open
                .iter()
                .map(|o| (o - q).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(d <= support + 1e-9, "{q:?} is {d} deep");
        }
        let all = xs
            .iter()
            .flat_map(|&x| zs.iter().map(move |&z| Vec3::new(x, 0.0, z)))
            .filter(|q| owner_of(q, &floor, &[]).is_some())
            .filter(|q| open.iter().any(|o| (o - q).norm() <= support + 1e-9))
            .count();
        assert_eq!(f.pos.len(), all);
        assert!(f.owner.iter().all(|&o| o == 0));
    }
}
