//! XYZ point grids (`x y z` per line), also GeoClaw topotype 1.
//!
//! One point per line, separated by spaces, tabs or commas; blank lines and lines starting with
//! `#` are skipped. The points must be the nodes of a regular grid, each node once, in any order
//! (rows north or south first, x or y varying fastest). The spacing is found from the data and
//! every point is checked against it, so a point off the grid, a duplicate or a hole is
//! reported with its line.

use std::collections::BTreeMap;

use crate::{DemError, MapGrid};

/// Distinct coordinates closer than this fraction of the typical spacing are one grid line
/// (files print coordinates rounded, e.g. to 1e-7 degrees).
const MERGE: f64 = 0.05;
/// A point may sit this fraction of the spacing off its node (rounding in the file).
const OFF_GRID: f64 = 0.02;

/// Parses XYZ text; `source` names the file in errors, `nodata` (if any) marks missing values
/// (NaN always does).
///
/// Two passes over the text keep memory near the grid's own size: the first checks every line
/// and collects the distinct x and y values (with the first line of each), the second puts
/// each value on its node.
pub fn parse_xyz(text: &str, source: &str, nodata: Option<f64>) -> Result<MapGrid, DemError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut xs: BTreeMap<u64, usize> = BTreeMap::new();
    let mut ys: BTreeMap<u64, usize> = BTreeMap::new();
    let (mut count, mut last_line, mut first_line) = (0usize, 1usize, 0usize);
    for point in points(text, source, nodata) {
        let (line, v) = point?;
        xs.entry(key(v[0])).or_insert(line);
        ys.entry(key(v[1])).or_insert(line);
        count += 1;
        last_line = line;
        if first_line == 0 {
            first_line = line;
        }
    }
    let last_line = last_line.max(text.lines().count());
    if count < 4 {
        return Err(DemError::Malformed {
            file: source.into(),
            line: last_line,
            what: format!(
                "the file ends after {count} points; an XYZ grid needs at least 2 × 2 nodes"
            ),
        });
    }
    let (x0, dx, nx) = fit_axis(&xs, "x", source)?;
    let (y0, dy, ny) = fit_axis(&ys, "y", source)?;
    drop((xs, ys));

    const EMPTY: u32 = u32::MAX;
    if nx.checked_mul(ny).is_none_or(|n| n >= EMPTY as usize) {
        return Err(DemError::Invalid {
            file: source.into(),
            what: format!("a grid of {nx} × {ny} nodes is too large"),
        });
    }
    // Each node needs its point: a grid far larger than the points (e.g. scattered points, or
    // a line of them, spanning nx × ny ≈ count² nodes) is refused before a node-sized buffer is
    // made; a few holes, as in a truncated file, are still found and pointed at below.
    if nx * ny > count.saturating_mul(4).max(16) {
        return Err(DemError::Malformed {
            file: source.into(),
            line: last_line,
            what: format!(
                "the {count} points span a grid of {nx} × {ny} nodes, so most nodes have no \
                 point; an XYZ DEM needs one point per node (a scattered point cloud must be \
                 gridded first, e.g. with `gdal_grid`)"
            ),
        });
    }
    // The line that filled each node, and its value.
    let mut slot = vec![EMPTY; nx * ny];
    let mut z = vec![f64::NAN; nx * ny];
    for point in points(text, source, nodata) {
        let (line, p) = point?; // checked in the first pass
        let i = ((p[0] - x0) / dx).round() as usize;
        let j = ((p[1] - y0) / dy).round() as usize;
        let s = &mut slot[j * nx + i];
        if *s != EMPTY {
            return Err(DemError::Malformed {
                file: source.into(),
                line,
                what: format!(
                    "point ({}, {}) is the same grid node as the point on line {}; each node \
                     must appear once",
                    p[0], p[1], *s
                ),
            });
        }
        *s = line as u32;
        z[j * nx + i] = p[2];
    }
    if let Some(hole) = slot.iter().position(|&s| s == EMPTY) {
        let missing = slot.iter().filter(|&&s| s == EMPTY).count();
        let (i, j) = (hole % nx, hole / nx);
        // Point at the line of a filled neighbour, so the user can find the hole.
        let near = [(1i64, 0i64), (-1, 0), (0, 1), (0, -1)]
            .iter()
            .filter_map(|&(di, dj)| {
                let (a, b) = (i as i64 + di, j as i64 + dj);
                (a >= 0 && b >= 0 && (a as usize) < nx && (b as usize) < ny)
                    .then(|| slot[b as usize * nx + a as usize])
            })
            .find(|&s| s != EMPTY)
            .map_or(last_line, |s| s as usize);
        return Err(DemError::Malformed {
            file: source.into(),
            line: near,
            what: format!(
                "the points do not fill a regular grid: node ({}, {}) next to this line's point \
                 is missing ({missing} of the {nx} × {ny} nodes are missing; the file may be \
                 truncated); an XYZ DEM needs one point per node",
                x0 + i as f64 * dx,
                y0 + j as f64 * dy
            ),
        });
    }
    drop(slot);
    if z.iter().all(|v| v.is_nan()) {
        return Err(DemError::NoData {
            file: source.into(),
            first_line,
            last_line,
            count: z.len(),
            nodata: nodata.map_or("NaN".into(), |v| v.to_string()),
        });
    }
    Ok(MapGrid {
        ncols: nx,
        nrows: ny,
        dx,
        dy,
        west: x0,
        south: y0,
        z,
        crs: None,
        crs_text: None,
        epsg: None,
        units: crate::Units::METRES,
    })
}

