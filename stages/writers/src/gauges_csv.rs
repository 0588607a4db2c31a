//! The wave gauges' time series as CSV, one row per gauge per sample.

use crate::csv_file::CsvFile;
use crate::{OutputSink, WriteError};
use runup_state::GaugeSample;
use std::path::Path;

/// Header of `gauges.csv`.
pub const GAUGES_HEADER: &str = "sim_time,gauge,eta,depth,u,v";

/// Writes [`GaugeSample`]s as CSV with the header [`GAUGES_HEADER`]: simulated time \[s\], the
/// gauge's name, free-surface elevation \[m\] (`NaN` when dry), depth \[m\] and depth-averaged
/// velocity east and north [m/s]. Floats are written with `{}` (they parse back bit for bit);
/// each sample is flushed when written.
#[derive(Debug)]
pub struct GaugesCsv {
    file: CsvFile,
}

impl GaugesCsv {
    /// Creates (or truncates) the file and writes the header.
    pub fn create(path: impl AsRef<Path>) -> Result<Self, WriteError> {
        let file = CsvFile::create(path.as_ref().to_path_buf(), GAUGES_HEADER)?;
        Ok(Self { file })
    }

    /// Continues the file of an interrupted run: keeps the rows with `sim_time ≤ time` (those
    /// the checkpoint at `time` had seen) and appends from there; a missing file is created.
    pub fn resume(path: impl AsRef<Path>, time: f64) -> Result<Self, WriteError> {
        let fields = GAUGES_HEADER.split(',').count();
        let file = CsvFile::resume(path.as_ref().to_path_buf(), GAUGES_HEADER, fields, time)?;
        Ok(Self { file })
    }

    /// Appends one row per gauge and flushes.
    pub fn write(&mut self, g: &GaugeSample) -> Result<(), WriteError> {
        let mut text = String::new();
        for r in &g.readings {
            text.push_str(&format!(
                "{},{},{},{},{},{}\n",
                g.sim_time, r.name, r.eta, r.depth, r.u, r.v
            ));
        }
        self.file.write_rows(&text, g.readings.len() as u64)
    }

    /// Rows written (the header not counted).
    pub fn rows(&self) -> u64 {
        self.file.rows()
    }
}

/// Writes every gauge sample; `sync` syncs it to disk, `finish` syncs and closes it.
impl OutputSink for GaugesCsv {
    fn gauges(&mut self, g: &GaugeSample) -> Result<(), WriteError> {
        self.write(g)
    }

    fn sync(&mut self) -> Result<(), WriteError> {
        self.file.sync()
    }

    fn finish(&mut self) -> Result<(), WriteError> {
        self.file.finish()
    }
}

/// One gauge's series read back from `gauges.csv`: its name and rows (time, eta, depth, u, v).
pub type GaugeSeries = (String, Vec<[f64; 5]>);

/// Reads a `gauges.csv` back: `(gauge name, [(time, eta, depth, u, v)])` in order of first
/// appearance. Rows that do not parse are an error naming the line.
pub fn read_gauges_csv(path: &Path) -> Result<Vec<GaugeSeries>, WriteError> {
    let text = std::fs::read_to_string(path).map_err(|e| WriteError::io(path, e))?;
    let mut out: Vec<GaugeSeries> = Vec::new();
    for (n, line) in text.lines().enumerate().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let num = |s: &str| s.parse::<f64>().ok();
        let row = (f.len() == 6)
            .then(|| Some([num(f[0])?, num(f[2])?, num(f[3])?, num(f[4])?, num(f[5])?]))
            .flatten();
        let Some(row) = row else {
            return Err(WriteError::io(
                path,
                std::io::Error::other(format!("line {}: not a gauges row: {line:?}", n + 1)),
            ));
        };
        match out.iter_mut().find(|(name, _)| name == f[1]) {
            Some((_, v)) => v.push(row),
            None => out.push((f[1].to_string(), vec![row])),
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use runup_state::GaugeReading;

    fn sample(t: f64) -> GaugeSample {
        let r = |name: &str, eta: f64| GaugeReading {
            name: name.into(),
            eta,
            depth: eta.max(0.0),
            u: 0.1 * t,
            v: -0.2,
        };
        GaugeSample {
            sim_time: t,
            readings: vec![r("a", 1.0 / 3.0 + t), r("b", f64::NAN)],
        }
    }

    #[test]
    fn rows_round_trip_and_resume_drops_later_rows() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("gauges.csv");
        let mut csv = GaugesCsv::create(&path).unwrap();
        for i in 0..4 {
            csv.write(&sample(0.5 * i as f64)).unwrap();
        }
        csv.finish().unwrap();
        let back = read_gauges_csv(&path).unwrap();
        assert_eq!(back.len(), 2);
        assert_eq!(back[0].0, "a");
        assert_eq!(back[0].1.len(), 4);
        assert_eq!(back[0].1[3][1].to_bits(), (1.0f64 / 3.0 + 1.5).to_bits());
        assert!(back[1].1[0][1].is_nan());
        let mut csv = GaugesCsv::resume(&path, 0.5).unwrap();
        assert_eq!(csv.rows(), 4);
        csv.write(&sample(1.0)).unwrap();
        csv.finish().unwrap();
        let back = read_gauges_csv(&path).unwrap();
        let times: Vec<f64> = back[0].1.iter().map(|r| r[0]).collect();
        assert_eq!(times, [0.0, 0.5, 1.0]);
    }
}
