//! One CSV per fixed solid, `loads_NAME.csv`: the pressure force and moment on it, one row per
//! sample; its moments' reference point in `loads_NAME_ref.csv`.

use crate::csv_file::CsvFile;
use crate::{OutputSink, WriteError};
use runup_state::LoadSample;
use std::path::Path;

/// Header of `loads_NAME.csv`.
pub const LOADS_HEADER: &str = "time,fx,fy,fz,mx,my,mz";

/// The file name of a solid's loads: `loads_NAME.csv`.
pub fn loads_csv_name(name: &str) -> String {
    format!("loads_{name}.csv")
}

/// The file name of a solid's reference point: `loads_NAME_ref.csv`.
pub fn loads_ref_name(name: &str) -> String {
    format!("loads_{name}_ref.csv")
}

/// What `loads_NAME_ref.csv` holds: header `x,y,z,faces,area`, one row: the moments' reference
/// point (the area-weighted centroid of the solid's faces) \[m\], the number of faces and
/// their total area \[m²\] (2D: m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadsReference {
    /// Reference point [x, y, z] \[m\].
    pub point: [f64; 3],
    /// Faces the loads are integrated over.
    pub faces: usize,
    /// Their total area \[m²\] (2D: m).
    pub area: f64,
}

/// Writes one solid's [`LoadSample`]s (those with its name) as CSV: header
/// [`LOADS_HEADER`] (`time,fx,fy,fz,mx,my,mz`: N and N m, in 2D per metre of width), then one
/// row per sample. Floats are written with `{}` (they parse back bit for bit); each row is
/// flushed when written.
#[derive(Debug)]
pub struct LoadsCsv {
    name: String,
    file: CsvFile,
}

impl LoadsCsv {
    /// Creates (or truncates) `dir/loads_NAME.csv` with the header, and writes
    /// `dir/loads_NAME_ref.csv`.
    pub fn create(dir: &Path, name: &str, reference: &LoadsReference) -> Result<Self, WriteError> {
        let file = CsvFile::create(dir.join(loads_csv_name(name)), LOADS_HEADER)?;
        write_reference(dir, name, reference)?;
        Ok(Self {
            name: name.to_string(),
            file,
        })
    }

    /// Continues the file of an interrupted run: keeps the rows with `time ≤ time` (those the
    /// checkpoint at `time` had seen) and appends from there; a missing file is created.
    pub fn resume(
        dir: &Path,
        name: &str,
        reference: &LoadsReference,
        time: f64,
    ) -> Result<Self, WriteError> {
        let path = dir.join(loads_csv_name(name));
        let file = CsvFile::resume(path, LOADS_HEADER, 7, time)?;
        write_reference(dir, name, reference)?;
        Ok(Self {
            name: name.to_string(),
            file,
        })
    }

    /// Appends one row and flushes (a sample of another solid is ignored).
    pub fn write(&mut self, s: &LoadSample) -> Result<(), WriteError> {
        if s.name != self.name {
            return Ok(());
        }
        let mut line = format!("{}", s.sim_time);
        for v in s.force.iter().chain(&s.moment) {
            line.push(',');
            line.push_str(&v.to_string());
        }
        line.push('\n');
        self.file.write_rows(&line, 1)
    }

    /// Rows written (the header not counted).
    pub fn rows(&self) -> u64 {
        self.file.rows()
    }
}

fn write_reference(dir: &Path, name: &str, r: &LoadsReference) -> Result<(), WriteError> {
    let text = format!(
        "x,y,z,faces,area\n{},{},{},{},{}\n",
        r.point[0], r.point[1], r.point[2], r.faces, r.area
    );
    crate::write_atomic(&dir.join(loads_ref_name(name)), text.as_bytes())
}

/// Writes its solid's samples; `sync` syncs it to disk, `finish` syncs and closes it.
impl OutputSink for LoadsCsv {
    fn load(&mut self, s: &LoadSample) -> Result<(), WriteError> {
        self.write(s)
    }

    fn sync(&mut self) -> Result<(), WriteError> {
        self.file.sync()
    }

    fn finish(&mut self) -> Result<(), WriteError> {
        self.file.finish()
    }
}

