//! What a run may find in its output folder: a fresh run refuses a folder holding another
//! run's outputs unless told to overwrite (the old checkpoints would stay, the newest-numbered
//! belonging to the old run), and `resume` refuses a folder whose run is another scene's.

use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};

/// The files and folders of an earlier run in `dir` that a fresh run would not replace, or
/// that mark the folder as a run's: checkpoints (and their temp files), the resumed parts'
/// logs, the VTU folders, `run.mcap` and `summary.json`.
fn leftovers(dir: &Path) -> Result<Vec<PathBuf>> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(Vec::new());
    };
    let mut found = Vec::new();
    for e in entries {
        let path = e?.path();
        let name = path
            .file_name()
            .map_or(String::new(), |n| n.to_string_lossy().into());
        let stale = (name.starts_with("checkpoint-")
            && (name.ends_with(".runup") || name.ends_with(".tmp")))
            || (name.starts_with("run-from-") && name.ends_with(".mcap"))
            || name.starts_with("vtu-from-")
            || name == "vtu"
            || name == "run.mcap"
            || name == "summary.json";
        if stale {
            found.push(path);
        }
    }
    found.sort();
    Ok(found)
}

/// Makes `dir` ready for a fresh run: refuses one that holds a run's outputs unless
/// `overwrite`, which removes them first (returned, to be reported).
pub fn fresh(dir: &Path, overwrite: bool) -> Result<Vec<PathBuf>> {
    let found = leftovers(dir)?;
    if found.is_empty() {
        return Ok(found);
    }
    if !overwrite {
        let names: Vec<String> = found
            .iter()
            .take(4)
            .map(|p| p.file_name().unwrap_or_default().to_string_lossy().into())
            .collect();
        bail!(
            "{} holds an earlier run's outputs ({}{}): a fresh run would leave its checkpoints \
             beside yours; pass --overwrite to remove them first, give --out a new folder, or \
             `runup resume` its newest checkpoint",
            dir.display(),
            names.join(", "),
            if found.len() > 4 {
                format!(" and {} more", found.len() - 4)
            } else {
                String::new()
            }
        );
    }
    for p in &found {
        let gone = if p.is_dir() {
            std::fs::remove_dir_all(p)
        } else {
            std::fs::remove_file(p)
        };
        gone.with_context(|| format!("--overwrite: cannot remove {}", p.display()))?;
    }
    Ok(found)
}

/// Refuses to resume into a folder whose `summary.json` belongs to a run of another scene:
/// the two runs' diagnostics.csv would be spliced together.
pub fn same_scene(dir: &Path, hash: u64) -> Result<()> {
    let Ok(text) = std::fs::read_to_string(dir.join("summary.json")) else {
        return Ok(());
    };
    let theirs = serde_json::from_str::<serde_json::Value>(&text)
        .ok()
        .and_then(|v| v.get("scene_hash")?.as_str().map(str::to_string));
    match theirs {
        Some(h) if h != format!("{hash:016x}") => bail!(
            "{} holds the outputs of a run of another scene (hash {h}, this checkpoint's is \
             {hash:016x}): resume into the checkpoint's own folder, or give --out a new folder",
            dir.display()
        ),
        _ => Ok(()),
    }
}
