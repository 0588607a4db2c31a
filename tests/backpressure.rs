//! The solver never blocks on I/O: a writer stalled for seconds (a sink that does not take its
//! records, as a disk that hangs or a `--frames` reader that does not read) leaves the solver
//! stepping, every diagnostics row arrives in the end, and past the spill limit the run stops
//! with a checkpoint and an error instead of holding more.

mod common;

use runup::pipeline::{run, RunOptions};
use runup_state::DiagnosticsRecord;
use runup_writers::{OutputSink, WriteError};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The old channels held 4096 records and 64 snapshots: a writer stalled for more blocked the
/// solver.
const OLD_CAPACITY: u64 = 4096 + 64;

/// A small 3D dam break sampled at every step (the interval is below every dt, ~2.3e-4 s
/// here, and above a tenth of the largest, so one row per step).
fn every_step_scene(end_time: f64) -> String {
    common::tank(
        [0.4, 0.05, 0.25],
        [[0.0, 0.0, 0.0], [0.1, 0.05, 0.2]],
        0.0125,
        end_time,
        "",
    )
    .replace(
        &format!("diagnostics_interval = {}", end_time / 50.0),
        "diagnostics_interval = 5e-5",
    )
}

/// Holds the writer thread on its first record until `release` says so (or 300 s pass), then
/// takes every record. Records what the solver's step counter read when it let go.
struct StalledSink {
    steps: Arc<AtomicU64>,
    release: fn(u64, Duration) -> bool,
    released_at: Arc<Mutex<Option<(u64, bool)>>>,
    rows: Arc<Mutex<Vec<u64>>>,
}

impl OutputSink for StalledSink {
    fn record(&mut self, rec: &DiagnosticsRecord) -> Result<(), WriteError> {
        let mut at = self.released_at.lock().unwrap();
        if at.is_none() {
            let t0 = Instant::now();
            let (mut last, mut since) = (0, Instant::now());
            let timed_out = loop {
                std::thread::sleep(Duration::from_millis(20));
                let s = self.steps.load(Ordering::Relaxed);
                if s != last {
                    (last, since) = (s, Instant::now());
                }
                if (self.release)(s, since.elapsed()) {
                    break false;
                }
                if t0.elapsed() > Duration::from_secs(300) {
                    break true;
                }
            };
            *at = Some((last, timed_out));
        }
        self.rows.lock().unwrap().push(rec.step);
        Ok(())
    }
    fn finish(&mut self) -> Result<(), WriteError> {
        Ok(())
    }
}

struct Stall {
    steps: Arc<AtomicU64>,
    released_at: Arc<Mutex<Option<(u64, bool)>>>,
    rows: Arc<Mutex<Vec<u64>>>,
}

fn stalled(opts: &mut RunOptions, release: fn(u64, Duration) -> bool) -> Stall {
    let st = Stall {
        steps: Arc::new(AtomicU64::new(0)),
        released_at: Arc::new(Mutex::new(None)),
        rows: Arc::new(Mutex::new(Vec::new())),
    };
    opts.threads = 1;
    opts.step_counter = Some(Arc::clone(&st.steps));
    opts.extra_sinks.push(Box::new(StalledSink {
        steps: Arc::clone(&st.steps),
        release,
        released_at: Arc::clone(&st.released_at),
        rows: Arc::clone(&st.rows),
    }));
    st
}

#[test]
fn a_stalled_writer_never_stops_the_solver_and_every_row_arrives() {
    let dir = tempfile::tempdir().unwrap();
    let mut o = RunOptions::new(dir.path());
    // Let go once the solver is 5,000 steps on (more rows than the old channels held), or
    // once it has stood still for 3 s (stopped: the assertion below then fails).
    let st = stalled(&mut o, |steps, still| {
        steps >= 5_000 || still > Duration::from_secs(3)
    });
    let s = run(common::scene(&every_step_scene(1.5)), o).unwrap();
    let (at, timed_out) = st.released_at.lock().unwrap().unwrap();
    assert!(
        !timed_out,
        "the solver stopped at step {at} while the writer was stalled"
    );
    assert!(at >= 5_000, "released at step {at}");
    // Loss budget: none (measured 0), and the run reached its end.
    common::assert_losses(&common::summary_losses(dir.path()), 0, "stalled writer");
    assert_eq!(s.exit_reason, "completed");
    // Every row arrived, in order: one per step, from step 0 to the last.
    let rows = st.rows.lock().unwrap().clone();
    assert_eq!(rows.len() as u64, s.diagnostics_rows);
    assert_eq!(rows, (0..=s.steps).collect::<Vec<_>>());
    let csv = std::fs::read_to_string(dir.path().join("diagnostics.csv")).unwrap();
    assert_eq!(csv.lines().count() as u64, s.steps + 2);
    // The records queued behind the stalled sink exceeded what the old channels could hold.
    assert!(
        s.record_queue_peak as u64 > OLD_CAPACITY,
        "peak {}",
        s.record_queue_peak
    );
    assert!(s.records_spilled > 0);
    println!(
        "released at step {at} of {}; {} rows; record queue peak {}, spilled {}",
        s.steps, s.diagnostics_rows, s.record_queue_peak, s.records_spilled
    );
}

#[test]
fn past_the_spill_limit_the_run_stops_with_a_checkpoint_and_loses_no_row() {
    let dir = tempfile::tempdir().unwrap();
    let mut o = RunOptions::new(dir.path());
    o.record_spill = 300;
    // Let go once the solver has stood still for a second past 300 steps (it has halted).
    let st = stalled(&mut o, |steps, still| {
        steps >= 300 && still > Duration::from_secs(1)
    });
    let err = run(common::scene(&every_step_scene(10.0)), o).unwrap_err();
    let msg = format!("{err:#}");
    assert!(msg.contains("fell 300 records behind"), "{msg}");
    assert!(msg.contains("runup resume"), "{msg}");
    let (at, timed_out) = st.released_at.lock().unwrap().unwrap();
    assert!(!timed_out);
    // It stopped soon after the limit: one row a step, 300 queued behind the first. The
    // solver sees the halt once the diagnostics thread has turned snapshot 300 into a record,
    // and runs ahead of that thread by the snapshots in flight: 0–2 on an idle machine, 5
    // seen with the whole suite running, bounded here by the snapshot queue's depth (64).
    assert!((300..=364).contains(&at), "halted at step {at}");
    // Every row up to the halt arrived (none dropped), in the CSV too.
    let rows = st.rows.lock().unwrap().clone();
    assert_eq!(rows, (0..=at).collect::<Vec<_>>());
    let csv = std::fs::read_to_string(dir.path().join("diagnostics.csv")).unwrap();
    assert_eq!(csv.lines().count() as u64, at + 2);
    // The final checkpoint, to resume from, is of the halting step.
    let ck = runup_writers::newest_checkpoint(dir.path()).expect("a checkpoint");
    let c = runup_writers::read_checkpoint(&ck).unwrap();
    assert_eq!(c.step, at);
    // Loss budget: none (measured 0), and no non-finite particle in the checkpoint.
    common::assert_losses(&c.losses, 0, "halted by the spill limit");
    assert!(c.particles.vel.iter().flatten().all(|v| v.is_finite()));
}
