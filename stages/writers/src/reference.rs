//! Reference values a scene names (`[diagnostics] reference`): time/value rows of the
//! diagnostics' quantities, drawn over `energy.png` and `wave_speed.png` and compared in
//! `report.md` and `summary.json`.
//!
//! The file is CSV: a header `time,<column>,…` naming columns of `diagnostics.csv`
//! ([`COLUMNS`]), then one row per time; an empty cell is no value at that time. `#` starts a
//! comment, blank lines are skipped.
//!
//! ```text
//! # Debroux et al. (2001), Fig. 4 and 5 (values stated in the text)
//! time,kinetic_energy,potential_energy,wave_speed
//! 5,3.2e13,,15
//! 10,,4e13,
//! ```

use std::fmt::Write as _;
use std::path::Path;

/// The `diagnostics.csv` columns a reference may give.
pub const COLUMNS: [&str; 4] = [
    "kinetic_energy",
    "potential_energy",
    "total_energy",
    "wave_speed",
];

/// The largest reference file read (a table of values, not a data set).
const MAX_BYTES: u64 = 16 << 20;

/// Prefix of a reference built into the binary (as `builtin:` DEMs).
pub const BUILTIN_PREFIX: &str = "builtin:";

/// The references built into the binary: (name, text).
const BUILTIN: [(&str, &str); 1] = [(
    "records/debroux2001_fig4_5.csv",
    include_str!("../../../configs/records/debroux2001_fig4_5.csv"),
)];

/// One reference value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// Time \[s\].
    pub time: f64,
    /// Value, in the column's unit (J, m/s).
    pub value: f64,
}

/// A scene's reference file, read and checked.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    /// Where it came from (a path, or `builtin:NAME`).
    pub source: String,
    /// Per column of [`COLUMNS`] given: its points, in file order.
    pub columns: Vec<(String, Vec<Point>)>,
}

/// One comparison of a run with a reference point.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// Column name.
    pub column: String,
    /// The reference point.
    pub point: Point,
    /// The run's value at that time (linear between diagnostics rows); None: not reached.
    pub simulated: Option<f64>,
}

impl Comparison {
    /// (simulated − reference) / |reference|, where both are known and the reference ≠ 0.
    pub fn relative(&self) -> Option<f64> {
        let s = self.simulated?;
        (self.point.value != 0.0).then(|| (s - self.point.value) / self.point.value.abs())
    }
}

impl Reference {
    /// Reads `path` (or a `builtin:` name); errors name the file, line and column and say how
    /// to fix them.
    pub fn read(path: &Path) -> Result<Self, String> {
        let source = path.display().to_string();
        let text = match source.strip_prefix(BUILTIN_PREFIX) {
            Some(name) => BUILTIN
                .iter()
                .find(|(n, _)| *n == name)
                .map(|(_, t)| t.to_string())
                .ok_or_else(|| {
                    let names: Vec<&str> = BUILTIN.iter().map(|(n, _)| *n).collect();
                    format!(
                        "diagnostics.reference = {source:?}: no such built-in reference \
                         (built in: {})",
                        names.join(", ")
                    )
                })?,
            None => {
                let cannot = |e: String| {
                    format!(
                        "diagnostics.reference: cannot read {source}: {e} (give a CSV file, \
                         relative to the scene file)"
                    )
                };
                let meta = std::fs::metadata(path).map_err(|e| cannot(e.to_string()))?;
                if !meta.is_file() || meta.len() > MAX_BYTES {
                    return Err(cannot(format!(
                        "not a regular file of at most {} MiB",
                        MAX_BYTES >> 20
                    )));
                }
                std::fs::read_to_string(path).map_err(|e| cannot(e.to_string()))?
            }
        };
        Self::parse(&text, &source)
    }

    /// Parses a reference's text; `source` names it in errors.
    pub fn parse(text: &str, source: &str) -> Result<Self, String> {
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.split('#').next().unwrap_or("").trim()))
            .filter(|(_, l)| !l.is_empty());
        let Some((hline, header)) = lines.next() else {
            return Err(format!(
                "{source}: empty reference; write a header `time,<column>,…` ({}) and rows",
                COLUMNS.join(", ")
            ));
        };
        let names: Vec<&str> = header.split(',').map(str::trim).collect();
        if names.first() != Some(&"time") || names.len() < 2 {
            return Err(format!(
                "{source}:{hline}: the header must be `time` then one or more of {}",
                COLUMNS.join(", ")
            ));
        }
        let mut columns: Vec<(String, Vec<Point>)> = Vec::new();
        for n in &names[1..] {
            if !COLUMNS.contains(n) {
                return Err(format!(
                    "{source}:{hline}: unknown column {n:?}; a reference may give {}",
                    COLUMNS.join(", ")
                ));
            }
            if columns.iter().any(|(c, _)| c == n) {
                return Err(format!("{source}:{hline}: column {n:?} given twice"));
            }
            columns.push((n.to_string(), Vec::new()));
        }
        for (line, row) in lines {
            let cells: Vec<&str> = row.split(',').map(str::trim).collect();
            if cells.len() != names.len() {
                return Err(format!(
                    "{source}:{line}: {} cells, the header has {} (leave a cell empty for no value)",
                    cells.len(),
                    names.len()
                ));
            }
            let num = |k: usize| -> Result<Option<f64>, String> {
                if cells[k].is_empty() {
                    return Ok(None);
                }
                match cells[k].parse::<f64>() {
                    Ok(v) if v.is_finite() => Ok(Some(v)),
                    _ => Err(format!(
                        "{source}:{line}: {} = {:?} is not a finite number",
                        names[k], cells[k]
                    )),
                }
            };
            let Some(time) = num(0)? else {
                return Err(format!("{source}:{line}: the time is empty"));
            };
            if time < 0.0 {
                return Err(format!("{source}:{line}: time = {time}: must be ≥ 0"));
            }
            for (k, (_, pts)) in columns.iter_mut().enumerate() {
                if let Some(value) = num(k + 1)? {
                    pts.push(Point { time, value });
                }
            }
        }
        if columns.iter().all(|(_, p)| p.is_empty()) {
            return Err(format!("{source}: no values under the header"));
        }
        Ok(Self {
            source: source.to_string(),
            columns,
        })
    }

    /// The points of `column` (empty when the reference does not give it).
    pub fn points(&self, column: &str) -> &[Point] {
        self.columns
            .iter()
            .find(|(c, _)| c == column)
            .map_or(&[], |(_, p)| p.as_slice())
    }

    /// Compares every point with the run's `(time, value)` series per column (`series(column)`).
    pub fn compare(&self, series: impl Fn(&str) -> Vec<(f64, f64)>) -> Vec<Comparison> {
        let mut out = Vec::new();
        for (column, pts) in &self.columns {
            let s = series(column);
            for p in pts {
                out.push(Comparison {
                    column: column.clone(),
                    point: *p,
                    simulated: at(&s, p.time),
                });
            }
        }
        out
    }
}

