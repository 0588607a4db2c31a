//! The diagnostics time series as CSV, one row per record.

use crate::columns::{cells, COLUMNS};
use crate::{OutputSink, WriteError};
use runup_state::DiagnosticsRecord;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Writes [`DiagnosticsRecord`]s as CSV: a header line with the record's field names in
/// declaration order, then one row per record.
///
/// `dt_limit` is written as [`DtLimit::as_str`](runup_state::DtLimit::as_str); floats with `{}`,
/// the shortest text that parses back to the same `f64` bits (`NaN` and `inf` included), so the
/// file is an exact copy of the series. Each row is flushed to the OS when written, so a crash
/// loses no complete row.
#[derive(Debug)]
pub struct DiagnosticsCsv {
    path: PathBuf,
    out: Option<BufWriter<File>>,
    line: String,
    rows: u64,
}

impl DiagnosticsCsv {
    /// Creates (or truncates) the file at `path` and writes the header line.
    pub fn create(path: impl AsRef<Path>) -> Result<Self, WriteError> {
        let path = path.as_ref().to_path_buf();
        let file = File::create(&path).map_err(|e| WriteError::io(&path, e))?;
        let header = COLUMNS.map(|c| c.name).join(",");
        let mut csv = Self {
            path,
            out: Some(BufWriter::new(file)),
            line: String::with_capacity(512),
            rows: 0,
        };
        csv.write_line(&header)?;
        Ok(csv)
    }

    /// Continues the CSV of an interrupted run: keeps the header and the rows with
    /// `sim_time ≤ time` (those the checkpoint at `time` had seen), drops later ones, and
    /// appends from there. A missing file is created as by [`DiagnosticsCsv::create`].
    pub fn resume(path: impl AsRef<Path>, time: f64) -> Result<Self, WriteError> {
        let path = path.as_ref().to_path_buf();
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Self::create(&path),
            Err(e) => return Err(WriteError::io(&path, e)),
        };
        let (kept, rows) = match older_header(&text) {
            // An older build's file, with fewer columns: its rows get the new ones empty.
            Some(n) => {
                let (kept, rows) = rows_up_to(&text, n, time);
                let pad = ",".repeat(COLUMNS.len() - n);
                let mut lines = kept.lines();
                lines.next();
                let header = COLUMNS.map(|c| c.name).join(",");
                let body: String = lines.map(|l| format!("{l}{pad}\n")).collect();
                (format!("{header}\n{body}"), rows)
            }
            None => rows_up_to(&text, COLUMNS.len(), time),
        };
        let out = rewrite_for_append(&path, &kept)?;
        Ok(Self {
            path,
            out: Some(out),
            line: String::with_capacity(512),
            rows,
        })
    }

    /// Appends one row and flushes it.
    pub fn write(&mut self, rec: &DiagnosticsRecord) -> Result<(), WriteError> {
        use std::fmt::Write as _;
        let mut line = std::mem::take(&mut self.line);
        line.clear();
        for (i, cell) in cells(rec).iter().enumerate() {
            if i > 0 {
                line.push(',');
            }
            write!(line, "{cell}").expect("formatting into a String cannot fail");
        }
        let result = self.write_line(&line);
        self.line = line;
        result?;
        self.rows += 1;
        Ok(())
    }

    /// Flushes buffered text to the OS.
    pub fn flush(&mut self) -> Result<(), WriteError> {
        let out = self.out()?;
        out.flush().map_err(|e| WriteError::io(&self.path, e))
    }

    /// Rows written so far (the header not counted).
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn out(&mut self) -> Result<&mut BufWriter<File>, WriteError> {
        self.out.as_mut().ok_or_else(|| WriteError::Finished {
            path: self.path.clone(),
        })
    }

    fn write_line(&mut self, line: &str) -> Result<(), WriteError> {
        let out = self.out()?;
        let result = out
            .write_all(line.as_bytes())
            .and_then(|()| out.write_all(b"\n"))
            .and_then(|()| out.flush());
        result.map_err(|e| WriteError::io(&self.path, e))
    }
}

/// Writes every record; `sync` syncs the file to disk; `finish` flushes and syncs it, then
/// closes it.
impl OutputSink for DiagnosticsCsv {
    fn record(&mut self, rec: &DiagnosticsRecord) -> Result<(), WriteError> {
        self.write(rec)
    }

