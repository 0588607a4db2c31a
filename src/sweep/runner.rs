//! Runs a sweep's scenarios on this machine, N at a time, each as a child `runup run` (or
//! `runup resume`) process of the current executable, so a failing scenario does not stop
//! the others.
//!
//! Bookkeeping, per scenario in `DIR/NAME/status.json` ([`Status`]):
//! - **Done** (skipped): `out/summary.json` has the scenario's scene hash and exit reason
//!   "completed".
//! - **Resumed**: not done, its `out/` was started for the same scene hash, and it holds a
//!   checkpoint: `runup resume NEWEST --scene scene.toml --out out/` continues it (an
//!   interrupted run wrote one when it stopped; a killed one has the newest periodic one, set
//!   `checkpoint.interval` or `checkpoint.wall_interval` in the sweep's `[set]`).
//! - **Run afresh**: otherwise; `out/` is emptied first (so outputs of another scene never mix).
//!
//! SIGINT/SIGTERM to the sweep sends SIGTERM to its running children (each then writes its
//! outputs and a checkpoint and exits as "interrupted"), waits for them, writes the tables and
//! stops. A child also gets SIGTERM if the sweep dies (Linux `PR_SET_PDEATHSIG`).

use super::status::{is_done, RunSummary, Status};

use super::scenario::Scenario;
use super::table;
use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// How to run a sweep locally.
#[derive(Debug, Clone)]
pub struct LocalOptions {
    /// Scenarios run at the same time.
    pub jobs: usize,
    /// Solver threads in all (0: all cores), split evenly over the jobs (at least 1 each).
    pub threads: usize,
    /// The `runup` executable the children run (default: the current one).
    pub exe: PathBuf,
    /// The sweep's name (the summary's title).
    pub name: String,
}

/// What to do with a scenario that is not done.
enum Plan {
    Fresh,
    Resume(PathBuf),
}

fn plan(s: &Scenario, status: &Option<Status>) -> Result<Plan> {
    let out = s.out();
    let hash = format!("{:016x}", s.hash);
    let same_scene = status.as_ref().is_some_and(|st| st.scene_hash == hash);
    if same_scene {
        if let Some(ck) = runup_writers::newest_checkpoint(&out) {
            return Ok(Plan::Resume(ck));
        }
    }
    if out.exists() {
        std::fs::remove_dir_all(&out)
            .with_context(|| format!("cannot clear {} for a fresh run", out.display()))?;
    }
    Ok(Plan::Fresh)
}

struct Running {
    index: usize,
    child: Child,
    started: Instant,
    status: Status,
}

fn spawn(
    s: &Scenario,
    status: &mut Status,
    threads: usize,
    exe: &Path,
) -> Result<(Child, &'static str)> {
    let plan = plan(s, &Some(status.clone()))?;
    std::fs::create_dir_all(s.out())?;
    let mut cmd = Command::new(exe);
    let what = match &plan {
        Plan::Fresh => {
            cmd.arg("run").arg(&s.scene);
            "run"
        }
        Plan::Resume(ck) => {
            cmd.arg("resume").arg(ck).arg("--scene").arg(&s.scene);
            status.resumes += 1;
            "resume"
        }
    };
    cmd.arg("--out")
        .arg(s.out())
        .arg("--threads")
        .arg(threads.to_string());
    let log_path = s.dir().join("run.log");
    let mut log = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&log_path)
        .with_context(|| format!("cannot open {}", log_path.display()))?;
    {
        use std::io::Write;
        writeln!(log, "== runup sweep: {what} ({threads} threads) ==")?;
    }
    cmd.env("NO_COLOR", "1")
        .stdin(Stdio::null())
        .stdout(log.try_clone()?)
        .stderr(log);
    #[cfg(target_os = "linux")]
    {
        use std::os::unix::process::CommandExt;
        // SAFETY: prctl is async-signal-safe; nothing else runs between fork and exec.
        unsafe {
            cmd.pre_exec(|| {
                libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM);
                Ok(())
            });
        }
    }
    status.runs += 1;
    status.scene_hash = format!("{:016x}", s.hash);
    status.state = "running".into();
    status.write(s.dir())?;
    let child = cmd
        .spawn()
        .with_context(|| format!("cannot start {}", exe.display()))?;
    Ok((child, what))
}

