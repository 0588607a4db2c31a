//! The pipeline: which thread runs which stage, the channels between them, and what happens
//! under back-pressure.
//!
//! ```text
//!  solver thread ──(Arc<Snapshot> | Checkpoint, spill queue)──▶ diagnostics thread ──(records, spill
//!        │                                                            │  gauges, inundation)──▶ writer thread
//!        │                                                            └──(Checkpoint + sections)──▶ checkpoint thread
//!        └────────(Arc<Snapshot>, bounded, try_send: skipped when full)──────────────────────────▶ writer thread
//! ```
//! - The solver owns the particles. At each diagnostics instant it sends a snapshot that is
//!   never dropped and never waited for: the snapshots and records travel through spill
//!   queues (`spill.rs`) that hold what the next stage has not taken, up to a stated limit at
//!   which the run stops with a checkpoint and an error. At each frame instant it offers a
//!   snapshot to the writer with `try_send`: if the writer is behind, the frame is skipped and
//!   counted.
//! - The diagnostics thread turns snapshots into records, gauge and probe samples, the fixed
//!   solids' pressure loads and inundation accumulators (each on its own schedule); the writer thread writes them to every sink (CSV,
//!   MCAP, extras) and frames to the sinks that take frames. At the end the diagnostics thread
//!   hands the inundation maps to the writer, and the main thread writes the figures and
//!   `report.md`.
//! - Checkpoints travel from the solver through the diagnostics thread, in order with the
//!   snapshots, so the diagnostics stage attaches its accumulators as of the same step; it
//!   forwards them to the checkpoint thread, and asks the writer (in order with the records)
//!   to sync the outputs up to that step: the writer writes the frames already queued, closes
//!   the MCAP chunk and syncs every file, and the checkpoint thread commits (renames) the
//!   checkpoint only after the writer's answer. So a checkpoint on disk implies the log and
//!   the CSVs up to its step are. The solver never waits for a checkpoint: while one is still
//!   on its way, being written or waiting for the writer's sync, the next is deferred.
//! - The `--frames` stream is detachable: if its reader goes away (broken pipe), streaming
//!   stops with a warning and the run goes on. Every frame sink (MCAP, the stream, VTU) gets
//!   the same frames: one skipped is skipped in all.
//! - Shutdown: the solver drops its senders when done; each stage drains and ends. The first
//!   error of any stage (or a panic of its thread) ends the run: the stages downstream drain
//!   and end, those upstream find their channel closed and end, the writer still finishes every
//!   sink (the MCAP summary and footer, as far as the disk allows), and `summary.json` is
//!   written with `exit_reason = "error: …"` before the error is returned.

mod checkpoint_thread;
mod diagnostics_restore;
mod diagnostics_thread;
mod ending;
mod losses;
mod messages;
mod options;
mod progress;
mod signals;
mod sinks;
mod solver_thread;
mod spill;
mod summary;
mod writer;

pub use losses::LossesExceeded;
pub use options::RunOptions;
pub use signals::{install_signal_handlers, interrupted, interrupting_signal, preparing};
pub use sinks::mcap_options;
pub use summary::{Counts, Summary};

use crate::process::{cpu_time, thread_pool};
use anyhow::{Context, Result};
use crossbeam_channel::bounded;
use messages::{CheckpointJob, FromDiagnostics, ToDiagnostics};
use progress::{report_progress, Progress};
use runup_scene::Prepared;
use runup_state::{Kind, Snapshot};
use runup_writers::CheckpointWriter;
use std::sync::atomic::AtomicUsize;
use std::sync::Arc;

/// Snapshots the diagnostics stage may fall behind before they count as spilled (held in
/// memory; the solver never waits: up to [`solver_thread::SNAPSHOT_SPILL_BYTES`]).
const DIAG_QUEUE: usize = 64;
/// Records queued for the writer before they count as spilled (up to
/// [`RunOptions::record_spill`]).
const RECORD_QUEUE: usize = 4096;

