//! The pipeline: which thread runs which stage, the channels between them, and what happens
//! under back-pressure.
//!
//! ```text
//!  solver thread ──(Arc<Snapshot> | Checkpoint, bounded, blocking)──▶ diagnostics thread ──(records,
//!        │                                                            │  gauges, inundation)──▶ writer thread
//!        │                                                            └──(Checkpoint + sections)──▶ checkpoint thread
//!        └────────(Arc<Snapshot>, bounded, try_send: skipped when full)──────────────────────────▶ writer thread
//! ```
//! - The solver owns the particles. At each diagnostics instant it sends a snapshot that is
//!   never dropped (the send blocks only if the diagnostics stage is `DIAG_QUEUE` snapshots
//!   behind; the time spent waiting is reported). At each frame instant it offers a snapshot
//!   to the writer with `try_send`: if the writer is behind, the frame is skipped and counted.
//! - The diagnostics thread turns snapshots into records, gauge and probe samples, the fixed
//!   solids' pressure loads and inundation accumulators (each on its own schedule); the writer thread writes them to every sink (CSV,
//!   MCAP, extras) and frames to the sinks that take frames. At the end the diagnostics thread
//!   hands the inundation maps to the writer, and the main thread writes the figures and
//!   `report.md`.
//! - Checkpoints travel from the solver through the diagnostics thread, in order with the
//!   snapshots, so the diagnostics stage attaches its accumulators as of the same step; it
//!   forwards them to the checkpoint thread. The solver never waits for a checkpoint: while one
//!   is still on its way or being written, the next is deferred.
//! - The `--frames` stream is detachable: if its reader goes away (broken pipe), streaming
//!   stops with a warning and the run goes on. Every frame sink (MCAP, the stream, VTU) gets
//!   the same frames: one skipped is skipped in all.
//! - Shutdown: the solver drops its senders when done; each stage drains and ends; the first
//!   error of any stage ends the run with that error.

use crate::ranks::Lead;
use crate::scene::Prepared;
use anyhow::{anyhow, Context, Result};
use crossbeam_channel::{bounded, select, Receiver, TrySendError};
use runup_diagnostics::{
    Diagnostics, Gauges, Inundation, LoadFace, LoadSolid, Loads, ProbeQuantity, Probes, Stage,
};
use runup_solver::{Comm, IntegratorState, SingleRank, SlotRates, Solver};
use runup_state::{
    Checkpoint, DiagnosticsRecord, GaugeSample, InundationMaps, Kind, LoadSample, ProbeSample,
    Snapshot,
};
use runup_writers::{
    CheckpointWriter, DiagnosticsCsv, GaugesCsv, InundationFiles, LoadsCsv, LoadsReference,
    McapLog, McapOptions, OutputSink, PistonBox, ProbeCsv, TerrainMesh, VtuSeries, WriteError,
};
use serde::Serialize;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Set by SIGINT/SIGTERM: the solver finishes its step, writes the final outputs and a
/// checkpoint, and the run ends with exit reason "interrupted".
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(sig: libc::c_int) {
    // Only an atomic swap, and _exit on the second signal: async-signal-safe.
    if INTERRUPTED.swap(true, Ordering::SeqCst) {
        // SAFETY: _exit is async-signal-safe; the user asked twice.
        unsafe { libc::_exit(128 + sig) };
    }
}

/// Whether SIGINT or SIGTERM has arrived (after [`install_signal_handlers`]).
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}

/// Makes SIGINT (Ctrl-C) and SIGTERM stop the run cleanly instead of killing it; a second
/// one exits at once (status 128 + the signal).
pub fn install_signal_handlers() {
    // SAFETY: the handler only stores to an atomic, which is async-signal-safe.
    unsafe {
        libc::signal(libc::SIGINT, on_signal as *const () as libc::sighandler_t);
        libc::signal(libc::SIGTERM, on_signal as *const () as libc::sighandler_t);
    }
}

/// Snapshots the diagnostics stage may fall behind before the solver waits.
const DIAG_QUEUE: usize = 64;
/// Records queued for the writer.
const RECORD_QUEUE: usize = 4096;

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
            resume: None,
            frames_stream: None,
            comm: None,
            rebalance: 1.2,
            lock: None,
        }
    }
}

/// Particle counts at the start.
#[derive(Debug, Clone, Serialize)]
pub struct Counts {
    /// Fluid particles.
    pub fluid: usize,
    /// Fixed boundary particles.
    pub boundary: usize,
    /// Wave-maker particles.
    pub piston: usize,
}

