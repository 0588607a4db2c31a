//! Writing ESRI ASCII grids.

use std::fmt::Write as _;
use std::io::{self, Write};

use crate::{Dem, MapRaster};

/// The NODATA value written for NaN nodes and cells (ESRI ASCII grids and GeoTIFFs).
pub const NODATA: f64 = -9999.0;

/// Writes `dem` as an ESRI ASCII grid, in map coordinates.
///
/// The header gives `xllcorner`/`yllcorner` (the map position of the grid's lower-left corner:
/// the grid's `origin` for grids in the usual local frame, with `x0 = y0 = cell/2`), `cellsize`
/// and `NODATA_value -9999`; header numbers are written exactly. Rows follow north row first, as
/// the format requires. Elevations are rounded to 0.001 m (trailing zeros dropped), so they read back
/// to within 0.0005 m; NaN is written as -9999 (and so is an elevation of exactly -9999 m, which
/// therefore reads back as NODATA). Wrap `out` in a `BufWriter` when it is a file.
pub fn write_esri_ascii(dem: &Dem, out: &mut impl Write) -> io::Result<()> {
    let g = &dem.grid;
    let (cx, cy) = g.corner();
    let corner = (g.origin.0 + cx, g.origin.1 + cy);
    write_grid(g.ncols, g.nrows, g.cell, corner, &dem.z, out)
}

/// Writes `raster` as an ESRI ASCII grid in its map coordinates, as [`write_esri_ascii`] does
/// (`xllcorner`/`yllcorner` its corner, `cellsize` its cell, values to 0.001, NaN as -9999).
pub fn write_ascii_raster(raster: &MapRaster, out: &mut impl Write) -> io::Result<()> {
    let r = raster;
    write_grid(r.ncols, r.nrows, r.cell, r.corner, &r.values, out)
}

fn write_grid(
    ncols: usize,
    nrows: usize,
    cell: f64,
    (xll, yll): (f64, f64),
    z: &[f64],
    out: &mut impl Write,
) -> io::Result<()> {
    writeln!(out, "ncols {ncols}")?;
    writeln!(out, "nrows {nrows}")?;
    writeln!(out, "xllcorner {xll}")?;
    writeln!(out, "yllcorner {yll}")?;
    writeln!(out, "cellsize {cell}")?;
    writeln!(out, "NODATA_value {NODATA}")?;
    if ncols == 0 {
        return Ok(());
    }
    let mut line = String::new();
    for row in z.chunks(ncols).rev() {
        line.clear();
        for (i, &z) in row.iter().enumerate() {
            if i > 0 {
                line.push(' ');
            }
            push_value(&mut line, if z.is_nan() { NODATA } else { z });
        }
        line.push('\n');
        out.write_all(line.as_bytes())?;
    }
    Ok(())
}

/// Appends `v` rounded to 3 decimals, without trailing zeros or a negative zero.
fn push_value(line: &mut String, v: f64) {
    let start = line.len();
    // Writing into a String cannot fail.
    let _ = write!(line, "{v:.3}");
    if line[start..].contains('.') {
        let trimmed = line.trim_end_matches('0').trim_end_matches('.').len();
        line.truncate(trimmed);
    }
    if &line[start..] == "-0" {
        line.truncate(start);
        line.push('0');
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parse_esri_ascii;

    fn written(dem: &Dem) -> String {
        let mut out = Vec::new();
        write_esri_ascii(dem, &mut out).unwrap();
        String::from_utf8(out).unwrap()
    }

    #[test]
    fn values_are_short_and_north_row_first() {
        let mut dem = Dem::from_fn(3, 2, 10.0, |x, y| if y > 10.0 { x } else { -0.0001 });
        dem.z[1] = f64::NAN;
        dem.grid.origin = (1000.5, 2000.25);
        let text = written(&dem);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(
            lines,
            [
                "ncols 3",
                "nrows 2",
                "xllcorner 1000.5",
                "yllcorner 2000.25",
                "cellsize 10",
                "NODATA_value -9999",
                "5 15 25",
                "0 -9999 0",
            ]
        );
    }

    #[test]
    fn write_then_parse_round_trips() {
        let mut dem = Dem::from_fn(7, 5, 2.5, |x, y| (x * 0.37).sin() * 40.0 + y * 1.234_567);
        dem.z[3] = f64::NAN;
        dem.grid.origin = (382_249.791_744_63, 6_354_265.432_285_8);
        let back = parse_esri_ascii(&written(&dem), "roundtrip.asc").unwrap();
        assert_eq!(back.grid, dem.grid);
        for (a, b) in dem.z.iter().zip(&back.z) {
            assert!(
                a.is_nan() && b.is_nan() || (a - b).abs() <= 0.0005 + 1e-12,
                "{a} {b}"
            );
        }
    }
}