/// The RMS of the relative differences of the comparisons that have one (None: none has).
pub fn rms_relative(cmp: &[Comparison]) -> Option<f64> {
    let r: Vec<f64> = cmp.iter().filter_map(Comparison::relative).collect();
    (!r.is_empty()).then(|| (r.iter().map(|x| x * x).sum::<f64>() / r.len() as f64).sqrt())
}

/// Linear interpolation of `s` (times increasing) at `t`; None outside it or where a neighbour
/// is not finite.
fn at(s: &[(f64, f64)], t: f64) -> Option<f64> {
    let k = s.partition_point(|&(x, _)| x < t);
    let (t1, v1) = *s.get(k)?;
    if t1 == t {
        return v1.is_finite().then_some(v1);
    }
    let (t0, v0) = *s.get(k.checked_sub(1)?)?;
    let v = v0 + (v1 - v0) * (t - t0) / (t1 - t0);
    v.is_finite().then_some(v)
}

/// The report's section: a table of every comparison.
pub fn markdown(reference: &Reference, cmp: &[Comparison]) -> String {
    let mut s = format!(
        "## Against the reference\n\n`{}`; RMS relative difference {}.\n\n\
         | quantity | t [s] | reference | this run | difference |\n|---|---|---|---|---|\n",
        reference.source,
        rms_relative(cmp).map_or("—".into(), |r| format!("{:.0}%", 100.0 * r))
    );
    for c in cmp {
        let sim = c
            .simulated
            .map_or("not reached".into(), |v| format!("{v:.3e}"));
        let rel = c
            .relative()
            .map_or("—".into(), |r| format!("{:+.0}%", 100.0 * r));
        let _ = writeln!(
            s,
            "| {} | {} | {:.3e} | {sim} | {rel} |",
            c.column, c.point.time, c.point.value
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_columns_and_empty_cells() {
        let r = Reference::parse(
            "# c\ntime,kinetic_energy,wave_speed\n5,3.2e13,15\n10,,12 # late\n",
            "ref.csv",
        )
        .unwrap();
        assert_eq!(r.points("kinetic_energy").len(), 1);
        assert_eq!(
            r.points("wave_speed")[1],
            Point {
                time: 10.0,
                value: 12.0
            }
        );
        assert!(r.points("total_energy").is_empty());
    }

    #[test]
    fn refusals_name_line_and_column() {
        let e = Reference::parse("time,speed\n1,2\n", "f.csv").unwrap_err();
        assert!(e.contains("f.csv:1") && e.contains("\"speed\""), "{e}");
        let e = Reference::parse("time,wave_speed\n1,x\n", "f.csv").unwrap_err();
        assert!(e.contains("f.csv:2") && e.contains("wave_speed"), "{e}");
        let e = Reference::parse("time,wave_speed\n1,2,3\n", "f.csv").unwrap_err();
        assert!(e.contains("3 cells"), "{e}");
        let e = Reference::read(Path::new("/dev/null")).unwrap_err();
        assert!(e.contains("not a regular file"), "{e}");
        let e = Reference::read(Path::new("builtin:nope.csv")).unwrap_err();
        assert!(e.contains("records/debroux2001_fig4_5.csv"), "{e}");
    }

    #[test]
    fn compares_by_interpolation() {
        let r = Reference::parse("time,wave_speed\n5,10\n20,1\n", "f.csv").unwrap();
        let c = r.compare(|_| vec![(0.0, 0.0), (10.0, 20.0)]);
        assert_eq!(c[0].simulated, Some(10.0));
        assert_eq!(c[0].relative(), Some(0.0));
        assert_eq!(c[1].simulated, None);
        assert_eq!(rms_relative(&c), Some(0.0));
    }

    #[test]
    fn the_builtin_paper_reference_parses() {
        let r = Reference::read(Path::new("builtin:records/debroux2001_fig4_5.csv")).unwrap();
        assert_eq!(r.points("kinetic_energy")[0].value, 3.2e13);
    }
}
