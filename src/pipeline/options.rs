//! How to run: the options of [`run`](super::run).

use runup_solver::Comm;
use runup_state::Checkpoint;
use runup_writers::OutputSink;
use std::path::PathBuf;
use std::sync::atomic::AtomicU64;
use std::sync::Arc;

/// How to run.
pub struct RunOptions {
    /// Output folder (created).
    pub out_dir: PathBuf,
    /// Stop at this simulated time instead of the scene's end time.
    pub until: Option<f64>,
    /// Solver threads (0: all cores).
    pub threads: usize,
    /// Show a progress bar (else log a line every 10 s).
    pub progress: bool,
    /// Extra sinks fed by the writer thread (post-processors, tests).
    pub extra_sinks: Vec<Box<dyn OutputSink>>,
    /// Frames that may wait for the writer before new ones are skipped.
    pub frame_queue: usize,
    /// Records (diagnostics rows, gauge, probe and load samples) that may wait for the writer
    /// before the run stops with a checkpoint and an error (they are never dropped, and the
    /// diagnostics thread never waits for the writer).
    pub record_spill: usize,
    /// Continue from this checkpoint (of the same scene) instead of the initial state.
    pub resume: Option<Checkpoint>,
    /// Also write the log, as an MCAP stream closed chunk by chunk after every frame, here
    /// (`runup run --frames -`: stdout), named by the string in errors.
    pub frames_stream: Option<(Box<dyn std::io::Write + Send>, String)>,
    /// The ranks of the run, this process being rank 0 (None: one process). The other ranks
    /// run [`crate::ranks::follow_run`].
    pub comm: Option<Box<dyn Comm>>,
    /// Rebalance the ranks' rectangles when one owns more than this × the mean fluid count.
    pub rebalance: f64,
    /// The output folder's lock, when the caller took it first (else the run takes it).
    pub lock: Option<crate::lock::OutputLock>,
    /// Check after every step that each particle is owned by exactly one rank and that
    /// owned + lost is the count at the start (`--census`; one all-gather a step).
    pub census: bool,
    /// A counter the solver thread sets to its step count after every step (a caller's own
    /// progress display; the back-pressure tests watch it while a sink is stalled).
    pub step_counter: Option<Arc<AtomicU64>>,
}

impl RunOptions {
    /// Defaults: `out/`, the scene's end time, all cores, no progress bar, no extra sinks.
    pub fn new(out_dir: impl Into<PathBuf>) -> Self {
        Self {
            out_dir: out_dir.into(),
            until: None,
            threads: 0,
            progress: false,
            extra_sinks: Vec::new(),
            frame_queue: 2,
            record_spill: 1_000_000,
            resume: None,
            frames_stream: None,
            comm: None,
            rebalance: 1.2,
            lock: None,
            census: false,
            step_counter: None,
        }
    }
}
