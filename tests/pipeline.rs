//! The pipeline end to end: determinism across thread counts, back-pressure from a slow sink,
//! and the files a run writes.

mod common;

use runup::pipeline::{run, RunOptions};
use runup_state::{DiagnosticsRecord, Snapshot};
use runup_writers::{OutputSink, WriteError};
use std::sync::{Arc, Mutex};

fn small_dam_break(frame_interval: f64) -> String {
    common::tank(
        [0.4, 0.05, 0.25],
        [[0.0, 0.0, 0.0], [0.1, 0.05, 0.2]],
        0.0125,
        0.1,
        "[solver.viscosity]\nalpha = 0.02\n",
    )
    .replace(
        "frame_interval = 0.0",
        &format!("frame_interval = {frame_interval}"),
    )
}

#[test]
fn one_and_two_threads_give_the_same_state() {
    let dir = tempfile::tempdir().unwrap();
    let mut hashes = Vec::new();
    for threads in [1, 2] {
        let mut o = RunOptions::new(dir.path().join(format!("t{threads}")));
        o.threads = threads;
        let s = run(common::scene(&small_dam_break(0.02)), o).unwrap();
        common::assert_losses(&s.losses, 0, "one_and_two_threads_give_the_same_state"); // measured: 0
        assert!(s.steps > 100, "{} steps", s.steps);
        hashes.push((s.final_state_hash.clone(), s.steps));
    }
    assert_eq!(hashes[0], hashes[1]);
    // The diagnostics rows are bitwise identical too.
    let a = std::fs::read_to_string(dir.path().join("t1/diagnostics.csv")).unwrap();
    let b = std::fs::read_to_string(dir.path().join("t2/diagnostics.csv")).unwrap();
    assert_eq!(a, b);
}

/// Takes 100 ms per frame and counts records.
struct SlowSink {
    frames: Arc<Mutex<u64>>,
    records: Arc<Mutex<Vec<f64>>>,
}

impl OutputSink for SlowSink {
    fn frame(&mut self, _: &Snapshot) -> Result<(), WriteError> {
        std::thread::sleep(std::time::Duration::from_millis(100));
        *self.frames.lock().unwrap() += 1;
        Ok(())
    }
    fn record(&mut self, rec: &DiagnosticsRecord) -> Result<(), WriteError> {
        self.records.lock().unwrap().push(rec.sim_time);
        Ok(())
    }
    fn finish(&mut self) -> Result<(), WriteError> {
        Ok(())
    }
}

#[test]
fn slow_sink_skips_frames_but_never_diagnostics() {
    let dir = tempfile::tempdir().unwrap();
    let frames = Arc::new(Mutex::new(0));
    let records = Arc::new(Mutex::new(Vec::new()));
    let mut o = RunOptions::new(dir.path());
    o.threads = 1;
    o.frame_queue = 1;
    o.extra_sinks.push(Box::new(SlowSink {
        frames: Arc::clone(&frames),
        records: Arc::clone(&records),
    }));
    // A frame every step-ish (1 ms of simulated time), 0.1 s: ~100 frames offered.
    let s = run(common::scene(&small_dam_break(0.001)), o).unwrap();
    common::assert_losses(&s.losses, 0, "slow_sink_skips_frames_but_never_diagnostics"); // measured: 0
    println!(
        "written {} skipped {} rows {}",
        s.frames_written, s.frames_skipped, s.diagnostics_rows
    );
    assert!(s.frames_skipped > 0, "nothing was skipped");
    assert_eq!(s.frames_written, *frames.lock().unwrap());
    assert!(s.frames_written + s.frames_skipped >= 100);
    // Every diagnostics instant is present: t = 0, 0.002, ..., 0.1 (51 rows), in order.
    let rows = records.lock().unwrap().clone();
    assert_eq!(rows.len(), 51, "{rows:?}");
    assert_eq!(s.diagnostics_rows, 51);
    for (k, t) in rows.iter().enumerate() {
        assert!((t - k as f64 * 0.002).abs() < 2e-3, "row {k} at t = {t}");
    }
    let csv = std::fs::read_to_string(dir.path().join("diagnostics.csv")).unwrap();
    assert_eq!(csv.lines().count(), 52);
    assert!(s.solver_wait_s < 1.0, "solver waited {} s", s.solver_wait_s);
}

#[test]
fn run_writes_a_readable_mcap_and_summary() {
    let dir = tempfile::tempdir().unwrap();
    let s = run(
        common::scene(&small_dam_break(0.02)),
        RunOptions::new(dir.path()),
    )
    .unwrap();
    common::assert_losses(&s.losses, 0, "run_writes_a_readable_mcap_and_summary"); // measured: 0
    let bytes = std::fs::read(dir.path().join("run.mcap")).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("indexed summary");
    let topics: Vec<String> = summary.channels.values().map(|c| c.topic.clone()).collect();
    for t in ["/particles", "/boundary", "/diagnostics"] {
        assert!(topics.iter().any(|x| x == t), "{t} missing from {topics:?}");
    }
    let stats = summary.stats.expect("statistics");
    let n_frames = mcap::MessageStream::new(&bytes)
        .unwrap()
        .filter(|m| m.as_ref().unwrap().channel.topic == "/particles")
        .count() as u64;
    assert_eq!(n_frames, s.frames_written);
    // One /boundary message and one /inundation grid (over the tank's floor).
    assert_eq!(
        stats.message_count,
        s.frames_written + s.diagnostics_rows + 2
    );
    assert!(topics.iter().any(|x| x == "/inundation"), "{topics:?}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(json["exit_reason"], "completed");
    assert_eq!(json["final_state_hash"], s.final_state_hash);
    assert!((json["sim_time"].as_f64().unwrap() - 0.1).abs() < 1e-12);
}

/// The pair passes' x86-64-v3 copy (picked at run time on CPUs with AVX2 and FMA) and the
/// baseline copy (`solver.simd = "portable"`) give bitwise identical states: same operations in
/// the same order, only other instructions. On a CPU without AVX2 both runs take the
/// baseline copy and the test still holds.
#[test]
fn cpu_specific_pair_code_gives_the_same_bits() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("scene.toml");
    std::fs::write(&scene, small_dam_break(0.0)).unwrap();
    let mut hashes = Vec::new();
    for cpu in [common::Cpu::Best, common::Cpu::Baseline] {
        let out = dir.path().join(format!("{cpu:?}"));
        let args = ["--until", "0.05", "--threads", "1"];
        let (hash, steps) = common::run_on_cpu(&scene, &out, &args, cpu);
        assert!(steps > 50, "{steps} steps");
        hashes.push(hash);
    }
    assert_eq!(hashes[0], hashes[1]);
}