    fn sync(&mut self) -> Result<(), WriteError> {
        sync_open(self.out.as_ref(), &self.path)
    }

    fn finish(&mut self) -> Result<(), WriteError> {
        close_synced(self.out.take(), &self.path)
    }
}

/// The number of columns of `text`'s header when it is a shorter prefix of [`COLUMNS`] (a file
/// an older build wrote, before columns were added at the end).
fn older_header(text: &str) -> Option<usize> {
    let header: Vec<&str> = text.lines().next()?.split(',').collect();
    let names = COLUMNS.map(|c| c.name);
    (header.len() < names.len() && names[..header.len()] == header[..]).then_some(header.len())
}

/// The header line of a CSV `text` and its complete rows (`columns` fields) whose first field,
/// the simulated time, is at most `time`, as text, and the number of rows kept. A partial last
/// line (crash mid-write) does not parse as a full row and is dropped. Shared by the CSVs that
/// `runup resume` continues.
pub(crate) fn rows_up_to(text: &str, columns: usize, time: f64) -> (String, u64) {
    let mut kept = String::with_capacity(text.len());
    let mut rows = 0;
    for (i, line) in text.lines().enumerate() {
        let t: Option<f64> = line.split(',').next().and_then(|c| c.parse().ok());
        let complete = line.split(',').count() == columns;
        if i == 0 || (complete && t.is_some_and(|t| t <= time)) {
            kept.push_str(line);
            kept.push('\n');
            rows += u64::from(i > 0);
        }
    }
    (kept, rows)
}

/// Replaces `path` atomically by `kept` and opens it for appending.
pub(crate) fn rewrite_for_append(path: &Path, kept: &str) -> Result<BufWriter<File>, WriteError> {
    crate::write_atomic(path, kept.as_bytes())?;
    let file = std::fs::OpenOptions::new()
        .append(true)
        .open(path)
        .map_err(|e| WriteError::io(path, e))?;
    Ok(BufWriter::new(file))
}

/// Syncs the data of an open CSV to disk (its rows are flushed to the OS as written; nothing
/// if already closed).
pub(crate) fn sync_open(out: Option<&BufWriter<File>>, path: &Path) -> Result<(), WriteError> {
    match out {
        Some(out) => out
            .get_ref()
            .sync_data()
            .map_err(|e| WriteError::io(path, e)),
        None => Ok(()),
    }
}