/// A sort key for a finite f64 that orders like the numbers.
fn key(v: f64) -> u64 {
    let b = v.to_bits();
    if b >> 63 == 1 {
        !b
    } else {
        b | 1 << 63
    }
}

fn unkey(k: u64) -> f64 {
    f64::from_bits(if k >> 63 == 1 { k & !(1 << 63) } else { !k })
}

/// The points of the text: `(line, [x, y, z])`, z NaN where NODATA, or the first bad line.
fn points<'a>(
    text: &'a str,
    source: &'a str,
    nodata: Option<f64>,
) -> impl Iterator<Item = Result<(usize, [f64; 3]), DemError>> + 'a {
    text.lines().enumerate().filter_map(move |(i, line)| {
        let line_no = i + 1;
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            return None;
        }
        Some(point(t, line_no, source, nodata))
    })
}

fn point(
    t: &str,
    line_no: usize,
    source: &str,
    nodata: Option<f64>,
) -> Result<(usize, [f64; 3]), DemError> {
    let mut tokens = t
        .split(|c: char| c.is_whitespace() || c == ',')
        .filter(|s| !s.is_empty());
    let mut v = [0.0f64; 3];
    let mut n = 0;
    let mut third = "";
    for tok in tokens.by_ref().take(3) {
        v[n] = tok.parse().map_err(|_| DemError::NonNumeric {
            file: source.into(),
            line: line_no,
            token: tok.into(),
        })?;
        third = tok;
        n += 1;
    }
    let extra = tokens.count();
    if n != 3 || extra > 0 {
        return Err(DemError::Malformed {
            file: source.into(),
            line: line_no,
            what: format!(
                "expected 3 values `x y z`, found {}{}; every line holds one grid node",
                n + extra,
                if n < 3 {
                    " (is the file truncated?)"
                } else {
                    ""
                }
            ),
        });
    }
    if !(v[0].is_finite() && v[1].is_finite()) {
        return Err(DemError::Malformed {
            file: source.into(),
            line: line_no,
            what: "x and y must be finite numbers".into(),
        });
    }
    if v[2].is_nan() || nodata == Some(v[2]) {
        v[2] = f64::NAN;
    } else if !v[2].is_finite() {
        return Err(DemError::NonFinite {
            file: source.into(),
            line: line_no,
            token: third.into(),
        });
    }
    Ok((line_no, v))
}

