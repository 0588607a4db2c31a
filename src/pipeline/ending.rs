//! How a run ends: joining its threads on every way out (an error or a panic of any stage
//! included) and naming the error that ends it, so `summary.json` is written on every path.

use super::checkpoint_thread::CheckpointsWritten;
use super::diagnostics_thread::DiagnosticsDone;
use super::progress::Progress;
use super::solver_thread::{SolverOutcome, Waits};
use super::spill::SpillStats;
use super::writer::Written;
use anyhow::{anyhow, Result};
use runup_state::InundationMaps;
use std::any::Any;
use std::sync::atomic::Ordering;
use std::thread::JoinHandle;
use std::time::Duration;

/// What the threads handed back, and the error that ended the run (none: it ended as asked).
pub(super) struct Ended {
    /// The solver's outcome; after a failure of the solver stage, what the progress counters
    /// knew (steps, time) with the state's fields 0 (see `state_known`).
    pub outcome: SolverOutcome,
    /// Whether `outcome` holds the final state (false when the solver stage failed).
    pub state_known: bool,
    pub diagnostics_busy: Duration,
    pub maps: Option<InundationMaps>,
    /// How the diagnostics thread's record queue was used.
    pub records_queue: SpillStats,
    pub checkpoints: CheckpointsWritten,
    pub written: Written,
    /// The first error by cause: the solver's, else the writer's, else the checkpoint
    /// thread's, else a panic of the diagnostics thread.
    pub error: Option<anyhow::Error>,
}

/// The handles of a run's threads.
pub(super) struct Threads {
    pub solver: JoinHandle<Result<SolverOutcome>>,
    pub diagnostics: JoinHandle<DiagnosticsDone>,
    pub checkpoints: JoinHandle<Result<CheckpointsWritten>>,
    pub writer: JoinHandle<(Written, Result<()>)>,
}

/// Joins every thread (each ends once the one upstream of it has: a failed stage drops its
/// channels) and collects what they did and the error that ended the run.
pub(super) fn join(threads: Threads, progress: &Progress) -> Ended {
    let Threads {
        solver,
        diagnostics,
        checkpoints,
        writer,
    } = threads;
    let solver = flatten(solver.join(), "solver");
    let diagnostics = diagnostics.join().map_err(|p| panicked(p, "diagnostics"));
    let checkpoints = flatten(checkpoints.join(), "checkpoint");
    let (written, writer) = match writer.join() {
        Ok((w, r)) => (w, r),
        Err(p) => (Written::default(), Err(panicked(p, "writer"))),
    };
    let mut errors = Vec::new();
    let state_known = solver.is_ok();
    let outcome = solver.unwrap_or_else(|e| {
        errors.push(e);
        unknown_outcome(progress)
    });
    errors.extend(writer.err());
    let checkpoints = checkpoints.unwrap_or_else(|e| {
        errors.push(e);
        CheckpointsWritten::default()
    });
    let diagnostics = diagnostics.unwrap_or_else(|e| {
        errors.push(e);
        DiagnosticsDone {
            busy: Duration::ZERO,
            maps: None,
            records: SpillStats::default(),
        }
    });
    let mut errors = errors.into_iter();
    let error = errors.next();
    for later in errors {
        tracing::warn!("also: {later:#}");
    }
    Ended {
        outcome,
        state_known,
        diagnostics_busy: diagnostics.busy,
        maps: diagnostics.maps,
        records_queue: diagnostics.records,
        checkpoints,
        written,
        error,
    }
}

fn flatten<T>(joined: std::thread::Result<Result<T>>, thread: &str) -> Result<T> {
    joined.map_err(|p| panicked(p, thread))?
}

/// The error of a panicked thread, with the panic's message.
fn panicked(payload: Box<dyn Any + Send>, thread: &str) -> anyhow::Error {
    let what = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "no message".into());
    anyhow!("the {thread} thread panicked: {what}")
}

/// What is known of the solver's run when its stage failed: the steps and time it reported.
fn unknown_outcome(p: &Progress) -> SolverOutcome {
    SolverOutcome {
        ranks: 1,
        exchange: Default::default(),
        steps: p.steps.load(Ordering::Relaxed),
        time: p.time_us.load(Ordering::Relaxed) as f64 * 1e-6,
        losses: Default::default(),
        fluid_start: 0,
        over_budget: false,
        max_lost_fraction: 0.0,
        fluid: 0,
        hash: 0,
        neighbours: 0.0,
        skipped: 0,
        waits: Waits::default(),
        snapshots: SpillStats::default(),
        wall: Duration::ZERO,
        steps_run: 0,
    }
}
