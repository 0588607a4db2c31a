//! `runup sweep SWEEP.toml --slurm FILE`: a Slurm job-array script that runs the expanded
//! scene files on a cluster, one array task per scenario, each through `runup run`, or
//! `runup resume` from the newest checkpoint an earlier attempt of the task left.
//!
//! Before the time limit Slurm sends the task's shell SIGUSR1 (`--signal=B:USR1@120`): the
//! shell passes SIGTERM on to the run, which finishes its step, writes a checkpoint and exits
//! 143, and the shell requeues the task (`scontrol requeue`, allowed by `--requeue`), which
//! then resumes. A SIGTERM from `scancel` is passed on too, without the requeue.

use super::scenario::{sanitize, Scenario};
use std::fmt::Write as _;
use std::path::Path;

/// Quotes `s` for bash (single quotes; an embedded `'` becomes `'\''`).
pub fn quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

/// Seconds before the time limit at which Slurm signals a task to checkpoint and requeue.
pub const WARN_S: u32 = 120;

/// How the job-array script is set up: the values of its `#SBATCH` lines.
pub struct Job<'a> {
    /// `--cpus-per-task` (None: left to the cluster's default).
    pub threads: Option<usize>,
    /// `--time` of each task, in Slurm's format (None: the partition's default limit).
    pub time: Option<&'a str>,
}

/// The job-array script for `scenarios` (their scene files must be absolute paths): array
/// task i runs `runup run SCENE_i --out DIR_i/out --threads $SLURM_CPUS_PER_TASK` (or
/// resumes it, see the module doc), logging to `DIR/slurm-JOB_TASK.log`. `exe`: the `runup`
/// to run (the `RUNUP` environment variable overrides it). `gather` is the command that
/// gathers the summary afterwards; `path` the script's own path.
pub fn script(
    path: &Path,
    name: &str,
    scenarios: &[Scenario],
    dir: &Path,
    job: &Job,
    exe: &Path,
    gather: &str,
) -> String {
    let mut s = String::new();
    let n = scenarios.len();
    let _ = writeln!(s, "#!/bin/bash");
    let _ = writeln!(
        s,
        "# Sweep {name}: {n} scenarios, one Slurm array task each (written by runup {}).",
        crate::VERSION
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
    if let Some(t) = job.threads {
        let _ = writeln!(s, "#SBATCH --cpus-per-task={t}");
    }
    match job.time {
        Some(t) => {
            let _ = writeln!(s, "#SBATCH --time={t}");
        }
        None => {
            let _ = writeln!(
                s,
                "# No --time given (runup sweep --time): the partition's default limit applies."
            );
        }
    }
    let _ = writeln!(s, "#SBATCH --signal=B:USR1@{WARN_S}");
    let _ = writeln!(s, "#SBATCH --requeue");
    let _ = writeln!(s, "#SBATCH --open-mode=append");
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
    s.push_str(TASK);
    s
}

/// The task's body: start or resume, pass signals on, requeue after the time-limit warning.
const TASK: &str = r#"THREADS="${SLURM_CPUS_PER_TASK:-1}"
# A requeued task (after its time limit, a node failure, `scontrol requeue`) resumes from the
# newest checkpoint its earlier attempt left; `--scene` refuses one of another scene.
CK=$(ls "$OUT"/checkpoint-*.runup 2>/dev/null | sort | tail -n 1 || true)
if [ -n "$CK" ]; then
  echo "runup task ${SLURM_ARRAY_TASK_ID}: resuming $CK"
  ARGS=(resume "$CK" --scene "$SCENE" --out "$OUT" --threads "$THREADS")
else
  ARGS=(run "$SCENE" --overwrite --out "$OUT" --threads "$THREADS")
fi
SIGNALLED=
REQUEUE=
trap 'SIGNALLED=1; REQUEUE=1; kill -TERM "$PID" 2>/dev/null || true' USR1
trap 'SIGNALLED=1; kill -TERM "$PID" 2>/dev/null || true' TERM INT
"$RUNUP" "${ARGS[@]}" &
PID=$!
rc=0
wait "$PID" || rc=$?
# A trapped signal ends `wait` early: wait for the run's own exit (a checkpoint, then 143).
if [ -n "$SIGNALLED" ]; then
  rc=0
  wait "$PID" || rc=$?
fi
if [ -n "$REQUEUE" ] && [ "$rc" -eq 143 ]; then
  echo "runup task ${SLURM_ARRAY_TASK_ID}: checkpointed before the time limit; requeued"
  scontrol requeue "${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}"
fi
exit "$rc"
"#;