/// `summary.json`: what the run did and where its time went.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// Scene name.
    pub scene: String,
    /// FNV-1a hash of the scene text (after overrides), hex.
    pub scene_hash: String,
    /// runup version.
    pub code_version: String,
    /// Particles at the start.
    pub particles: Counts,
    /// Fluid particles at the end.
    pub fluid_particles_final: usize,
    /// Particles removed because they left the domain.
    pub particles_lost: u64,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time reached \[s\].
    pub sim_time: f64,
    /// Wall-clock time of the stepping loop \[s\].
    pub wall_s: f64,
    /// CPU time of the process (all threads) \[s\].
    pub cpu_s: f64,
    /// Solver threads (per rank).
    pub threads: usize,
    /// Ranks (processes) of the run: 1 without MPI.
    pub ranks: usize,
    /// Bytes rank 0 sent to the other ranks per step (migration, halo, refresh, reductions;
    /// 0 with one rank).
    pub exchange_bytes_per_step: f64,
    /// Halo copies rank 0 received per step (0 with one rank).
    pub halo_particles_per_step: f64,
    /// Seconds rank 0 spent in exchanges with the other ranks, waiting for them included.
    pub exchange_s: f64,
    /// Mean neighbours per fluid particle (within 2h, fluid and boundary), last step.
    pub neighbours_per_particle: f64,
    /// Fluid particle-steps per wall second.
    pub particle_steps_per_s: f64,
    /// Particle frames written.
    pub frames_written: u64,
    /// Bytes of the run's MCAP log.
    pub mcap_bytes: u64,
    /// Particle frames skipped because the writer was behind.
    pub frames_skipped: u64,
    /// Diagnostics rows written.
    pub diagnostics_rows: u64,
    /// Seconds the solver waited on downstream stages (should be ~0): time in the sends that
    /// found their channel full (a diagnostics snapshot or the final frame or checkpoint).
    pub solver_wait_s: f64,
    /// Sends that found their channel full and waited (should be 0).
    pub solver_waits: u64,
    /// Seconds the writer thread spent writing.
    pub writer_busy_s: f64,
    /// Seconds the diagnostics thread spent computing records.
    pub diagnostics_busy_s: f64,
    /// FNV-1a hash of the bits of the final particle state, hex.
    pub final_state_hash: String,
    /// Checkpoints written by this run.
    pub checkpoints_written: u64,
    /// Bytes of checkpoint files written.
    pub checkpoint_bytes: u64,
    /// Seconds the checkpoint thread spent compressing and writing.
    pub checkpoint_busy_s: f64,
    /// Why the run ended: "completed" (scene end time), "until" (--until) or "interrupted"
    /// (SIGINT/SIGTERM).
    pub exit_reason: String,
    /// The inundation numbers `report.md` states (max runup above still water, first
    /// arrival on land, wet area); null without inundation maps.
    pub inundation: Option<runup_writers::InundationStats>,
}

/// Process CPU time (user + system, all threads) \[s\].
pub fn cpu_time() -> f64 {
    // SAFETY: getrusage writes into the struct we pass; RUSAGE_SELF is always valid.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) } != 0 {
        return 0.0;
    }
    let t = |tv: libc::timeval| tv.tv_sec as f64 + tv.tv_usec as f64 * 1e-6;
    t(u.ru_utime) + t(u.ru_stime)
}

/// What the solver thread sends the diagnostics thread, in step order.
enum ToDiagnostics {
    /// A snapshot at a sampling instant; `last`: the run's final one.
    Snapshot { snap: Arc<Snapshot>, last: bool },
    /// A checkpoint on its way to the checkpoint thread; the stage attaches its sections.
    Checkpoint(Box<Checkpoint>),
}

/// What the diagnostics thread sends the writer thread (never skipped).
enum FromDiagnostics {
    Record(DiagnosticsRecord),
    Gauges(GaugeSample),
    Probe(ProbeSample),
    Load(LoadSample),
    Inundation(Box<InundationMaps>),
}

/// Progress shared between the solver thread and the main thread.
#[derive(Default)]
struct Progress {
    time_us: AtomicU64,
    steps: AtomicU64,
    done: AtomicBool,
}

/// What the solver thread hands back.
struct SolverOutcome {
    ranks: usize,
    exchange: runup_solver::ExchangeStats,
    steps: u64,
    time: f64,
    lost: u64,
    fluid: usize,
    hash: u64,
    neighbours: f64,
    skipped: u64,
    waits: Waits,
    wall: Duration,
    steps_run: u64,
}

/// Times the solver spent waiting on a full channel.
#[derive(Debug, Default, Clone, Copy)]
struct Waits {
    count: u64,
    time: Duration,
}

/// A blocking send from the solver thread (the only sender on each of its channels): if the
/// channel has room it cannot block and is not timed (its time is the scheduler's, not a
/// downstream stage's); if it is full, the wait for room is counted and timed.
fn send<T>(
    tx: &crossbeam_channel::Sender<T>,
    item: T,
    waits: &mut Waits,
) -> Result<(), crossbeam_channel::SendError<T>> {
    if !tx.is_full() {
        return tx.send(item);
    }
    let w = Instant::now();
    let r = tx.send(item);
    waits.time += w.elapsed();
    waits.count += 1;
    r
}

