//! One CSV per point probe, `probe_NAME.csv`, one row per sample; a surface probe's points in
//! `probe_NAME_points.csv`.

use crate::csv_file::CsvFile;
use crate::{OutputSink, WriteError};
use runup_state::ProbeSample;
use std::path::Path;

/// The file name of a probe's series: `probe_NAME.csv`.
pub fn probe_csv_name(name: &str) -> String {
    format!("probe_{name}.csv")
}

/// The file name of a surface probe's points: `probe_NAME_points.csv`.
pub fn probe_points_name(name: &str) -> String {
    format!("probe_{name}_points.csv")
}

/// Writes one probe's [`ProbeSample`]s (those with its name) as CSV: header `time,COLUMNS`
/// (`time,p`, `time,vx,vy,vz` or `time,eta_0,…,eta_{n-1}`), then one row per sample;
/// a dry value is an empty field. Floats are written with `{}` (they parse back bit for
/// bit); each row is flushed when written.
#[derive(Debug)]
pub struct ProbeCsv {
    name: String,
    columns: usize,
    file: CsvFile,
}

impl ProbeCsv {
    /// Creates (or truncates) `dir/probe_NAME.csv` with the header. `points` (a surface
    /// probe's, local x, y and bed z per column) are written to `dir/probe_NAME_points.csv`,
    /// header `column,x,y,bed`.
    pub fn create(
        dir: &Path,
        name: &str,
        columns: &[String],
        points: Option<&[[f64; 3]]>,
    ) -> Result<Self, WriteError> {
        let path = dir.join(probe_csv_name(name));
        let file = CsvFile::create(path, &format!("time,{}", columns.join(",")))?;
        if let Some(points) = points {
            write_points(dir, name, columns, points)?;
        }
        Ok(Self {
            name: name.to_string(),
            columns: columns.len(),
            file,
        })
    }

    /// Continues the file of an interrupted run: keeps the rows with `time ≤ time` (those the
    /// checkpoint at `time` had seen) and appends from there; a missing file is created.
    pub fn resume(
        dir: &Path,
        name: &str,
        columns: &[String],
        points: Option<&[[f64; 3]]>,
        time: f64,
    ) -> Result<Self, WriteError> {
        let path = dir.join(probe_csv_name(name));
        let header = format!("time,{}", columns.join(","));
        let file = CsvFile::resume(path, &header, columns.len() + 1, time)?;
        if let Some(points) = points {
            write_points(dir, name, columns, points)?;
        }
        Ok(Self {
            name: name.to_string(),
            columns: columns.len(),
            file,
        })
    }

    /// Appends one row and flushes (a sample of another probe is ignored).
    pub fn write(&mut self, s: &ProbeSample) -> Result<(), WriteError> {
        if s.name != self.name {
            return Ok(());
        }
        debug_assert_eq!(s.values.len(), self.columns);
        let mut line = format!("{}", s.sim_time);
        for v in &s.values {
            line.push(',');
            if v.is_finite() {
                line.push_str(&v.to_string());
            }
        }
        line.push('\n');
        self.file.write_rows(&line, 1)
    }

    /// Rows written (the header not counted).
    pub fn rows(&self) -> u64 {
        self.file.rows()
    }
}

fn write_points(
    dir: &Path,
    name: &str,
    columns: &[String],
    points: &[[f64; 3]],
) -> Result<(), WriteError> {
    let mut text = String::from("column,x,y,bed\n");
    for (c, p) in columns.iter().zip(points) {
        text.push_str(&format!("{c},{},{},{}\n", p[0], p[1], p[2]));
    }
    crate::write_atomic(&dir.join(probe_points_name(name)), text.as_bytes())
}

/// Writes its probe's samples; `sync` syncs it to disk, `finish` syncs and closes it.
impl OutputSink for ProbeCsv {
    fn probe(&mut self, s: &ProbeSample) -> Result<(), WriteError> {
        self.write(s)
    }

