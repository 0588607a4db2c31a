//! Faults end cleanly: a sink's error or a panic of the writer thread, a log that outgrows
//! a file size limit (as a full disk would refuse it) and checkpoints that cannot be written
//! each end the run (or let it go on) with `run.mcap` finished as far as the disk allows, the
//! last good checkpoint intact, no temporary file left and `summary.json` naming the reason.

mod common;

use runup::pipeline::{run, RunOptions};
use runup_state::{DiagnosticsRecord, Snapshot};
use runup_writers::{log_info, newest_checkpoint, read_checkpoint, OutputSink, WriteError};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

fn s(p: &Path) -> String {
    p.to_str().unwrap().to_string()
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// `runup ARGS`, its files limited to `limit` bytes each (RLIMIT_FSIZE, as `ulimit -f`): a
/// write beyond it fails with EFBIG, as a full disk's fails with ENOSPC.
fn runup_limited(args: &[&str], limit: Option<u64>) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_runup"));
    cmd.args(args).args(["--threads", "1"]);
    if let Some(n) = limit {
        // SAFETY: setrlimit is async-signal-safe; the closure allocates nothing.
        unsafe {
            cmd.pre_exec(move || {
                let r = libc::rlimit {
                    rlim_cur: n,
                    rlim_max: n,
                };
                if libc::setrlimit(libc::RLIMIT_FSIZE, &r) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                Ok(())
            });
        }
    }
    cmd.output().unwrap()
}

/// The scene file and an uninterrupted run of it (`ref/`), made once for the tests here.
fn reference() -> &'static (tempfile::TempDir, PathBuf) {
    static REF: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    REF.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let scene = dir.path().join("scene.toml");
        std::fs::write(&scene, common::checkpointed_piston_tank()).unwrap();
        let out = runup_limited(
            &["run", &s(&scene), "--out", &s(&dir.path().join("ref"))],
            None,
        );
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        (dir, scene)
    })
}

/// Temporary files left in `dir`.
fn temps(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect()
}

/// Every message of the log file at `path` up to `t` \[ns\], as (log time, topic), sorted.
fn instants_upto(path: &Path, t: u64) -> Vec<(u64, String)> {
    let mut all = Vec::new();
    runup_writers::read_run_log(&[path.to_path_buf()], |m| {
        if m.log_time <= t && m.topic != "/inundation" {
            all.push((m.log_time, m.topic.to_string()));
        }
        Ok(())
    })
    .unwrap();
    all.sort();
    all
}

/// The log outgrows a 400 kB file size limit at about t = 0.13 s, after three checkpoints
/// (190 kB each, within it): the run ends with the error, the log holds every message up to
/// the newest checkpoint, which resumes to the uninterrupted run's state.
#[test]
fn a_log_that_outgrows_a_file_size_limit_ends_the_run_cleanly() {
    let (dir, scene) = reference();
    let out = dir.path().join("fsize");
    let o = runup_limited(&["run", &s(scene), "--out", &s(&out)], Some(400_000));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(
        err.contains("error: cannot write MCAP log") && err.contains("File too large"),
        "{err}"
    );
    let sum = summary(&out);
    let reason = sum["exit_reason"].as_str().unwrap();
    assert!(
        reason.starts_with(&format!(
            "error: cannot write MCAP log {}",
            s(&out.join("run.mcap"))
        )) && reason.contains("File too large (os error 27)"),
        "{reason}"
    );
    assert!(sum["sim_time"].as_f64().unwrap() < 0.2, "{sum}");
    assert_eq!(temps(&out), Vec::<String>::new());
    let ck = newest_checkpoint(&out).unwrap();
    let c = read_checkpoint(&ck).unwrap();
    assert!(c.time > 0.07, "newest checkpoint at t = {} s", c.time);
    let t = runup_writers::sim_time_nanos(c.time);
    let reference = dir.path().join("ref");
    assert_eq!(
        instants_upto(&out.join("run.mcap"), t),
        instants_upto(&reference.join("run.mcap"), t)
    );
    let o = runup_limited(&["resume", &s(&ck)], None);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        summary(&out)["final_state_hash"],
        summary(&reference)["final_state_hash"]
    );
}