/// A rayon pool of `threads` threads (0: all cores) named `name-N`, and its size. More
/// threads than cores are capped at the cores, with a warning: they would only wait on each
/// other (3,000 threads on 2 cores took minutes for a 0.5 s run).
pub fn thread_pool(threads: usize, name: &'static str) -> Result<(rayon::ThreadPool, usize)> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = match threads {
        0 => cores,
        t if t > cores => {
            tracing::warn!(
                "{t} threads asked for, but this machine has {cores} cores: using {cores} \
                 (more would only wait on each other)"
            );
            cores
        }
        t => t,
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(move |i| format!("{name}-{i}"))
        .build()?;
    Ok((pool, threads))
}

/// Whether the run has several ranks (their exchange counters are then logged).
fn exchange_stats_wanted(lead: &Lead) -> bool {
    lead.solver().ranks() > 1
}

/// The solver of a run: from the generated particles, or continuing `resume`; as one rank of
/// `comm` (collective). Returns it with the next diagnostics and frame instants.
pub fn build_solver(
    cfg: &runup_solver::SolverConfig,
    generated: runup_particles::Generated,
    resume: Option<Checkpoint>,
    comm: Box<dyn Comm>,
) -> std::result::Result<(Solver, (f64, f64)), String> {
    let built = build(cfg, generated, resume, comm);
    crate::trim_freed_memory();
    built
}

