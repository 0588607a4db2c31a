//! Reading ESRI ASCII grids (`.asc`).
//!
//! The header is a run of `key value` lines (keys case-insensitive, any order):
//! `ncols`, `nrows`, `xllcorner` | `xllcenter`, `yllcorner` | `yllcenter`, `cellsize` (or `dx`
//! and `dy`, which must be equal) and optionally `NODATA_value` (default -9999, as ESRI
//! specifies; `nan` is accepted). It ends at the first line that starts with a number. Then come
//! `nrows × ncols` values, north row first, separated by any whitespace: rows may wrap across
//! lines, so values are counted, not lines.

use std::path::Path;

use crate::{Dem, DemError};
use runup_state::Raster;

/// NODATA_value when the header gives none (the ESRI default).
const DEFAULT_NODATA: f64 = -9999.0;

/// Parses an ESRI ASCII grid held in `text`; `source` names the file in error messages.
///
/// The result is in the local frame: its origin is the grid's lower-left corner (kept in
/// the grid's `origin`, map coordinates) and node (0, 0), the south-west node, is at
/// `(cell/2, cell/2)`. `xllcenter`/`yllcenter` give the south-west node itself, `xllcorner`/
/// `yllcorner` the corner half a cell further south-west. NODATA values become `f64::NAN`.
pub fn parse_esri_ascii(text: &str, source: &str) -> Result<Dem, DemError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l)).peekable();
    let header = Header::parse(&mut lines, source)?;
    let end_line = lines
        .peek()
        .map_or_else(|| text.lines().count().max(1), |&(n, _)| n);
    let grid = header.finish(source, end_line)?;
    let z = read_values(lines, &grid, source, end_line)?;
    Ok(Dem {
        grid: Raster::from_corner(grid.ncols, grid.nrows, grid.cell, grid.origin),
        z,
        projection: None,
        crs: crate::MapCrs::default(),
    })
}

/// Reads and parses the ESRI ASCII grid at `path` (see [`parse_esri_ascii`]).
///
/// Bytes that are not UTF-8 are replaced (and then reported as non-numeric tokens with their
/// line), so a damaged file still gets a precise message.
pub fn read_esri_ascii(path: &Path) -> Result<Dem, DemError> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|err| DemError::Io {
        file: file.clone(),
        err,
    })?;
    parse_esri_ascii(&String::from_utf8_lossy(&bytes), &file)
}

/// A header key, after folding the spellings that mean the same slot.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Key {
    Ncols,
    Nrows,
    /// West edge; `true` for `xllcenter`.
    X(bool),
    /// South edge; `true` for `yllcenter`.
    Y(bool),
    Cellsize,
    Dx,
    Dy,
    Nodata,
}

impl Key {
    fn from_word(word: &str) -> Option<Key> {
        Some(match word.to_ascii_lowercase().as_str() {
            "ncols" => Key::Ncols,
            "nrows" => Key::Nrows,
            "xllcorner" => Key::X(false),
            "xllcenter" => Key::X(true),
            "yllcorner" => Key::Y(false),
            "yllcenter" => Key::Y(true),
            "cellsize" => Key::Cellsize,
            "dx" => Key::Dx,
            "dy" => Key::Dy,
            "nodata_value" => Key::Nodata,
            _ => return None,
        })
    }

    /// Index of the slot this key fills; spellings of one quantity share a slot.
    fn slot(self) -> usize {
        match self {
            Key::Ncols => 0,
            Key::Nrows => 1,
            Key::X(_) => 2,
            Key::Y(_) => 3,
            Key::Cellsize => 4,
            Key::Dx => 5,
            Key::Dy => 6,
            Key::Nodata => 7,
        }
    }
}

/// One header line: where it was and what it said.
#[derive(Clone)]
struct Entry {
    line: usize,
    key: Key,
    word: String,
    token: String,
}

/// The header lines, one optional entry per slot.
struct Header {
    slots: [Option<Entry>; 8],
}

/// What the header means once validated.
pub(crate) struct Grid {
    pub(crate) ncols: usize,
    pub(crate) nrows: usize,
    pub(crate) cell: f64,
    pub(crate) origin: (f64, f64),
    pub(crate) nodata: f64,
    pub(crate) nodata_text: String,
}