/// Records how a child ended; `stopping`: the sweep sent it SIGTERM.
fn finish(s: &Scenario, mut r: Running, code: Option<i32>, stopping: bool) -> Result<Status> {
    r.status.wall_s += r.started.elapsed().as_secs_f64();
    r.status.exit_code = code;
    let summary = RunSummary::read(&s.out());
    // A run that completed as the sweep's SIGTERM came exits 143 with its outputs whole.
    r.status.state = if is_done(s) && (code == Some(0) || stopping) {
        "done"
    } else if summary.is_some_and(|x| x.exit_reason == "interrupted") {
        "interrupted"
    } else if stopping && code == Some(128 + libc::SIGTERM) {
        // Stopped by the sweep while preparing its scene: nothing written, so the next
        // sweep runs it afresh.
        "interrupted"
    } else {
        "failed"
    }
    .into();
    r.status.write(s.dir())?;
    Ok(r.status)
}

/// Runs the scenarios not yet done, `opts.jobs` at a time, then writes the summary tables
/// (`DIR/summary.csv`, `DIR/summary.md`). Errors if any scenario failed or the sweep was
/// interrupted (after the tables are written).
pub fn run_local(scenarios: &[Scenario], dir: &Path, opts: &LocalOptions) -> Result<()> {
    let jobs = opts.jobs.max(1);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let total = if opts.threads == 0 {
        cores
    } else {
        opts.threads
    };
    let threads = (total / jobs).max(1);
    let mut queue: Vec<usize> = Vec::new();
    for (i, s) in scenarios.iter().enumerate() {
        if is_done(s) {
            tracing::info!("{}: done, skipped", s.name);
        } else {
            queue.push(i);
        }
    }
    queue.reverse();
    tracing::info!(
        "sweep: {} scenarios, {} to run, {jobs} at a time with {threads} threads each",
        scenarios.len(),
        queue.len()
    );
    let mut running: Vec<Running> = Vec::new();
    let mut failed: Vec<String> = Vec::new();
    let mut stopping = false;
    while !queue.is_empty() || !running.is_empty() {
        if crate::pipeline::interrupted() && !stopping {
            stopping = true;
            tracing::warn!(
                "sweep interrupted: stopping {} running scenarios",
                running.len()
            );
            for r in &running {
                // SAFETY: sending a signal to our own child by its pid.
                unsafe {
                    libc::kill(r.child.id() as libc::pid_t, libc::SIGTERM);
                }
            }
            queue.clear();
        }
        while !stopping && running.len() < jobs {
            let Some(i) = queue.pop() else { break };
            let s = &scenarios[i];
            let mut status = Status::read(s.dir()).unwrap_or_default();
            let (child, what) = spawn(s, &mut status, threads, &opts.exe)?;
            tracing::info!("{}: started ({what})", s.name);
            running.push(Running {
                index: i,
                child,
                started: Instant::now(),
                status,
            });
        }
        let mut k = 0;
        while k < running.len() {
            if let Some(code) = running[k].child.try_wait()? {
                let r = running.swap_remove(k);
                let s = &scenarios[r.index];
                let st = finish(s, r, code.code(), stopping)?;
                tracing::info!("{}: {} ({code}, {:.1} s)", s.name, st.state, st.wall_s);
                if st.state == "failed" {
                    failed.push(format!(
                        "{} (see {})",
                        s.name,
                        s.dir().join("run.log").display()
                    ));
                }
            } else {
                k += 1;
            }
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let paths = table::write(scenarios, dir, &opts.name)?;
    tracing::info!("summary: {}", paths.join(", "));
    if stopping {
        bail!(
            "the sweep was interrupted; run the same `runup sweep` again to resume it (finished \
             scenarios are skipped, interrupted ones resume from their checkpoints)"
        );
    }
    if !failed.is_empty() {
        bail!(
            "{} of {} scenarios failed: {}",
            failed.len(),
            scenarios.len(),
            failed.join(", ")
        );
    }
    Ok(())
}