/// [`build_solver`]'s work.
fn build(
    cfg: &runup_solver::SolverConfig,
    generated: runup_particles::Generated,
    resume: Option<Checkpoint>,
    comm: Box<dyn Comm>,
) -> std::result::Result<(Solver, (f64, f64)), String> {
    match resume {
        None => Ok((Solver::new_on(cfg, generated, comm)?, (0.0, 0.0))),
        Some(c) => {
            let state = IntegratorState {
                time: c.time,
                step: c.step,
                dt: c.dt,
                dt_limit: c.dt_limit,
                lost: c.lost,
                energy: c.energy,
            };
            let rates = SlotRates {
                acc: c.acc,
                drho: c.drho,
                drift: c.drift,
            };
            let s = Solver::restore_on(cfg, generated, c.particles, rates, state, comm)
                .map_err(|e| format!("cannot resume: {e}"))?;
            Ok((s, (c.next_diagnostics, c.next_frame)))
        }
    }
}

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
    let (g, rho0) = (scene.solver.gravity, prepared.generated.rho0);
    let eos = runup_solver::Tait::new(rho0, scene.solver.gamma, prepared.derived.sound_speed);
    let diagnostics = match &resume {
        Some(c) => Diagnostics::with_initial_potential(g, eos, c.initial_potential),
        None => Diagnostics::new(p0, g, eos),
    };
    let initial_potential = diagnostics.initial_potential();
    let intervals = scene.intervals();
    let dp = prepared.generated.fluid_spacing;
    let h = prepared.derived.h;
    let dims = prepared.generated.dimensions;
    // A tank's bed: its floor profile (z = 0 unless `particles.tank.floor` raises it).
    let bed = runup_particles::Floor::new(
        scene
            .particles
            .tank
            .as_ref()
            .map_or(&[][..], |t| t.floor.as_slice()),
    );
    let on_bed = |x: f64, _: f64| bed.at(x);
    let gauges = Gauges::new(&scene.diagnostics.gauges, prepared.dem.as_ref(), h, dp)
        .map_err(|e| anyhow!("{}: {e}", prepared.name))?
        .with_dimensions(dims);
    let gauges = if prepared.dem.is_none() {
        gauges.with_bed(&on_bed)
    } else {
        gauges
    };
    let probes = Probes::new(
        &scene.diagnostics.probes,
        intervals.gauges,
        prepared.dem.as_ref(),
        h,
        dp,
        g,
        dims,
    )
    .map_err(|e| anyhow!("{}: {e}", prepared.name))?;
    let probes = if prepared.dem.is_none() {
        probes.with_bed(&on_bed)
    } else {
        probes
    };
    let inu_cfg = &scene.diagnostics.inundation;
    // The ground the maps cover: the DEM (land above sea level), or a tank's floor (its
    // profile, all of it counted as land, cells of dp by default).
    let floor = scene.particles.tank.as_ref().map(|t| {
        let cell = inu_cfg.cell.unwrap_or(dp);
        let n = |l: f64| ((l / cell + 1e-9).floor() as usize).max(1);
        runup_dem::Dem::from_fn(n(t.size[0]), n(t.size[1]), cell, |x, _| bed.at(x))
    });
    let ground = match (&prepared.dem, &floor) {
        (Some(dem), _) => Some((dem, scene.particles.sea_level)),
        // A coast's flume (particles.transect): land is the bed above its sea level.
        (None, Some(f)) if scene.particles.transect.is_some() => {
            Some((f, scene.particles.sea_level))
        }
        (None, Some(f)) => Some((f, f64::NEG_INFINITY)),
        (None, None) => None,
    };
    let inundation = ground.filter(|_| inu_cfg.enabled).map(|(dem, sea)| {
        Inundation::new(
            dem,
            sea,
            inu_cfg.cell.unwrap_or(dem.cell),
            h,
            inu_cfg.wet_depth.unwrap_or(0.5 * dp),
        )
        .with_dimensions(dims)
    });
    // The tank's fixed solids: pressure loads over the faces the fluid sees.
    let solids: Vec<LoadSolid> = prepared
        .generated
        .report
        .solids
        .iter()
        .map(|s| {
            let faces = s.faces.iter().map(|f| LoadFace {
                pos: f.pos,
                normal: f.normal,
                area: f.area,
            });
            LoadSolid::new(s.name.clone(), faces.collect())
        })
        .collect();
    let loads_dt = scene.diagnostics.loads_interval.unwrap_or(intervals.gauges);
    let loads = Loads::new(solids, loads_dt, h, g, dims);
    let has_gauges = !gauges.is_empty();
    let mut stage = Stage::new(diagnostics, gauges, inundation, intervals)
        .with_probes(probes)
        .with_loads(loads);
    // Snapshots reach the diagnostics stage often enough for each of its products.
    let diag_dt = stage.snapshot_interval();
    if let Some(c) = &resume {
        let missing = stage
            .restore(&c.sections, c.time)
            .map_err(|e| anyhow!("cannot resume: {e}"))?;
        if !missing.is_empty() {
            tracing::warn!(
                "the checkpoint has no {} section: those diagnostics start afresh at t = {} s",
                missing.join(", "),
                c.time
            );
        }
    }
    let (csv, mcap_name, vtu_name) = match &resume {
        Some(c) => (
            DiagnosticsCsv::resume(out.join("diagnostics.csv"), c.time)?,
            format!("run-from-{}.mcap", c.step),
            format!("vtu-from-{}", c.step),
        ),
        None => (
            DiagnosticsCsv::create(out.join("diagnostics.csv"))?,
            "run.mcap".to_string(),
            "vtu".to_string(),
        ),
    };
    let mcap_opts = mcap_options(&prepared);
    let mcap_path = out.join(mcap_name);
    let mut sinks: Vec<Box<dyn OutputSink>> = vec![
        Box::new(csv),
        Box::new(McapLog::create(&mcap_path, &mcap_opts)?),
    ];
    if let Some((w, name)) = opts.frames_stream.take() {
        let log = McapLog::stream(w, &name, &mcap_opts)?;
        sinks.push(Box::new(Detachable {
            sink: Some(Box::new(log)),
            name,
        }));
    }
    if scene.output.vtu_every > 0 {
        sinks.push(Box::new(VtuSeries::create(
            out.join(vtu_name),
            mcap_opts.layout.clone(),
            scene.output.vtu_every,
        )?));
    }
    if has_gauges {
        let path = out.join("gauges.csv");
        sinks.push(Box::new(match &resume {
            Some(c) => GaugesCsv::resume(path, c.time)?,
            None => GaugesCsv::create(path)?,
        }));
    }
    for p in stage.probes().probes() {
        let points: Vec<[f64; 3]> = p.points.iter().map(|x| [x.x, x.y, x.z]).collect();
        let points = (p.quantity == ProbeQuantity::Surface).then_some(&points[..]);
        sinks.push(Box::new(match &resume {
            Some(c) => ProbeCsv::resume(&out, &p.name, p.columns(), points, c.time)?,
            None => ProbeCsv::create(&out, &p.name, p.columns(), points)?,
        }));
    }
    for s in stage.loads().solids() {
        let r = LoadsReference {
            point: [s.reference.x, s.reference.y, s.reference.z],
            faces: s.faces.len(),
            area: s.area,
        };
        sinks.push(Box::new(match &resume {
            Some(c) => LoadsCsv::resume(&out, &s.name, &r, c.time)?,
            None => LoadsCsv::create(&out, &s.name, &r)?,
        }));
    }
    sinks.push(Box::new(InundationFiles::new(&out)));
    sinks.append(&mut opts.extra_sinks);

    let (pool, threads) = thread_pool(opts.threads, "runup-solver")?;

    let (diag_tx, diag_rx) = bounded::<ToDiagnostics>(DIAG_QUEUE);
    let (rec_tx, rec_rx) = bounded::<FromDiagnostics>(RECORD_QUEUE);
    let (frame_tx, frame_rx) = bounded::<Arc<Snapshot>>(opts.frame_queue.max(1));
    let (ck_tx, ck_rx) = bounded::<Checkpoint>(1);
    let progress = Arc::new(Progress::default());
    let cpu0 = cpu_time();

    // Checkpoints sent by the solver and not yet written (on their way or being written).
    let ck_pending = Arc::new(AtomicUsize::new(0));
    let diag_ck_tx = ck_tx.clone();
    let diag_thread = std::thread::Builder::new()
        .name("runup-diagnostics".into())
        .spawn(move || {
            let mut busy = Duration::ZERO;
            for msg in diag_rx {
                match msg {
                    ToDiagnostics::Snapshot { snap, last } => {
                        let t = Instant::now();
                        let out = stage.process(&snap, last);
                        busy += t.elapsed();
                        let items = out
                            .record
                            .map(FromDiagnostics::Record)
                            .into_iter()
                            .chain(out.gauges.map(FromDiagnostics::Gauges))
                            .chain(out.probes.into_iter().map(FromDiagnostics::Probe))
                            .chain(out.loads.into_iter().map(FromDiagnostics::Load));
                        for item in items {
                            if rec_tx.send(item).is_err() {
                                return (busy, None); // the writer failed; its error is reported
                            }
                        }
                    }
                    ToDiagnostics::Checkpoint(mut c) => {
                        c.sections.extend(stage.sections());
                        if diag_ck_tx.send(*c).is_err() {
                            return (busy, None); // the checkpoint writer failed
                        }
                    }
                }
            }
            let maps = stage.inundation_maps();
            if let Some(m) = &maps {
                let _ = rec_tx.send(FromDiagnostics::Inundation(Box::new(m.clone())));
            }
            (busy, maps)
        })?;
    drop(ck_tx);
    let writer_thread = std::thread::Builder::new()
        .name("runup-writer".into())
        .spawn(move || writer(sinks, rec_rx, frame_rx))?;
    let mut ck_writer = CheckpointWriter::new(&out, ck_cfg.keep, ck_cfg.level);
    let ck_done = Arc::clone(&ck_pending);
    let ck_thread = std::thread::Builder::new()
        .name("runup-checkpoint".into())
        .spawn(move || -> Result<(usize, u64, Duration)> {
            let mut busy = Duration::ZERO;
            // A failed write (disk full) is logged and the run goes on, trying again at the
            // next checkpoint; only a failure of the last one ends the run with an error.
            let mut failed = None;
            for c in ck_rx {
                let t = Instant::now();
                let written = ck_writer.write(&c);
                ck_done.fetch_sub(1, Ordering::SeqCst);
                busy += t.elapsed();
                match written {
                    Ok(path) => {
                        failed = None;
                        tracing::debug!("checkpoint {} at t = {} s", path.display(), c.time);
                    }
                    Err(e) => {
                        tracing::warn!(
                            "checkpoint at t = {} s not written: {e}; the run goes on and tries \
                             again at the next checkpoint (the newest good one is kept)",
                            c.time
                        );
                        failed = Some((c.time, e));
                    }
                }
            }
            if let Some((t, e)) = failed {
                anyhow::bail!("the last checkpoint (t = {t} s) could not be written: {e}");
            }
            Ok((ck_writer.count(), ck_writer.bytes(), busy))
        })?;

    let prog = Arc::clone(&progress);
    let generated = prepared.generated;
    let (comm, rebalance) = (opts.comm.take(), opts.rebalance);
    let solver_cfg = scene.solver.clone();
    let (scene_text, scene_hash) = (prepared.text.clone(), prepared.hash);
    let solver_thread = std::thread::Builder::new()
        .name("runup-stepper".into())
        .spawn(move || -> Result<SolverOutcome> {
            /// Marks the run done for the progress reporter on every way out, errors included.
            struct Done(Arc<Progress>);
            impl Drop for Done {
                fn drop(&mut self) {
                    self.0.done.store(true, Ordering::Relaxed);
                }
            }
            let _done = Done(Arc::clone(&prog));
            pool.install(|| {
                let comm = comm.unwrap_or_else(|| Box::new(SingleRank));
                let (mut solver, (mut next_diag, mut next_frame)) =
                    build_solver(&solver_cfg, generated, resume, comm).map_err(|e| anyhow!(e))?;
                if let Some(st) = solver.settled() {
                    tracing::info!(
                        "settled for {} s before t = 0 ({} steps, κ = {:.4} 1/s): fastest \
                         particle {:.4} m/s during it, {:.4} m/s at its end; {} lost",
                        st.time,
                        st.steps,
                        st.rate,
                        st.peak_speed,
                        st.final_speed,
                        st.lost
                    );
                }
                solver.set_rebalance_threshold(rebalance);
                let mut solver = Lead::new(solver);
                let ck_interval = ck_cfg.interval.unwrap_or(f64::INFINITY);
                let t_start = solver.state().time;
                let start_step = solver.state().step;
                let mut next_ck = ((t_start / ck_interval).floor() + 1.0) * ck_interval;
                let mut last_ck_wall = Instant::now();
                let t0 = Instant::now();
                let mut waits = Waits::default();
                let (mut skipped, mut deferred) = (0u64, 0u64);
                let checkpoint = |solver: &mut Lead, next_diag: f64, next_frame: f64| {
                    let (particles, rates) = solver.gather();
                    let st = solver.state();
                    Checkpoint {
                        scene_hash,
                        scene_text: scene_text.clone(),
                        code_version: env!("CARGO_PKG_VERSION").to_string(),
                        step: st.step,
                        time: st.time,
                        dt: st.dt,
                        dt_limit: st.dt_limit,
                        lost: st.lost,
                        next_diagnostics: next_diag,
                        next_frame,
                        initial_potential,
                        energy: st.energy,
                        sections: Vec::new(),
                        particles,
                        acc: rates.acc,
                        drho: rates.drho,
                        drift: rates.drift,
                    }
                };
                loop {
                    let t = solver.state().time;
                    let last = t >= stop || INTERRUPTED.load(Ordering::Relaxed);
                    let diag_due = t >= next_diag - 1e-12 || last;
                    let frame_due = frame_dt > 0.0 && (t >= next_frame - 1e-12 || last);
                    if diag_due || frame_due {
                        let snap = Arc::new(solver.snapshot());
                        if diag_due {
                            let msg = ToDiagnostics::Snapshot {
                                snap: Arc::clone(&snap),
                                last,
                            };
                            if send(&diag_tx, msg, &mut waits).is_err() {
                                break;
                            }
                            while next_diag <= t + 1e-12 {
                                next_diag += diag_dt;
                            }
                        }
                        if frame_due {
                            if last {
                                let _ = send(&frame_tx, snap, &mut waits);
                            } else {
                                match frame_tx.try_send(snap) {
                                    Ok(()) => {}
                                    Err(TrySendError::Full(_)) => skipped += 1,
                                    Err(TrySendError::Disconnected(_)) => break,
                                }
                            }
                            while next_frame <= t + 1e-12 {
                                next_frame += frame_dt;
                            }
                        }
                    }
                    if last {
                        if ck_cfg.at_end {
                            ck_pending.fetch_add(1, Ordering::SeqCst);
                            let c = checkpoint(&mut solver, next_diag, next_frame);
                            let _ =
                                send(&diag_tx, ToDiagnostics::Checkpoint(Box::new(c)), &mut waits);
                        }
                        break;
                    }
                    let wall_due = ck_cfg
                        .wall_interval
                        .is_some_and(|w| last_ck_wall.elapsed().as_secs_f64() >= w);
                    if t >= next_ck - 1e-12 || wall_due {
                        // Never wait for the checkpoint writer: if the previous checkpoint is
                        // still on its way or being written, try again after the next step.
                        if ck_pending.load(Ordering::SeqCst) > 0 {
                            deferred += 1;
                        } else {
                            ck_pending.fetch_add(1, Ordering::SeqCst);
                            let c = checkpoint(&mut solver, next_diag, next_frame);
                            if diag_tx
                                .send(ToDiagnostics::Checkpoint(Box::new(c)))
                                .is_err()
                            {
                                break;
                            }
                            while next_ck <= t + 1e-12 {
                                next_ck += ck_interval;
                            }
                            last_ck_wall = Instant::now();
                        }
                    }
                    solver.step(end);
                    prog.time_us
                        .store((solver.state().time * 1e6) as u64, Ordering::Relaxed);
                    prog.steps.store(solver.state().step, Ordering::Relaxed);
                }
                if exchange_stats_wanted(&solver) {
                    tracing::info!("rank 0: {}", solver.solver().exchange_stats().summary());
                }
                if deferred > 0 {
                    tracing::info!("{deferred} checkpoint instants were deferred by a busy writer");
                }
                let (particles, _) = solver.gather();
                solver.stop();
                if let Some(e) = solver.census_error() {
                    return Err(anyhow!("{e}"));
                }
                let exchange = solver.solver().exchange_stats();
                let st = solver.state();
                Ok(SolverOutcome {
                    steps: st.step,
                    time: st.time,
                    lost: st.lost,
                    fluid: particles.count(Kind::Fluid),
                    hash: particles.state_hash(),
                    neighbours: solver.solver().neighbours_mean(),
                    ranks: solver.solver().ranks(),
                    exchange,
                    skipped,
                    waits,
                    wall: t0.elapsed(),
                    steps_run: st.step - start_step,
                })
            })
        })?;

    report_progress(&progress, stop, counts.fluid, opts.progress);
    let outcome = solver_thread
        .join()
        .map_err(|_| anyhow!("the solver thread panicked"))??;
    let (diagnostics_busy, maps) = diag_thread
        .join()
        .map_err(|_| anyhow!("the diagnostics thread panicked"))?;
    let (checkpoints, checkpoint_bytes, checkpoint_busy) = ck_thread
        .join()
        .map_err(|_| anyhow!("the checkpoint thread panicked"))??;
    let written = writer_thread
        .join()
        .map_err(|_| anyhow!("the writer thread panicked"))??;
    let inundation = maps
        .as_ref()
        .map(|m| runup_writers::InundationStats::of(m, scene.particles.sea_level));
    runup_writers::write_report(
        &out,
        &runup_writers::ReportInput {
            scene: prepared.name.clone(),
            sea_level: scene.particles.sea_level,
            fluid_initial: counts.fluid as u64,
            inundation: maps,
        },
    )?;
    let wall = outcome.wall.as_secs_f64();
    let summary = Summary {
        scene: prepared.name,
        scene_hash: format!("{:016x}", prepared.hash),
        code_version: env!("CARGO_PKG_VERSION").to_string(),
        particles: counts,
        fluid_particles_final: outcome.fluid,
        particles_lost: outcome.lost,
        steps: outcome.steps,
        sim_time: outcome.time,
        wall_s: wall,
        cpu_s: cpu_time() - cpu0,
        threads,
        ranks: outcome.ranks,
        exchange_bytes_per_step: outcome.exchange.bytes_sent as f64
            / outcome.exchange.steps.max(1) as f64,
        halo_particles_per_step: outcome.exchange.halo_particles as f64
            / outcome.exchange.steps.max(1) as f64,
        exchange_s: outcome.exchange.exchange_s,
        neighbours_per_particle: outcome.neighbours,
        particle_steps_per_s: if wall > 0.0 {
            outcome.fluid as f64 * outcome.steps_run as f64 / wall
        } else {
            0.0
        },
        frames_written: written.frames,
        mcap_bytes: std::fs::metadata(&mcap_path).map_or(0, |m| m.len()),
        frames_skipped: outcome.skipped,
        diagnostics_rows: written.records,
        solver_wait_s: outcome.waits.time.as_secs_f64(),
        solver_waits: outcome.waits.count,
        writer_busy_s: written.busy.as_secs_f64(),
        diagnostics_busy_s: diagnostics_busy.as_secs_f64(),
        final_state_hash: format!("{:016x}", outcome.hash),
        checkpoints_written: checkpoints as u64,
        checkpoint_bytes,
        checkpoint_busy_s: checkpoint_busy.as_secs_f64(),
        exit_reason: if outcome.time >= end {
            "completed"
        } else if outcome.time >= stop {
            "until"
        } else {
            "interrupted"
        }
        .to_string(),
        inundation,
    };
    runup_writers::write_summary(out.join("summary.json"), &summary)?;
    Ok(summary)
}