/// The regular axis `(first, step, count)` from the distinct values of one coordinate (with
/// the first line of each), or an error naming the line of a value that is off it.
fn fit_axis(
    values: &BTreeMap<u64, usize>,
    axis: &str,
    source: &str,
) -> Result<(f64, f64, usize), DemError> {
    let u: Vec<(f64, usize)> = values.iter().map(|(&k, &l)| (unkey(k), l)).collect();
    if u.len() < 2 {
        return Err(DemError::Malformed {
            file: source.into(),
            line: u[0].1,
            what: format!(
                "all points have {axis} = {}; a grid needs 2 or more",
                u[0].0
            ),
        });
    }
    // The widest gap between distinct values is at least one grid step; values much closer
    // than it are the same grid line printed with rounding jitter.
    let typical = u.windows(2).map(|w| w[1].0 - w[0].0).fold(0.0, f64::max);
    let mut centres: Vec<(f64, usize)> = Vec::new(); // (sum, count)
    let mut prev = f64::NEG_INFINITY;
    for &(v, _) in &u {
        if v - prev > MERGE * typical {
            centres.push((0.0, 0));
        }
        let last = centres.last_mut().expect("pushed above");
        last.0 += v;
        last.1 += 1;
        prev = v;
    }
    let n = centres.len();
    let first = centres[0].0 / centres[0].1 as f64;
    let last = centres[n - 1].0 / centres[n - 1].1 as f64;
    let step = (last - first) / (n - 1) as f64;
    for &(v, line) in &u {
        let k = ((v - first) / step).round();
        let off = (v - (first + k * step)).abs();
        if off > OFF_GRID * step {
            return Err(DemError::Malformed {
                file: source.into(),
                line,
                what: format!(
                    "{axis} = {v} is not on the regular grid {axis} = {first} + k·{step} \
                     (off by {:.3} steps); an XYZ DEM must be a regular grid (resample it, \
                     e.g. with `gdal_grid`)",
                    off / step
                ),
            });
        }
    }
    Ok((first, step, n))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 3 × 2 grid, rows north first, x fastest.
    const GRID: &str = "10 21 5\n11 21 6\n12 21 7\n10 20 1\n11 20 2\n12 20 3\n";

    fn err(text: &str) -> String {
        parse_xyz(text, "bad.xyz", None).unwrap_err().to_string()
    }

    #[test]
    fn any_row_order_gives_the_same_grid() {
        let a = parse_xyz(GRID, "a.xyz", None).unwrap();
        assert_eq!((a.ncols, a.nrows, a.dx, a.dy), (3, 2, 1.0, 1.0));
        assert_eq!((a.west, a.south), (10.0, 20.0));
        assert_eq!(a.z, vec![1.0, 2.0, 3.0, 5.0, 6.0, 7.0]);
        // Columns first, south first, commas, a comment and a blank line.
        let b = "# x,y,z\n10,20,1\n10,21,5\n\n11,20,2\n11,21,6\n12,20,3\n12,21,7\n";
        assert_eq!(parse_xyz(b, "b.xyz", None).unwrap(), a);
    }

    #[test]
    fn broken_files_name_the_line() {
        let m = err("10 21 5\n11 21 6\n12 21 7\n10 20 1\n11 20 2\n12 20");
        assert!(
            m.starts_with("bad.xyz:6:") && m.contains("truncated"),
            "{m}"
        );
        // Truncated at a line end: the hole is next to line 5's point.
        let m = err("10 21 5\n11 21 6\n12 21 7\n10 20 1\n11 20 2\n");
        assert!(
            m.starts_with("bad.xyz:5:") && m.contains("1 of the 3 × 2"),
            "{m}"
        );
        let m = err("10 21 5\n11 21 6\n12 21 7\n10 20 1\n11 20 x\n12 20 3\n");
        assert!(m.starts_with("bad.xyz:5:") && m.contains("`x`"), "{m}");
        // Non-regular: x = 11.4 is not on the 1 m grid.
        let m = err("10 21 5\n11.4 21 6\n12 21 7\n10 20 1\n11.4 20 2\n12 20 3\n");
        assert!(
            m.starts_with("bad.xyz:2:") && m.contains("regular grid"),
            "{m}"
        );
        let m = err("10 21 5\n11 21 6\n12 21 7\n10 20 1\n11 21 2\n12 20 3\n");
        assert!(m.starts_with("bad.xyz:5:") && m.contains("line 2"), "{m}");
        let m = err("10 21 nan\n11 21 nan\n10 20 nan\n11 20 nan\n");
        assert!(
            m.starts_with("bad.xyz:1:") && m.contains("no elevation data"),
            "{m}"
        );
    }

    /// Points that span a grid far larger than themselves (here a diagonal line of 60 000
    /// points, 1 MB of text spanning 3.6 × 10⁹ nodes) are refused before the node-sized
    /// buffers are made: before, such a file asked for 43 GB.
    #[test]
    fn points_spanning_a_far_larger_grid_are_refused_before_allocating() {
        let diagonal: String = (0..60_000).map(|i| format!("{i} {i} 1\n")).collect();
        let m = err(&diagonal);
        assert!(
            m.starts_with("bad.xyz:60000:") && m.contains("60000 × 60000 nodes"),
            "{m}"
        );
        // A few holes are still pointed at (2 of 9 nodes).
        let m = err("0 0 1\n1 0 1\n2 0 1\n0 1 1\n1 1 1\n2 1 1\n0 2 1\n");
        assert!(m.contains("2 of the 3 × 3 nodes are missing"), "{m}");
    }

    #[test]
    fn sort_keys_order_like_the_numbers() {
        let v = [-125.5, -1.0, -0.0, 0.0, 1e-300, 3.25, 139.4];
        for w in v.windows(2) {
            assert!(key(w[0]) <= key(w[1]), "{w:?}");
        }
        for x in v {
            assert_eq!(unkey(key(x)).to_bits(), x.to_bits());
        }
        // West longitudes, south first.
        let g = parse_xyz("-2 -1 1\n-1 -1 2\n-2 0 3\n-1 0 4\n", "w.xyz", None).unwrap();
        assert_eq!(
            (g.west, g.south, g.z.clone()),
            (-2.0, -1.0, vec![1.0, 2.0, 3.0, 4.0])
        );
    }

    #[test]
    fn nodata_values_become_nan() {
        let g = parse_xyz(
            &GRID.replace("11 20 2", "11 20 -9999"),
            "n.xyz",
            Some(-9999.0),
        );
        assert!(g.unwrap().z[1].is_nan());
    }
}
