//! `runup sweep SWEEP.toml --slurm FILE`: a Slurm job-array script that runs the expanded
//! scene files on a cluster, one array task per scenario, each through `runup run`.

use super::scenario::{sanitize, Scenario};
use std::fmt::Write as _;
use std::path::Path;

/// Quotes `s` for bash (single quotes; an embedded `'` becomes `'\''`).
pub fn quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

/// The job-array script for `scenarios` (their scene files must be absolute paths): array
/// task i runs `runup run SCENE_i --out DIR_i/out --threads $SLURM_CPUS_PER_TASK`, logging
/// to `DIR/slurm-JOB_TASK.log`. `threads`: `--cpus-per-task` (None: left to the cluster's
/// default). `exe`: the `runup` to run (the `RUNUP` environment variable overrides it).
/// `gather` is the command that gathers the summary afterwards; `path` the script's own path.
pub fn script(
    path: &Path,
    name: &str,
    scenarios: &[Scenario],
    dir: &Path,
    threads: Option<usize>,
    exe: &Path,
    gather: &str,
) -> String {
    let mut s = String::new();
    let n = scenarios.len();
    let _ = writeln!(s, "#!/bin/bash");
    let _ = writeln!(
        s,
        "# Sweep {name}: {n} scenarios, one Slurm array task each (written by runup {}).",
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(
        s,
        "# Submit:  sbatch {}",
        quote(&path.display().to_string())
    );
    let _ = writeln!(s, "# Gather the summary table when all tasks have ended:");
    let _ = writeln!(s, "#   {gather}");
    let _ = writeln!(
        s,
        "#   (or chain it: sbatch --dependency=afterany:JOBID --wrap \"{}\")",
        gather.replace('"', "\\\"")
    );
    let _ = writeln!(
        s,
        "# Each task writes DIR/NAME/out/ (summary.json, report.md, inundation grids, ...)."
    );
    let _ = writeln!(s, "#SBATCH --job-name=runup-{}", sanitize(name));
    let _ = writeln!(s, "#SBATCH --array=0-{}", n.saturating_sub(1));
    if let Some(t) = threads {
        let _ = writeln!(s, "#SBATCH --cpus-per-task={t}");
    }
    let _ = writeln!(s, "#SBATCH --output={}/slurm-%A_%a.log", dir.display());
    let _ = writeln!(s, "set -euo pipefail");
    let _ = writeln!(s, "RUNUP=${{RUNUP:-{}}}", quote(&exe.display().to_string()));
    let _ = writeln!(s, "SCENES=(");
    for (i, sc) in scenarios.iter().enumerate() {
        let _ = writeln!(
            s,
            "  {}  # {i}: {}",
            quote(&sc.scene.display().to_string()),
            sc.settings_text().replace('\n', " ")
        );
    }
    let _ = writeln!(s, ")");
    let _ = writeln!(s, "SCENE=\"${{SCENES[$SLURM_ARRAY_TASK_ID]}}\"");
    let _ = writeln!(s, "OUT=\"$(dirname \"$SCENE\")/out\"");
    // A requeued task starts its scenario afresh (resuming it is issue #30's work).
    let _ = writeln!(
        s,
        "exec \"$RUNUP\" run \"$SCENE\" --overwrite --out \"$OUT\" \
         --threads \"${{SLURM_CPUS_PER_TASK:-1}}\""
    );
    s
}