/// The MCAP log's options for a prepared scene: `[output]`'s fields and compression, the
/// terrain mesh from the DEM (coasts), the wave-maker's box from its particles.
pub fn mcap_options(prepared: &Prepared) -> McapOptions {
    let o = &prepared.scene.output;
    let g = &prepared.generated;
    let terrain = match (&prepared.dem, o.terrain_triangles) {
        (Some(dem), n) if n > 0 => {
            TerrainMesh::from_dem(dem, n, prepared.scene.particles.sea_level)
        }
        _ => None,
    };
    let piston = g
        .wavemaker
        .as_ref()
        .and_then(|w| PistonBox::from_particles(&g.particles, w.normal));
    McapOptions {
        scene_text: prepared.text.clone(),
        code_version: env!("CARGO_PKG_VERSION").to_string(),
        chunk_size: Some(o.chunk_size),
        level: o.level,
        compression_threads: o.compression_threads,
        layout: o.layout(),
        terrain,
        piston,
    }
}

/// A sink that detaches itself when its reader goes away: a broken pipe ends it with a
/// warning instead of ending the run. Other errors pass through.
struct Detachable {
    sink: Option<Box<dyn OutputSink>>,
    name: String,
}

impl Detachable {
    fn guard(&mut self, r: Result<(), WriteError>) -> Result<(), WriteError> {
        match r {
            Err(e) if broken_pipe(&e) => {
                tracing::warn!(
                    "{}: the reader went away; no more frames go there",
                    self.name
                );
                // Dropping the sink would try to write its summary into the closed pipe.
                std::mem::forget(self.sink.take());
                Ok(())
            }
            r => r,
        }
    }
}

