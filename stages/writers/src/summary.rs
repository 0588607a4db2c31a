//! The run summary, written atomically as pretty JSON.

use crate::WriteError;
use serde::Serialize;
use std::ffi::OsString;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Writes `value` as pretty-printed JSON (with a final newline) to `path`, atomically.
///
/// The JSON goes to `<path>.tmp` in the same directory, is flushed and fsynced, then renamed over
/// `path` (and, on Unix, the directory is fsynced), so `path` always holds either the previous
/// complete summary or the new one. On error the temporary file is removed.
pub fn write_summary<T: Serialize + ?Sized>(
    path: impl AsRef<Path>,
    value: &T,
) -> Result<(), WriteError> {
    let path = path.as_ref();
    let tmp = tmp_path(path);
    let result = write_synced(&tmp, value)
        .and_then(|()| std::fs::rename(&tmp, path).map_err(|e| WriteError::io(path, e)));
    if result.is_err() {
        // Best effort: the error to report is the one above.
        let _ = std::fs::remove_file(&tmp);
        return result;
    }
    sync_parent(path)
}

/// `<path>.tmp`, in the same directory so the rename stays on one file system.
fn tmp_path(path: &Path) -> PathBuf {
    let mut name = OsString::from(path.as_os_str());
    name.push(".tmp");
    PathBuf::from(name)
}

fn write_synced<T: Serialize + ?Sized>(tmp: &Path, value: &T) -> Result<(), WriteError> {
    let file = File::create(tmp).map_err(|e| WriteError::io(tmp, e))?;
    let mut out = BufWriter::new(file);
    serde_json::to_writer_pretty(&mut out, value).map_err(|e| {
        if e.is_io() {
            WriteError::io(tmp, e.into())
        } else {
            WriteError::Json {
                path: tmp.to_path_buf(),
                source: e,
            }
        }
    })?;
    out.write_all(b"\n").map_err(|e| WriteError::io(tmp, e))?;
    let file = out
        .into_inner()
        .map_err(|e| WriteError::io(tmp, e.into_error()))?;
    file.sync_all().map_err(|e| WriteError::io(tmp, e))
}

/// Makes the rename durable by syncing the directory that holds `path` (Unix only; elsewhere
/// directories cannot be opened for syncing).
fn sync_parent(path: &Path) -> Result<(), WriteError> {
    #[cfg(unix)]
    {
        let dir = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        File::open(dir)
            .and_then(|d| d.sync_all())
            .map_err(|e| WriteError::io(dir, e))?;
    }
    #[cfg(not(unix))]
    let _ = path;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    #[derive(Serialize, serde::Deserialize, Debug, PartialEq)]
    struct RunSummary {
        frames_written: u64,
        frames_skipped: u64,
        wall_time_s: f64,
        stages: BTreeMap<String, f64>,
    }

    fn sample() -> RunSummary {
        RunSummary {
            frames_written: 120,
            frames_skipped: 3,
            wall_time_s: 1.0 / 3.0,
            stages: [("solver".to_string(), 12.5), ("writers".to_string(), 0.25)].into(),
        }
    }

    fn entries(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn writes_pretty_json_atomically_and_leaves_no_tmp() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("summary.json");
        std::fs::write(&path, "old").unwrap();
        write_summary(&path, &sample()).unwrap();
        assert_eq!(entries(dir.path()), ["summary.json"]);
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.contains("\n  \"frames_written\": 120,\n"), "{text}");
        assert!(text.ends_with("}\n"));
        let back: RunSummary = serde_json::from_str(&text).unwrap();
        assert_eq!(back, sample());
    }

    #[test]
    fn serialization_error_leaves_the_old_file_and_no_tmp() {
        // JSON object keys must be strings: a map keyed by tuples cannot be serialized.
        let bad: BTreeMap<(u8, u8), u8> = [((1, 2), 3)].into();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("summary.json");
        std::fs::write(&path, "old").unwrap();
        let err = write_summary(&path, &bad).unwrap_err();
        assert!(matches!(err, WriteError::Json { .. }), "{err:?}");
        assert!(err.path().ends_with("summary.json.tmp"));
        assert_eq!(entries(dir.path()), ["summary.json"]);
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old");
    }

    #[test]
    fn io_error_names_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("missing/summary.json");
        let err = write_summary(&path, &sample()).unwrap_err();
        assert!(matches!(err, WriteError::Io { .. }));
        assert!(
            err.to_string().contains("missing/summary.json.tmp"),
            "{err}"
        );
    }
}