/// Flushes, syncs to disk and closes `out` (nothing if already closed).
pub(crate) fn close_synced(out: Option<BufWriter<File>>, path: &Path) -> Result<(), WriteError> {
    let Some(out) = out else {
        return Ok(());
    };
    let file = out
        .into_inner()
        .map_err(|e| WriteError::io(path, e.into_error()))?;
    file.sync_all().map_err(|e| WriteError::io(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::columns::{sample_record, N_COLUMNS};
    use runup_state::DtLimit;

    fn parse_f64(s: &str) -> f64 {
        s.parse().unwrap_or_else(|e| panic!("{s:?}: {e}"))
    }

    #[test]
    fn header_then_one_row_per_record() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("diagnostics.csv");
        let mut csv = DiagnosticsCsv::create(&path).unwrap();
        let records: Vec<_> = (0..3).map(sample_record).collect();
        for r in &records {
            csv.write(r).unwrap();
        }
        assert_eq!(csv.rows(), 3);
        // Rows are flushed as written: readable before finish.
        let text = std::fs::read_to_string(&path).unwrap();
        csv.finish().unwrap();
        csv.finish().unwrap(); // idempotent
        assert!(matches!(
            csv.write(&records[0]),
            Err(WriteError::Finished { .. })
        ));
        assert_eq!(text, std::fs::read_to_string(&path).unwrap());

        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 4);
        assert_eq!(
            lines[0],
            "sim_time,step,dt,dt_limit,kinetic_energy,potential_energy,total_energy,wave_speed,\
             max_speed,density_dev_max,density_dev_mean,fluid_particles,boundary_particles,\
             lost_particles,piston_displacement,piston_velocity,internal_energy,paddle_work,\
             dissipated,dissipation_rate,budget_residual,fluctuating_kinetic_energy"
        );
        for (line, r) in lines[1..].iter().zip(&records) {
            let f: Vec<&str> = line.split(',').collect();
            assert_eq!(f.len(), N_COLUMNS);
            let back = DiagnosticsRecord {
                sim_time: parse_f64(f[0]),
                step: f[1].parse().unwrap(),
                dt: parse_f64(f[2]),
                dt_limit: serde_json::from_value(f[3].into()).unwrap(),
                kinetic_energy: parse_f64(f[4]),
                potential_energy: parse_f64(f[5]),
                total_energy: parse_f64(f[6]),
                wave_speed: parse_f64(f[7]),
                max_speed: parse_f64(f[8]),
                density_dev_max: parse_f64(f[9]),
                density_dev_mean: parse_f64(f[10]),
                fluid_particles: f[11].parse().unwrap(),
                boundary_particles: f[12].parse().unwrap(),
                lost_particles: f[13].parse().unwrap(),
                piston_displacement: parse_f64(f[14]),
                piston_velocity: parse_f64(f[15]),
                internal_energy: parse_f64(f[16]),
                paddle_work: parse_f64(f[17]),
                dissipated: parse_f64(f[18]),
                dissipation_rate: parse_f64(f[19]),
                budget_residual: parse_f64(f[20]),
                fluctuating_kinetic_energy: parse_f64(f[21]),
            };
            assert_eq!(&back, r);
            // -0.0 == 0.0, so compare bits too.
            assert_eq!(
                back.density_dev_mean.to_bits(),
                r.density_dev_mean.to_bits()
            );
        }
        assert_eq!(lines[2].split(',').nth(3), Some(DtLimit::Force.as_str()));
    }

    #[test]
    fn floats_round_trip_bit_exactly() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("d.csv");
        let mut csv = DiagnosticsCsv::create(&path).unwrap();
        let awkward = [
            0.1 + 0.2,
            1.0 / 3.0,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            -0.0,
            1e21,
            123_456_789.123_456_79,
            f64::INFINITY,
            f64::NAN,
        ];
        for &x in &awkward {
            let mut r = sample_record(0);
            r.kinetic_energy = x;
            csv.write(&r).unwrap();
        }
        csv.finish().unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        for (line, &x) in text.lines().skip(1).zip(&awkward) {
            let field = line.split(',').nth(4).unwrap();
            assert_eq!(parse_f64(field).to_bits(), x.to_bits(), "{field}");
        }
    }

    #[test]
    fn create_error_names_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("no/such/dir/d.csv");
        let err = DiagnosticsCsv::create(&path).unwrap_err();
        assert_eq!(err.path(), path);
        assert!(err.to_string().contains("no/such/dir/d.csv"), "{err}");
        assert!(matches!(err, WriteError::Io { .. }));
    }

    #[test]
    fn resume_of_an_older_builds_file_keeps_its_rows_under_the_new_header() {
        // A file with the first 21 columns (before `fluctuating_kinetic_energy`), three rows
        // at t = 0.1, 0.2, 0.3; resumed at 0.2.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("d.csv");
        let old = COLUMNS.len() - 1;
        let header = COLUMNS[..old].iter().map(|c| c.name).collect::<Vec<_>>();
        let mut text = header.join(",") + "\n";
        for i in 1..=3 {
            let cells = cells(&sample_record(i));
            let row: Vec<String> = cells[..old].iter().map(|c| c.to_string()).collect();
            text += &(row.join(",") + "\n");
        }
        std::fs::write(&path, text).unwrap();
        let mut csv = DiagnosticsCsv::resume(&path, 0.2 + 1e-12).unwrap();
        assert_eq!(csv.rows(), 2);
        csv.write(&sample_record(3)).unwrap();
        csv.finish().unwrap();
        let back = std::fs::read_to_string(&path).unwrap();
        let lines: Vec<&str> = back.lines().collect();
        assert_eq!(lines[0], COLUMNS.map(|c| c.name).join(","));
        assert_eq!(lines.len(), 4, "{back}");
        for l in &lines[1..] {
            assert_eq!(l.split(',').count(), N_COLUMNS, "{l}");
        }
        assert!(
            lines[1].ends_with(','),
            "the old row's new column is empty: {}",
            lines[1]
        );
        assert!(lines[3].ends_with(&sample_record(3).fluctuating_kinetic_energy.to_string()));
    }
}