/// Whether `e` was caused by a broken pipe.
fn broken_pipe(e: &WriteError) -> bool {
    let mut cause: Option<&(dyn std::error::Error + 'static)> = Some(e);
    while let Some(c) = cause {
        if let Some(io) = c.downcast_ref::<std::io::Error>() {
            if io.kind() == std::io::ErrorKind::BrokenPipe {
                return true;
            }
        }
        cause = c.source();
    }
    false
}

impl OutputSink for Detachable {
    fn frame(&mut self, snap: &Snapshot) -> Result<(), WriteError> {
        let r = self.sink.as_mut().map_or(Ok(()), |s| s.frame(snap));
        self.guard(r)
    }
    fn record(&mut self, rec: &DiagnosticsRecord) -> Result<(), WriteError> {
        let r = self.sink.as_mut().map_or(Ok(()), |s| s.record(rec));
        self.guard(r)
    }
    fn finish(&mut self) -> Result<(), WriteError> {
        let r = self.sink.as_mut().map_or(Ok(()), |s| s.finish());
        self.guard(r)
    }
}

/// What the writer thread did.
struct Written {
    frames: u64,
    records: u64,
    busy: Duration,
}

/// What arrives at the writer thread.
enum Item {
    Diagnostics(FromDiagnostics),
    Frame(Arc<Snapshot>),
}

/// The writer thread: records to every sink, frames to every sink, until both channels close.
/// Queued records go first: they are never skipped, so they are not held behind a slow frame.
fn writer(
    mut sinks: Vec<Box<dyn OutputSink>>,
    records: Receiver<FromDiagnostics>,
    frames: Receiver<Arc<Snapshot>>,
) -> Result<Written> {
    let mut w = Written {
        frames: 0,
        records: 0,
        busy: Duration::ZERO,
    };
    let (mut rec_open, mut frame_open) = (true, true);
    let never_r = crossbeam_channel::never();
    let never_f = crossbeam_channel::never();
    while rec_open || frame_open {
        let item = match records.try_recv() {
            Ok(rec) => Item::Diagnostics(rec),
            Err(_) => {
                let rr = if rec_open { &records } else { &never_r };
                let fr = if frame_open { &frames } else { &never_f };
                select! {
                    recv(rr) -> msg => match msg {
                        Ok(rec) => Item::Diagnostics(rec),
                        Err(_) => { rec_open = false; continue; }
                    },
                    recv(fr) -> msg => match msg {
                        Ok(snap) => Item::Frame(snap),
                        Err(_) => { frame_open = false; continue; }
                    },
                }
            }
        };
        let t = Instant::now();
        match item {
            Item::Diagnostics(FromDiagnostics::Record(rec)) => {
                for s in sinks.iter_mut() {
                    s.record(&rec)?;
                }
                w.records += 1;
            }
            Item::Diagnostics(FromDiagnostics::Gauges(g)) => {
                for s in sinks.iter_mut() {
                    s.gauges(&g)?;
                }
            }
            Item::Diagnostics(FromDiagnostics::Probe(p)) => {
                for s in sinks.iter_mut() {
                    s.probe(&p)?;
                }
            }
            Item::Diagnostics(FromDiagnostics::Load(l)) => {
                for s in sinks.iter_mut() {
                    s.load(&l)?;
                }
            }
            Item::Diagnostics(FromDiagnostics::Inundation(m)) => {
                for s in sinks.iter_mut() {
                    s.inundation(&m)?;
                }
            }
            Item::Frame(snap) => {
                for s in sinks.iter_mut() {
                    s.frame(&snap)?;
                }
                w.frames += 1;
            }
        }
        w.busy += t.elapsed();
    }
    for s in sinks.iter_mut() {
        s.finish()?;
    }
    Ok(w)
}

/// Shows progress until the solver is done: a bar on a terminal, else a log line every 10 s.
fn report_progress(p: &Progress, end: f64, fluid: usize, bar: bool) {
    let t0 = Instant::now();
    let pb = bar.then(|| {
        let pb = indicatif::ProgressBar::new((end * 1000.0).ceil() as u64);
        pb.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {msg} ETA {eta}")
                .expect("valid template"),
        );
        pb
    });
    let mut last_log = Instant::now();
    while !p.done.load(Ordering::Relaxed) {
        std::thread::sleep(Duration::from_millis(200));
        let t = p.time_us.load(Ordering::Relaxed) as f64 * 1e-6;
        let steps = p.steps.load(Ordering::Relaxed);
        let rate = steps as f64 / t0.elapsed().as_secs_f64().max(1e-9);
        if let Some(pb) = &pb {
            pb.set_position((t * 1000.0) as u64);
            pb.set_message(format!(
                "t = {t:.2}/{end} s, {steps} steps, {rate:.0} steps/s"
            ));
        } else if last_log.elapsed() > Duration::from_secs(10) {
            last_log = Instant::now();
            tracing::info!(
                "t = {t:.3}/{end} s, {steps} steps, {rate:.1} steps/s, {:.3e} particle-steps/s",
                rate * fluid as f64
            );
        }
    }
    if let Some(pb) = pb {
        pb.finish_and_clear();
    }
}
