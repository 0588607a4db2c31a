//! The whole process's peak resident memory per particle (issue #31): DualSPHysics' 3D dam
//! break as shipped (`configs/dam_break_dsph.toml`, docs/performance.md "Against
//! DualSPHysics"), run as a user runs it, with frames and checkpoints on the way, one thread;
//! and the peak `runup check` expects for it.

use std::process::Command;

/// The scene's overrides: 17 steps; a frame, a diagnostics row and a checkpoint at 0.001 s and
/// at the end; no particle may be lost.
const SETS: [&str; 5] = [
    "run.end_time=0.0015",
    "run.diagnostics_interval=0.0005",
    "run.frame_interval=0.001",
    "checkpoint.interval=0.001",
    "solver.max_lost_fraction=0",
];

/// Peak RSS per particle (fluid and boundary), the fixed ~20 MiB of code, stacks and zstd
/// contexts included: measured 336 B (98.0–98.3 MiB for 306,122 particles, 2026-12-25; 347 B
/// while the log's clouds were packed apart and copied into the message, 350 B while the MCAP
/// writer kept the walls' cloud buffers; 584 B before the checkpoints shared
/// the snapshots' particles and stopped copying zero rates).
const BUDGET: f64 = 420.0;

#[test]
fn peak_memory_per_particle_stays_in_budget() {
    let dir = tempfile::tempdir().unwrap();
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/dam_break_dsph.toml");
    let out = dir.path().join("out");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_runup"));
    cmd.args(["run", scene, "--threads", "1", "--out"])
        .arg(&out);
    for set in SETS {
        cmd.args(["--set", set]);
    }
    let run = cmd.output().unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "runup run failed: {stderr}");
    let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
    let s: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(s["exit_reason"], "completed");
    assert_eq!(s["particles_lost"], 0, "the budget is no loss");
    assert!(s["checkpoints_written"].as_u64().unwrap() >= 2, "{text}");
    assert!(s["frames_written"].as_u64().unwrap() >= 2, "{text}");
    let diag = std::fs::read_to_string(out.join("diagnostics.csv")).unwrap();
    for line in diag.lines().skip(1) {
        for v in line.split(',').filter_map(|v| v.parse::<f64>().ok()) {
            assert!(v.is_finite(), "non-finite diagnostics: {line}");
        }
    }
    let p = &s["particles"];
    let total = ["fluid", "boundary", "piston"]
        .iter()
        .map(|k| p[k].as_u64().unwrap())
        .sum::<u64>() as f64;
    assert!(total > 3.0e5, "{total} particles");
    let peak = s["peak_rss_bytes"].as_u64().unwrap() as f64;
    if peak == 0.0 {
        panic!("peak_rss_bytes is 0: /proc/self/status unreadable on this machine");
    }
    let per = peak / total;
    assert!(
        per <= BUDGET,
        "peak RSS {:.1} MiB = {per:.0} B per particle, over the budget of {BUDGET} B",
        peak / (1u64 << 20) as f64
    );
    // `runup check` states what the run will reach: measured 97.3 MiB expected against
    // 98.0–98.3 MiB (−1%); bound ±15% (the fixed ~20 MiB of code and stacks moves by a few MiB between
    // machines and builds).
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_runup"));
    cmd.args(["check", scene]);
    for set in SETS {
        cmd.args(["--set", set]);
    }
    let check = cmd.output().unwrap();
    let text = String::from_utf8_lossy(&check.stdout);
    assert!(check.status.success(), "runup check failed: {text}");
    let expected: f64 = text
        .lines()
        .find_map(|l| l.strip_prefix("expected peak RSS of `runup run`: "))
        .and_then(|l| l.split(" MiB").next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no expected peak RSS in: {text}"));
    let ratio = peak / (1u64 << 20) as f64 / expected;
    assert!(
        (ratio - 1.0).abs() <= 0.15,
        "peak RSS {:.1} MiB against the {expected} MiB `runup check` expects ({ratio:.3})",
        peak / (1u64 << 20) as f64
    );
}
