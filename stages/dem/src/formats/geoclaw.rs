//! GeoClaw topography files, topotypes 2 and 3 (topotype 1 is an XYZ grid: [`super::parse_xyz`]).
//!
//! A 6-line header, each line a value and a name in either order (GeoClaw writes the value
//! first): `ncols`, `nrows`, `xlower` (or `xllcenter`, or `xllcorner`), `ylower` (`yllcenter`,
//! `yllcorner`), `cellsize` (one value, or two: dx dy) and `nodata_value`. `xlower`/`xllcenter`
//! give the south-west *node*, `xllcorner` the corner half a cell further out (as GeoClaw's
//! `topotools` reads them). Then `nrows × ncols` values from the north row: topotype 2 writes
//! one per line, topotype 3 one row per line; both are read as a stream of values, so the
//! count (not the layout) is checked.

use crate::parse::{read_values, Grid};
use crate::{DemError, MapGrid};

/// Parses a topotype 2 or 3 file held in `text`; `source` names it in errors.
pub fn parse_geoclaw(text: &str, source: &str) -> Result<MapGrid, DemError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l)).peekable();
    let names = [
        "ncols",
        "nrows",
        "xlower",
        "ylower",
        "cellsize",
        "nodata_value",
    ];
    let mut vals: [Option<(usize, Vec<f64>, String)>; 6] = Default::default();
    let mut corner = [false; 2];
    for _ in 0..6 {
        let Some((line, t)) = lines.next() else {
            let line = text.lines().count().max(1);
            return Err(DemError::Malformed {
                file: source.into(),
                line,
                what: "the file ends inside the 6-line header (ncols, nrows, xlower, ylower, \
                       cellsize, nodata_value); is it truncated?"
                    .into(),
            });
        };
        let words: Vec<&str> = t.split_whitespace().collect();
        let (nums, keys): (Vec<&str>, Vec<&str>) =
            words.iter().partition(|w| w.parse::<f64>().is_ok());
        let [key] = keys[..] else {
            return Err(DemError::Malformed {
                file: source.into(),
                line,
                what: format!(
                    "a header line is a value and a name, e.g. `65 ncols`; found `{}`",
                    t.trim()
                ),
            });
        };
        let lower = key.to_ascii_lowercase();
        let slot = match lower.as_str() {
            "ncols" => 0,
            "nrows" => 1,
            "xlower" | "xllcenter" | "xll" => 2,
            "xllcorner" => {
                corner[0] = true;
                2
            }
            "ylower" | "yllcenter" | "yll" => 3,
            "yllcorner" => {
                corner[1] = true;
                3
            }
            "cellsize" => 4,
            "nodata_value" | "nodata" => 5,
            _ => {
                return Err(DemError::UnknownKey {
                    file: source.into(),
                    line,
                    key: key.into(),
                })
            }
        };
        let want = if slot == 4 { 1..=2 } else { 1..=1 };
        if !want.contains(&nums.len()) {
            return Err(DemError::HeaderArity {
                file: source.into(),
                line,
                key: key.into(),
                found: nums.len(),
            });
        }
        if let Some((first, _, _)) = &vals[slot] {
            return Err(DemError::DuplicateKey {
                file: source.into(),
                line,
                first_line: *first,
                key: key.into(),
            });
        }
        let parsed = nums
            .iter()
            .map(|n| n.parse().expect("partitioned"))
            .collect();
        vals[slot] = Some((line, parsed, nums[0].to_string()));
    }
    let end_line = lines.peek().map_or(text.lines().count() + 1, |&(n, _)| n);
    let mut got = |i: usize| {
        vals[i].take().ok_or(DemError::MissingKey {
            file: source.into(),
            line: end_line,
            key: names[i],
        })
    };
    let [ncols, nrows, x, y, cell, nodata] = [got(0)?, got(1)?, got(2)?, got(3)?, got(4)?, got(5)?];
    let count = |(line, v, tok): &(usize, Vec<f64>, String), key: &str| {
        if v[0] >= 1.0 && v[0].fract() == 0.0 && v[0] < 1e12 {
            Ok(v[0] as usize)
        } else {
            Err(DemError::NonPositive {
                file: source.into(),
                line: *line,
                key: key.into(),
                token: tok.clone(),
            })
        }
    };
    let (nc, nr) = (count(&ncols, "ncols")?, count(&nrows, "nrows")?);
    let (dx, dy) = (cell.1[0], *cell.1.last().expect("1 or 2 values"));
    if !(dx > 0.0 && dy > 0.0 && dx.is_finite() && dy.is_finite()) {
        return Err(DemError::NonPositive {
            file: source.into(),
            line: cell.0,
            key: "cellsize".into(),
            token: cell.2,
        });
    }
    if nc.checked_mul(nr).is_none() {
        return Err(DemError::GridTooLarge {
            file: source.into(),
            line: nrows.0,
            ncols: nc,
            nrows: nr,
        });
    }
    let west = x.1[0] + if corner[0] { dx / 2.0 } else { 0.0 };
    let south = y.1[0] + if corner[1] { dy / 2.0 } else { 0.0 };
    let grid = Grid {
        ncols: nc,
        nrows: nr,
        cell: dx,
        origin: (west, south),
        nodata: nodata.1[0],
        nodata_text: nodata.2,
    };
    let z = read_values(lines, &grid, source, end_line)?;
    Ok(MapGrid {
        ncols: nc,
        nrows: nr,
        dx,
        dy,
        west,
        south,
        z,
        crs: None,
        crs_text: None,
        epsg: None,
        units: crate::Units::METRES,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const TT3: &str = "3 ncols\n2 nrows\n-125.0 xlower\n48.0 ylower\n0.5 cellsize\n\
                       -9999 nodata_value\n1 2 3\n4 -9999 6\n";

    fn err(text: &str) -> String {
        parse_geoclaw(text, "bad.tt3").unwrap_err().to_string()
    }

    #[test]
    fn topotype_3_and_2_read_alike() {
        let g = parse_geoclaw(TT3, "a.tt3").unwrap();
        assert_eq!((g.ncols, g.nrows, g.dx, g.dy), (3, 2, 0.5, 0.5));
        assert_eq!((g.west, g.south), (-125.0, 48.0));
        assert_eq!((g.z[0], g.z[2]), (4.0, 6.0));
        assert!(g.z[1].is_nan());
        assert_eq!(g.z[3..], [1.0, 2.0, 3.0]);
        let tt2 = TT3.replace("1 2 3\n4 -9999 6\n", "1\n2\n3\n4\n-9999\n6\n");
        let h = parse_geoclaw(&tt2, "a.tt2").unwrap();
        assert_eq!(
            (h.ncols, h.west, h.z[3..].to_vec()),
            (3, -125.0, vec![1.0, 2.0, 3.0])
        );
        // xllcorner is half a cell out from the node.
        let c = parse_geoclaw(&TT3.replace("xlower", "xllcorner"), "c.tt3").unwrap();
        assert_eq!(c.west, -124.75);
    }

    #[test]
    fn broken_files_name_the_line() {
        let m = err(&TT3.replace("4 -9999 6\n", "4 -9999\n"));
        assert!(
            m.starts_with("bad.tt3:8:") && m.contains("expected 6"),
            "{m}"
        );
        let m = err(&TT3.replace("2 nrows", "3 nrows"));
        assert!(
            m.starts_with("bad.tt3:8:") && m.contains("truncated"),
            "{m}"
        );
        let m = err(&TT3.replace("2 nrows", "1 nrows"));
        assert!(
            m.starts_with("bad.tt3:8:") && m.contains("already complete"),
            "{m}"
        );
        let m = err(&TT3.replace("4 -9999 6", "4 x 6"));
        assert!(m.starts_with("bad.tt3:8:") && m.contains("`x`"), "{m}");
        let m = err(&TT3.replace("1 2 3\n4 -9999 6", "-9999 -9999 -9999\n-9999 -9999 -9999"));
        assert!(
            m.starts_with("bad.tt3:7:") && m.contains("no elevation data"),
            "{m}"
        );
        let m = err("3 ncols\n2 nrows\n");
        assert!(m.starts_with("bad.tt3:2:") && m.contains("header"), "{m}");
    }
}