/// Checkpoints of 190 kB under a 100 kB file size limit: each fails and is logged, the run
/// goes on to the end (the log, without frames, fits), the checkpoints of the run before stay
/// as they were, no temporary file is left, and the failure of the last checkpoint is the
/// run's error.
#[test]
fn checkpoints_that_cannot_be_written_leave_the_last_good_one() {
    let (dir, _) = reference();
    let scene = dir.path().join("no-frames.toml");
    std::fs::write(
        &scene,
        common::checkpointed_piston_tank().replace("frame_interval = 0.01", "frame_interval = 0.0"),
    )
    .unwrap();
    let out = dir.path().join("ck-fail");
    let o = runup_limited(
        &["run", &s(&scene), "--out", &s(&out), "--until", "0.08"],
        None,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let before: Vec<(PathBuf, Vec<u8>)> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "runup"))
        .map(|p| {
            let b = std::fs::read(&p).unwrap();
            (p, b)
        })
        .collect();
    assert_eq!(before.len(), 2, "{before:?}");
    let ck = newest_checkpoint(&out).unwrap();
    let o = runup_limited(&["resume", &s(&ck)], Some(100_000));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.matches("not written").count() >= 3, "{err}");
    let sum = summary(&out);
    let reason = sum["exit_reason"].as_str().unwrap();
    assert!(
        reason.starts_with("error: the last checkpoint (t = 0.2")
            && reason.contains("could not be written")
            && reason.contains("File too large"),
        "{reason}"
    );
    let want = summary(&dir.path().join("ref"));
    assert_eq!(sum["steps"], want["steps"]);
    assert_eq!(sum["final_state_hash"], want["final_state_hash"]);
    assert_eq!(sum["checkpoints_written"], 0);
    assert_eq!(temps(&out), Vec::<String>::new());
    let mut after: Vec<PathBuf> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "runup"))
        .collect();
    after.sort();
    assert_eq!(after.len(), 2);
    for (p, b) in &before {
        assert_eq!(&std::fs::read(p).unwrap(), b, "{} changed", p.display());
    }
    // The resumed part's log is finished: summary and footer.
    let step = read_checkpoint(&ck).unwrap().step;
    let log = out.join(format!("run-from-{step:012}.mcap"));
    let info = log_info(&std::fs::read(&log).unwrap(), &log).unwrap();
    assert!(info.whole(), "{info:?}");
}

/// Fails on its `fail_at`-th record (counted from 1), or panics there.
struct Faulty {
    records: u64,
    fail_at: u64,
    panic: bool,
}

impl OutputSink for Faulty {
    fn frame(&mut self, _: &Snapshot) -> Result<(), WriteError> {
        Ok(())
    }
    fn record(&mut self, _: &DiagnosticsRecord) -> Result<(), WriteError> {
        self.records += 1;
        if self.records < self.fail_at {
            return Ok(());
        }
        if self.panic {
            panic!("the faulty sink panicked on purpose");
        }
        Err(WriteError::Io {
            path: "faulty".into(),
            source: std::io::Error::other("no space left, on purpose"),
        })
    }
    fn finish(&mut self) -> Result<(), WriteError> {
        Ok(())
    }
}

/// A sink's error on the 20th record, and a panic of the writer thread there: the run ends
/// with that error, `run.mcap` is finished (summary and footer) with the 20 records every
/// sink before it took, and `summary.json` names the error.
#[test]
fn a_sinks_error_or_panic_ends_the_run_with_a_finished_log_and_a_summary() {
    let dir = tempfile::tempdir().unwrap();
    for (panic, want) in [
        (false, "cannot write faulty: no space left, on purpose"),
        (
            true,
            "the writer thread panicked: the faulty sink panicked on purpose",
        ),
    ] {
        let out = dir.path().join(format!("panic-{panic}"));
        let mut o = RunOptions::new(&out);
        o.extra_sinks.push(Box::new(Faulty {
            records: 0,
            fail_at: 20,
            panic,
        }));
        let scene = common::scene(&common::checkpointed_piston_tank());
        let err = format!("{:#}", run(scene, o).unwrap_err());
        assert_eq!(err, want);
        let sum = summary(&out);
        assert_eq!(sum["exit_reason"], format!("error: {want}"));
        assert!(sum["sim_time"].as_f64().unwrap() < 0.2, "{sum}");
        let log = out.join("run.mcap");
        let info = log_info(&std::fs::read(&log).unwrap(), &log).unwrap();
        assert!(info.whole(), "panic {panic}: {info:?}");
        assert_eq!(info.topic("/diagnostics").unwrap().messages, 20);
        assert_eq!(temps(&out), Vec::<String>::new());
    }
}