/// A solid's loads read back from `loads_NAME.csv`: rows `[time, fx, fy, fz, mx, my, mz]`.
/// A wrong header or a row that does not parse is an error naming its line.
pub fn read_loads_csv(path: &Path) -> Result<Vec<[f64; 7]>, WriteError> {
    let text = std::fs::read_to_string(path).map_err(|e| WriteError::io(path, e))?;
    let bad = |n: usize, line: &str| {
        WriteError::io(
            path,
            std::io::Error::other(format!("line {n}: not a loads row: {line:?}")),
        )
    };
    let mut lines = text.lines();
    let header = lines.next().unwrap_or("");
    if header != LOADS_HEADER {
        return Err(bad(1, header));
    }
    let mut rows = Vec::new();
    for (n, line) in lines.enumerate() {
        let f: Vec<f64> = line
            .split(',')
            .map(|s| s.parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| bad(n + 2, line))?;
        rows.push(f.try_into().map_err(|_| bad(n + 2, line))?);
    }
    Ok(rows)
}

/// `loads_NAME_ref.csv` read back.
pub fn read_loads_reference(path: &Path) -> Result<LoadsReference, WriteError> {
    let text = std::fs::read_to_string(path).map_err(|e| WriteError::io(path, e))?;
    let row = text.lines().nth(1).unwrap_or("");
    let f: Vec<&str> = row.split(',').collect();
    let parsed = (f.len() == 5)
        .then(|| {
            Some(LoadsReference {
                point: [f[0].parse().ok()?, f[1].parse().ok()?, f[2].parse().ok()?],
                faces: f[3].parse().ok()?,
                area: f[4].parse().ok()?,
            })
        })
        .flatten();
    parsed.ok_or_else(|| {
        WriteError::io(
            path,
            std::io::Error::other(format!("line 2: not a reference row: {row:?}")),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(name: &str, t: f64) -> LoadSample {
        LoadSample {
            name: name.into(),
            sim_time: t,
            force: [1.0 / 3.0, 0.0, -t],
            moment: [0.0, 2.5e-7, t],
            reference: [0.5, 0.25, 0.1],
        }
    }

    #[test]
    fn rows_round_trip_and_resume_drops_later_rows() {
        let dir = tempfile::tempdir().unwrap();
        let r = LoadsReference {
            point: [0.5, 0.25, 0.1],
            faces: 24,
            area: 0.06,
        };
        let mut csv = LoadsCsv::create(dir.path(), "box", &r).unwrap();
        for i in 0..4 {
            let t = 0.5 * i as f64;
            csv.write(&sample("box", t)).unwrap();
            csv.write(&sample("other", t)).unwrap();
        }
        csv.finish().unwrap();
        assert!(csv.write(&sample("box", 9.0)).is_err(), "finished");
        let path = dir.path().join("loads_box.csv");
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(
            text.starts_with("time,fx,fy,fz,mx,my,mz\n0,0.3333333333333333,0,-0,0,0.00000025,0\n"),
            "{text}"
        );
        let rows = read_loads_csv(&path).unwrap();
        assert_eq!(rows.len(), 4);
        assert_eq!(rows[3][3], -1.5);
        assert_eq!(rows[0][1].to_bits(), (1.0f64 / 3.0).to_bits());
        let back = read_loads_reference(&dir.path().join("loads_box_ref.csv")).unwrap();
        assert_eq!(back, r);
        let mut csv = LoadsCsv::resume(dir.path(), "box", &r, 0.5).unwrap();
        assert_eq!(csv.rows(), 2);
        csv.write(&sample("box", 1.0)).unwrap();
        csv.finish().unwrap();
        let times: Vec<f64> = read_loads_csv(&path)
            .unwrap()
            .iter()
            .map(|r| r[0])
            .collect();
        assert_eq!(times, [0.0, 0.5, 1.0]);
        std::fs::write(&path, "time,fx,fy,fz,mx,my,mz\n0,1,2,3,4,5,6\n0.5,1\n").unwrap();
        let e = format!("{:?}", read_loads_csv(&path).unwrap_err());
        assert!(e.contains("line 3"), "{e}");
    }
}