impl Header {
    /// Consumes the header lines (and blank lines among them) from `lines`.
    fn parse<'a>(
        lines: &mut std::iter::Peekable<impl Iterator<Item = (usize, &'a str)>>,
        file: &str,
    ) -> Result<Header, DemError> {
        let mut header = Header {
            slots: Default::default(),
        };
        while let Some(&(line, text)) = lines.peek() {
            let mut tokens = text.split_whitespace();
            let Some(word) = tokens.next() else {
                lines.next();
                continue;
            };
            let starts_alphabetic = word.starts_with(|c: char| c.is_alphabetic());
            if !starts_alphabetic || word.parse::<f64>().is_ok() {
                break; // the values begin
            }
            lines.next();
            let key = Key::from_word(word).ok_or_else(|| DemError::UnknownKey {
                file: file.into(),
                line,
                key: word.into(),
            })?;
            let rest: Vec<&str> = tokens.collect();
            let [token] = rest[..] else {
                return Err(DemError::HeaderArity {
                    file: file.into(),
                    line,
                    key: word.into(),
                    found: rest.len(),
                });
            };
            let slot = &mut header.slots[key.slot()];
            if let Some(first) = slot {
                return Err(DemError::DuplicateKey {
                    file: file.into(),
                    line,
                    first_line: first.line,
                    key: word.into(),
                });
            }
            *slot = Some(Entry {
                line,
                key,
                word: word.into(),
                token: token.into(),
            });
        }
        Ok(header)
    }

    /// Checks the values and completeness of the header; `end_line` is the first line after it.
    fn finish(self, file: &str, end_line: usize) -> Result<Grid, DemError> {
        let [ncols, nrows, x, y, cellsize, dx, dy, nodata] = self.slots;
        let missing = |key| DemError::MissingKey {
            file: file.into(),
            line: end_line,
            key,
        };
        let ncols = ncols.ok_or_else(|| missing("ncols"))?;
        let nrows = nrows.ok_or_else(|| missing("nrows"))?;
        let x = x.ok_or_else(|| missing("xllcorner"))?;
        let y = y.ok_or_else(|| missing("yllcorner"))?;

        let n = count(&ncols, file)?;
        let m = count(&nrows, file)?;
        if n.checked_mul(m).is_none() {
            return Err(DemError::GridTooLarge {
                file: file.into(),
                line: ncols.line.max(nrows.line),
                ncols: n,
                nrows: m,
            });
        }
        let cell = cell_size(cellsize, dx, dy, file, end_line)?;
        let corner = |e: &Entry| -> Result<f64, DemError> {
            let v = finite(e, file)?;
            let centred = matches!(e.key, Key::X(true) | Key::Y(true));
            Ok(if centred { v - cell / 2.0 } else { v })
        };
        let origin = (corner(&x)?, corner(&y)?);
        let (nodata, nodata_text) = match nodata {
            Some(e) => (number(&e, file)?, e.token),
            None => (DEFAULT_NODATA, "-9999 (the default)".into()),
        };
        Ok(Grid {
            ncols: n,
            nrows: m,
            cell,
            origin,
            nodata,
            nodata_text,
        })
    }
}

/// The cell size from `cellsize`, or from `dx` and `dy` when they agree.
fn cell_size(
    cellsize: Option<Entry>,
    dx: Option<Entry>,
    dy: Option<Entry>,
    file: &str,
    end_line: usize,
) -> Result<f64, DemError> {
    match (cellsize, dx, dy) {
        (Some(c), None, None) => positive(&c, file),
        (Some(c), Some(d), _) | (Some(c), None, Some(d)) => Err(DemError::DuplicateKey {
            file: file.into(),
            line: c.line.max(d.line),
            first_line: c.line.min(d.line),
            key: if c.line > d.line { c.word } else { d.word },
        }),
        (None, Some(dx), Some(dy)) => {
            let (a, b) = (positive(&dx, file)?, positive(&dy, file)?);
            if (a - b).abs() > 1e-9 * a.max(b) {
                return Err(DemError::NonSquareCells {
                    file: file.into(),
                    line: dx.line.max(dy.line),
                    dx: a,
                    dy: b,
                });
            }
            Ok(a)
        }
        (None, Some(_), None) => Err(DemError::MissingKey {
            file: file.into(),
            line: end_line,
            key: "dy",
        }),
        (None, None, Some(_)) => Err(DemError::MissingKey {
            file: file.into(),
            line: end_line,
            key: "dx",
        }),
        (None, None, None) => Err(DemError::MissingKey {
            file: file.into(),
            line: end_line,
            key: "cellsize",
        }),
    }
}