    fn sync(&mut self) -> Result<(), WriteError> {
        self.file.sync()
    }

    fn finish(&mut self) -> Result<(), WriteError> {
        self.file.finish()
    }
}

/// A probe's series read back from `probe_NAME.csv`: the column names after `time` and the
/// rows `[time, values…]`, NaN for an empty (dry) field. A row that does not parse is an error
/// naming its line.
pub fn read_probe_csv(path: &Path) -> Result<(Vec<String>, Vec<Vec<f64>>), WriteError> {
    let text = std::fs::read_to_string(path).map_err(|e| WriteError::io(path, e))?;
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap_or("")
        .split(',')
        .skip(1)
        .map(String::from)
        .collect();
    let mut rows = Vec::new();
    for (n, line) in lines.enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        let row: Option<Vec<f64>> = (f.len() == header.len() + 1)
            .then(|| {
                f.iter()
                    .enumerate()
                    .map(|(i, s)| match (i, s.is_empty()) {
                        (i, true) if i > 0 => Some(f64::NAN),
                        _ => s.parse().ok(),
                    })
                    .collect()
            })
            .flatten();
        let Some(row) = row else {
            return Err(WriteError::io(
                path,
                std::io::Error::other(format!("line {}: not a probe row: {line:?}", n + 2)),
            ));
        };
        rows.push(row);
    }
    Ok((header, rows))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

    fn sample(name: &str, t: f64, values: Vec<f64>) -> ProbeSample {
        let columns: Arc<[String]> = (0..values.len()).map(|i| format!("eta_{i}")).collect();
        ProbeSample {
            name: name.into(),
            sim_time: t,
            columns,
            values,
        }
    }

    #[test]
    fn rows_round_trip_dry_is_empty_and_resume_drops_later_rows() {
        let dir = tempfile::tempdir().unwrap();
        let cols = ["eta_0".to_string(), "eta_1".to_string()];
        let pts = [[0.0, 1.0, -0.5], [2.0, 1.0, -0.25]];
        let mut csv = ProbeCsv::create(dir.path(), "line", &cols, Some(&pts)).unwrap();
        for i in 0..4 {
            let t = 0.5 * i as f64;
            csv.write(&sample("line", t, vec![1.0 / 3.0 + t, f64::NAN]))
                .unwrap();
            csv.write(&sample("other", t, vec![9.0, 9.0])).unwrap();
        }
        csv.finish().unwrap();
        let path = dir.path().join("probe_line.csv");
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(
            text.starts_with("time,eta_0,eta_1\n0,0.3333333333333333,\n"),
            "{text}"
        );
        let (header, rows) = read_probe_csv(&path).unwrap();
        assert_eq!(header, cols);
        assert_eq!(rows.len(), 4);
        assert_eq!(rows[3][1].to_bits(), (1.0f64 / 3.0 + 1.5).to_bits());
        assert!(rows[0][2].is_nan());
        let points = std::fs::read_to_string(dir.path().join("probe_line_points.csv")).unwrap();
        assert_eq!(points, "column,x,y,bed\neta_0,0,1,-0.5\neta_1,2,1,-0.25\n");
        let mut csv = ProbeCsv::resume(dir.path(), "line", &cols, Some(&pts), 0.5).unwrap();
        assert_eq!(csv.rows(), 2);
        csv.write(&sample("line", 1.0, vec![0.0, 1.0])).unwrap();
        csv.finish().unwrap();
        let (_, rows) = read_probe_csv(&path).unwrap();
        let times: Vec<f64> = rows.iter().map(|r| r[0]).collect();
        assert_eq!(times, [0.0, 0.5, 1.0]);
        std::fs::write(&path, "time,p\n0,1\n0.5\n").unwrap();
        let e = format!("{:?}", read_probe_csv(&path).unwrap_err());
        assert!(e.contains("line 3"), "{e}");
    }
}
