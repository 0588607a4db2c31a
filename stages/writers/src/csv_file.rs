//! The file handling the per-series CSV writers share (`gauges.csv`, `probe_NAME.csv`,
//! `loads_NAME.csv`): create with a header, resume after a checkpoint, write and flush, close.

use crate::WriteError;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::PathBuf;

/// A CSV file written row by row, each write flushed; after `finish` a write is
/// [`WriteError::Finished`].
#[derive(Debug)]
pub(crate) struct CsvFile {
    path: PathBuf,
    out: Option<BufWriter<File>>,
    rows: u64,
}

impl CsvFile {
    /// Creates (or truncates) the file and writes `header` and a newline.
    pub(crate) fn create(path: PathBuf, header: &str) -> Result<Self, WriteError> {
        let file = File::create(&path).map_err(|e| WriteError::io(&path, e))?;
        let mut csv = Self {
            path,
            out: Some(BufWriter::new(file)),
            rows: 0,
        };
        csv.write_text(&format!("{header}\n"))?;
        Ok(csv)
    }

    /// Continues the file of an interrupted run: keeps the header and the complete rows
    /// (`fields` fields) with a first field `≤ time` and appends from there; a missing file is
    /// created with `header`.
    pub(crate) fn resume(
        path: PathBuf,
        header: &str,
        fields: usize,
        time: f64,
    ) -> Result<Self, WriteError> {
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Self::create(path, header)
            }
            Err(e) => return Err(WriteError::io(&path, e)),
        };
        let (kept, rows) = crate::csv::rows_up_to(&text, fields, time);
        let out = crate::csv::rewrite_for_append(&path, &kept)?;
        Ok(Self {
            path,
            out: Some(out),
            rows,
        })
    }

    /// Writes `text` (`rows` rows) and flushes.
    pub(crate) fn write_rows(&mut self, text: &str, rows: u64) -> Result<(), WriteError> {
        self.write_text(text)?;
        self.rows += rows;
        Ok(())
    }

    /// Rows written (the header not counted).
    pub(crate) fn rows(&self) -> u64 {
        self.rows
    }

    /// Syncs what was written to disk (rows are already flushed to the OS as written).
    pub(crate) fn sync(&mut self) -> Result<(), WriteError> {
        crate::csv::sync_open(self.out.as_ref(), &self.path)
    }

    /// Syncs and closes the file; idempotent.
    pub(crate) fn finish(&mut self) -> Result<(), WriteError> {
        crate::csv::close_synced(self.out.take(), &self.path)
    }

    fn write_text(&mut self, text: &str) -> Result<(), WriteError> {
        let out = self.out.as_mut().ok_or_else(|| WriteError::Finished {
            path: self.path.clone(),
        })?;
        out.write_all(text.as_bytes())
            .and_then(|()| out.flush())
            .map_err(|e| WriteError::io(&self.path, e))
    }
}