/// A positive whole number (`ncols`, `nrows`).
fn count(e: &Entry, file: &str) -> Result<usize, DemError> {
    if let Ok(n) = e.token.parse::<usize>() {
        if n > 0 {
            return Ok(n);
        }
    }
    let non_positive = e.token.parse::<i128>().is_ok_and(|n| n <= 0)
        || e.token.parse::<f64>().is_ok_and(|v| v <= 0.0);
    Err(if non_positive {
        DemError::NonPositive {
            file: file.into(),
            line: e.line,
            key: e.word.clone(),
            token: e.token.clone(),
        }
    } else {
        bad_value(e, file, "a positive whole number")
    })
}

/// Any number, NaN and infinities included (`NODATA_value`).
fn number(e: &Entry, file: &str) -> Result<f64, DemError> {
    e.token.parse().map_err(|_| bad_value(e, file, "a number"))
}

/// A finite number (`xllcorner` and the like).
fn finite(e: &Entry, file: &str) -> Result<f64, DemError> {
    Some(number(e, file)?)
        .filter(|v| v.is_finite())
        .ok_or_else(|| bad_value(e, file, "a finite number"))
}

/// A finite positive number (`cellsize`, `dx`, `dy`).
fn positive(e: &Entry, file: &str) -> Result<f64, DemError> {
    let v = finite(e, file)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(DemError::NonPositive {
            file: file.into(),
            line: e.line,
            key: e.word.clone(),
            token: e.token.clone(),
        })
    }
}

fn bad_value(e: &Entry, file: &str, expected: &'static str) -> DemError {
    DemError::BadHeaderValue {
        file: file.into(),
        line: e.line,
        key: e.word.clone(),
        token: e.token.clone(),
        expected,
    }
}

/// Reads the `ncols × nrows` values that follow the header (north row first, any line
/// wrapping) and reorders them from the south row.
pub(crate) fn read_values<'a>(
    lines: impl Iterator<Item = (usize, &'a str)>,
    grid: &Grid,
    file: &str,
    end_line: usize,
) -> Result<Vec<f64>, DemError> {
    let expected = grid.ncols * grid.nrows; // checked in `Header::finish`
    let nodata_is_nan = grid.nodata.is_nan();
    // Grow as values arrive rather than trusting a huge header up front.
    let mut file_order = Vec::with_capacity(expected.min(1 << 20));
    let mut nodata_count = 0;
    // (line, number of values) of every non-blank line, to point at a short row.
    let mut line_counts: Vec<(usize, usize)> = Vec::new();
    let mut last_line = end_line;
    for (line, text) in lines {
        last_line = line;
        let before = file_order.len();
        for token in text.split_whitespace() {
            if file_order.len() == expected {
                return Err(DemError::TooManyValues {
                    file: file.into(),
                    line,
                    token: token.into(),
                    expected,
                });
            }
            let v: f64 = token.parse().map_err(|_| DemError::NonNumeric {
                file: file.into(),
                line,
                token: token.into(),
            })?;
            if v == grid.nodata || (nodata_is_nan && v.is_nan()) {
                nodata_count += 1;
                file_order.push(f64::NAN);
            } else if v.is_finite() {
                file_order.push(v);
            } else {
                return Err(DemError::NonFinite {
                    file: file.into(),
                    line,
                    token: token.into(),
                });
            }
        }
        if file_order.len() > before {
            line_counts.push((line, file_order.len() - before));
        }
    }

    let found = file_order.len();
    if found < expected {
        let short_row = (line_counts.len() == grid.nrows)
            .then(|| {
                line_counts
                    .iter()
                    .enumerate()
                    .find(|(_, &(_, n))| n != grid.ncols)
            })
            .flatten()
            .filter(|(_, &(_, n))| n < grid.ncols);
        return Err(match short_row {
            Some((row, &(line, in_row))) => DemError::ShortRow {
                file: file.into(),
                line,
                row: row + 1,
                in_row,
                ncols: grid.ncols,
                found,
                expected,
            },
            None => DemError::Truncated {
                file: file.into(),
                line: last_line,
                found,
                expected,
            },
        });
    }
    if nodata_count == expected {
        return Err(DemError::NoData {
            file: file.into(),
            first_line: line_counts.first().map_or(end_line, |&(l, _)| l),
            last_line: line_counts.last().map_or(end_line, |&(l, _)| l),
            count: expected,
            nodata: grid.nodata_text.clone(),
        });
    }

    // The file is north row first; `Dem::z` is south row first: swap rows in place (no second
    // grid-sized buffer).
    let n = grid.ncols;
    for r in 0..grid.nrows / 2 {
        let (head, tail) = file_order.split_at_mut((grid.nrows - 1 - r) * n);
        head[r * n..(r + 1) * n].swap_with_slice(&mut tail[..n]);
    }
    Ok(file_order)
}

#[cfg(test)]
mod tests;