/// Runs a prepared scene to the end (or `--until`) and writes `diagnostics.csv`, `run.mcap`
/// (`run-from-STEP.mcap` when resuming), VTU files if asked in `vtu/` (`vtu-from-STEP/`),
/// checkpoints and `summary.json` into the output folder.
pub fn run(prepared: Prepared, mut opts: RunOptions) -> Result<Summary> {
    let out = opts.out_dir.clone();
    std::fs::create_dir_all(&out)
        .with_context(|| format!("cannot create output folder {}", out.display()))?;
    // Held to the end of the run: a second run into this folder is refused.
    let _lock = match opts.lock.take() {
        Some(l) => l,
        None => crate::lock::OutputLock::acquire(&out)?,
    };
    let scene = prepared.scene.clone();
    let end = scene.run.end_time;
    // `--until` stops at the first step that reaches it without shortening that step, so a
    // run stopped there and resumed is bitwise the run that never stopped.
    let stop = opts.until.map_or(end, |u| u.min(end));
    let frame_dt = scene.run.frame_interval();
    let ck_cfg = scene.checkpoint.clone();
    let p0 = &prepared.generated.particles;
    let counts = Counts {
        fluid: p0.count(Kind::Fluid),
        boundary: p0.count(Kind::Boundary),
        piston: p0.count(Kind::Piston),
    };
    let resume = opts.resume.take();
    let (mut stage, initial_potential, has_gauges) =
        runup_scene::diagnostics_stage(&prepared, resume.as_ref().map(|c| c.initial_potential))?;
    // Snapshots reach the diagnostics stage often enough for each of its products.
    let diag_dt = stage.snapshot_interval();
    diagnostics_restore::restore(&mut stage, &resume)?;
    let (sinks, mcap_path) = sinks::open(&prepared, &out, &resume, &stage, has_gauges, &mut opts)?;

    let (pool, threads) = thread_pool(opts.threads, "runup-solver")?;

    let halt = Arc::new(spill::Halt::default());
    let (diag_tx, diag_rx) =
        spill::spill::<ToDiagnostics>(DIAG_QUEUE, usize::MAX, solver_thread::snapshots_behind);
    let (rec_tx, rec_rx) = spill::spill::<FromDiagnostics>(
        RECORD_QUEUE,
        opts.record_spill,
        diagnostics_thread::records_behind,
    );
    let frame_queue = opts.frame_queue.max(1);
    let (frame_tx, frame_rx) = bounded::<Arc<Snapshot>>(frame_queue + 1);
    let (ck_tx, ck_rx) = bounded::<CheckpointJob>(1);
    let progress = Arc::new(Progress::default());
    let cpu0 = cpu_time();

    // Checkpoints sent by the solver and not yet written (on their way or being written).
    let ck_pending = Arc::new(AtomicUsize::new(0));
    let diag_ck_tx = ck_tx.clone();
    let diag_halt = Arc::clone(&halt);
    let diag_thread = std::thread::Builder::new()
        .name("runup-diagnostics".into())
        .spawn(move || diagnostics_thread::run(stage, diag_rx, rec_tx, diag_ck_tx, diag_halt))?;
    drop(ck_tx);
    let writer_thread = std::thread::Builder::new()
        .name("runup-writer".into())
        .spawn(move || writer::writer(sinks, rec_rx, frame_rx))?;
    let ck_writer = CheckpointWriter::new(&out, ck_cfg.keep, ck_cfg.level);
    let ck_done = Arc::clone(&ck_pending);
    let ck_thread = std::thread::Builder::new()
        .name("runup-checkpoint".into())
        .spawn(move || checkpoint_thread::run(ck_writer, ck_rx, ck_done))?;

    let prog = Arc::clone(&progress);
    let generated = prepared.generated;
    let (comm, rebalance, census) = (opts.comm.take(), opts.rebalance, opts.census);
    let solver_cfg = scene.solver.clone();
    let (scene_text, scene_hash) = (prepared.text.clone(), prepared.hash);
    let job = solver_thread::Job {
        prog,
        pool,
        comm,
        solver_cfg,
        generated,
        resume,
        rebalance,
        census,
        ck_cfg,
        scene_text,
        scene_hash,
        initial_potential,
        stop,
        end,
        frame_dt,
        diag_dt,
        diag_tx,
        frame_tx,
        frame_queue,
        ck_pending,
        halt,
        step_counter: opts.step_counter.take(),
    };
    let solver_thread = std::thread::Builder::new()
        .name("runup-stepper".into())
        .spawn(move || solver_thread::run(job))?;

    report_progress(&progress, stop, counts.fluid, opts.progress);
    let handles = ending::Threads {
        solver: solver_thread,
        diagnostics: diag_thread,
        checkpoints: ck_thread,
        writer: writer_thread,
    };
    let ended = ending::join(handles, &progress);
    summary::summarize(summary::Ends {
        out: &out,
        name: prepared.name,
        hash: prepared.hash,
        sea_level: scene.particles.sea_level,
        counts,
        threads,
        cpu0,
        mcap_path: &mcap_path,
        end,
        stop,
        reference: scene.diagnostics.reference.as_ref().and_then(|p| {
            runup_writers::Reference::read(p)
                .map_err(|e| tracing::warn!("{e}; the report has no reference values"))
                .ok()
        }),
        ended,
    })
}
