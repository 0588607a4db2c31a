//! The `runup` command line: `runup run [SCENE]`, `runup check SCENE`, `runup resume`,
//! `runup checkpoint info`, `runup info LOG`, `runup export LOG`, `runup bench`, `runup sweep`,
//! `runup study STUDY`.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use runup::logs;
use runup::pipeline::{self, RunOptions};
use runup::scene::{self, Prepared, Source};
use runup::study;
use runup_solver::Comm;
use runup_state::Kind;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "runup",
    version,
    about = "3D SPH simulator of tsunamis running up real coastlines"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene (the built-in default scene if none is given).
    Run {
        /// Scene file (TOML).
        scene: Option<PathBuf>,
        /// Output folder.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Stop at this simulated time \[s\] (finite, ≥ 0).
        #[arg(long, value_parser = finite_time)]
        until: Option<f64>,
        /// Solver threads (0: all cores).
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Override a scene key, e.g. --set solver.cfl=0.2 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Remove an earlier run's checkpoints, logs and summary from --out first (a folder
        /// holding them is refused otherwise).
        #[arg(long)]
        overwrite: bool,
        /// Also stream the log's frames as MCAP (one chunk per frame) to this file or pipe;
        /// `-` is stdout (messages then all go to stderr).
        #[arg(long, value_name = "PATH|-")]
        frames: Option<PathBuf>,
        /// Under mpirun: rebalance the ranks' rectangles when one owns more than this × the
        /// mean fluid count.
        #[arg(long, default_value_t = 1.2)]
        rebalance: f64,
    },
    /// Print an MCAP log's topics, message counts, time range and sizes (also of a log cut
    /// short by a crash, up to its last complete chunk).
    Info {
        /// MCAP log (`run.mcap`).
        file: PathBuf,
    },
    /// Convert an MCAP log's particle frames to ParaView VTU files (+ .pvd index) or CSV.
    Export {
        /// MCAP log (`run.mcap`); a log cut short is exported up to its last complete chunk.
        file: PathBuf,
        /// Write `particles_NNNNNN.vtu`, `particles.pvd` and `boundary.vtu` here.
        #[arg(long, value_name = "DIR")]
        vtu: Option<PathBuf>,
        /// Write `particles_NNNNNN.csv` and `boundary.csv` here.
        #[arg(long, value_name = "DIR")]
        csv: Option<PathBuf>,
    },
    /// Continue a run from a checkpoint (it carries its scene); outputs continue in --out.
    Resume {
        /// Checkpoint file (`checkpoint-STEP.runup`).
        checkpoint: PathBuf,
        /// Output folder: the diagnostics CSV there is continued, the MCAP log of this part
        /// is `run-from-STEP.mcap`. Default: the checkpoint's folder.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Stop at this simulated time \[s\] (finite, ≥ 0).
        #[arg(long, value_parser = finite_time)]
        until: Option<f64>,
        /// Solver threads (0: all cores).
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Resume a checkpoint written by another runup version (its format must still match).
        #[arg(long)]
        force: bool,
        /// The scene the run was started from: refused unless it is the checkpoint's scene.
        #[arg(long)]
        scene: Option<PathBuf>,
        /// Under mpirun: rebalance the ranks' rectangles when one owns more than this × the
        /// mean fluid count.
        #[arg(long, default_value_t = 1.2)]
        rebalance: f64,
    },
    /// Inspect checkpoints.
    Checkpoint {
        #[command(subcommand)]
        command: CheckpointCommand,
    },
    /// Run a scenario ensemble (a parameter grid and/or list over a base scene) locally N at
    /// a time, or write a Slurm job-array script for it; a summary table gathers the results.
    Sweep(runup::sweep::SweepArgs),
    /// Time the solver on fixed cases (`runup bench --list`); a table, or JSON lines.
    Bench(runup::bench::BenchArgs),
    /// Validate a scene and print particle counts, memory, first dt and projected steps.
    Check {
        /// Scene file (TOML); the built-in default scene if omitted.
        scene: Option<PathBuf>,
        /// Override a scene key (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Also draw the set-up (shaded relief, sea level, fluid, wave-maker, walls) to this PNG.
        #[arg(long, value_name = "OUT.png")]
        preview: Option<PathBuf>,
        /// Print the domain decomposition census for R ranks (a list: 8,64,512) and the
        /// parallel efficiency projected from it; skips the solver set-up (first dt,
        /// neighbours), whose neighbour lists would not fit for large scenes.
        #[arg(long, value_name = "R[,R...]", value_delimiter = ',')]
        ranks: Vec<usize>,
        /// Also time N steps (default 10, after one warm-up step) of the generated scene and
        /// print the projected wall time to run.end_time.
        #[arg(long, value_name = "N", num_args = 0..=1, default_missing_value = "10")]
        calibrate: Option<u64>,
        /// Solver threads of the calibration (0: all cores).
        #[arg(long, default_value_t = 0)]
        threads: usize,
    },
    /// Run a study: a base scene over a grid of settings, each run scored against a reference
    /// case; writes study.csv, study.md and PNG plots of error against cost. Resumable.
    Study {
        /// Study file (TOML; see configs/studies/).
        study: PathBuf,
        /// Output folder (default: out/study-NAME, NAME the study file's stem).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

#[derive(Subcommand)]
enum CheckpointCommand {
    /// Print a checkpoint's header and particle counts, verifying its checksum.
    Info {
        /// Checkpoint file.
        file: PathBuf,
    },
}

fn source(scene: Option<PathBuf>) -> Source {
    scene.map_or(Source::Builtin, Source::File)
}

fn check(p: &Prepared, with_solver: bool) {
    let g = &p.generated;
    let n = g.particles.len();
    let d = p.derived;
    println!("scene: {}", p.name);
    for w in &p.warnings {
        println!("warning: {w}");
    }
    if let Some(dem) = &p.dem {
        println!("dem: {}", dem.describe());
    }
    println!(
        "particles: {} fluid, {} boundary, {} piston ({} total)",
        g.particles.count(Kind::Fluid),
        g.particles.count(Kind::Boundary),
        g.particles.count(Kind::Piston),
        n
    );
    let parts: Vec<String> = g
        .report
        .parts
        .iter()
        .map(|(name, n)| format!("{name} {n}"))
        .chain(
            g.report
                .solids
                .iter()
                .map(|s| format!("solid {} {} ({} faces)", s.name, s.particles, s.faces.len())),
        )
        .collect();
    if !parts.is_empty() {
        println!("boundary particles by part: {}", parts.join(", "));
    }
    println!(
        "spacing: fluid {} m, boundary {} m; h = {:.4} m; r0 = {:.4} m",
        g.fluid_spacing, g.boundary_spacing, d.h, d.r0
    );
    println!(
        "V = {:.3} m/s, c_s = {:.3} m/s (Mach {:.3} for the scene's {:.3} m/s), boundary \
         strength D = {:.4e} m²/s²",
        d.velocity, d.sound_speed, p.limits.mach, p.limits.scene_velocity, d.strength
    );
    println!(
        "effects in force: {}",
        runup_solver::effects_in_force(&p.scene.solver, g.dimensions, g.wavemaker.is_some())
            .join(", ")
    );
    if let Some(w) = &g.wavemaker {
        println!("wave-maker: {}", w.motion);
    }
    if !p.scene.solver.damping.is_empty() {
        println!("damping zones: {}", p.scene.solver.damping.len());
    }
    if with_solver {
        let solver = runup_solver::Solver::new(&p.scene.solver, g.clone());
        let st = solver.state();
        let end = p.scene.run.end_time;
        println!(
            "first dt: {:.4e} s (limited by {})",
            st.dt,
            st.dt_limit.as_str()
        );
        println!(
            "projected steps to {end} s: {:.0} (at the first dt); neighbours per fluid particle: {:.1}",
            (end / st.dt).ceil(),
            solver.neighbours_mean()
        );
        let mem = solver.resident_bytes();
        println!(
            "solver arrays: {:.1} MiB ({:.0} B/particle) after the first evaluation (the whole \
             process's resident memory per particle: `runup bench`)",
            mem as f64 / 1048576.0,
            mem as f64 / n as f64
        );
    }
    let (raw, packed) = logs::log_size_estimate(p);
    println!(
        "MCAP log estimate: {:.1} MB uncompressed, ~{:.1} MB with zstd ({} frames of {} B/point; \
         zstd ratio {} as measured on the default scene's log)",
        raw as f64 / 1e6,
        packed as f64 / 1e6,
        logs::frame_count(p),
        p.scene.output.layout().stride(),
        logs::ZSTD_RATIO
    );
}

/// A guard that keeps MPI up to the end of the command, and this rank's communicator.
type Ranks<G> = (G, Option<Box<dyn Comm>>);

/// Opens `--frames PATH`. A named pipe is opened without blocking and waited on for a reader
/// (up to [`FRAMES_READER_WAIT_S`], Ctrl-C ends the wait): opening one that nobody reads used
/// to block the run before its first step, deaf to Ctrl-C. Anything else is created.
fn open_frames(path: &std::path::Path) -> Result<std::fs::File> {
    use std::os::fd::AsRawFd;
    use std::os::unix::fs::{FileTypeExt, OpenOptionsExt};
    let fifo = std::fs::metadata(path).is_ok_and(|m| m.file_type().is_fifo());
    if !fifo {
        return std::fs::File::create(path)
            .with_context(|| format!("cannot create {}", path.display()));
    }
    let t0 = std::time::Instant::now();
    let mut said = false;
    loop {
        let opened = std::fs::OpenOptions::new()
            .write(true)
            .custom_flags(libc::O_NONBLOCK)
            .open(path);
        match opened {
            Ok(f) => {
                // Back to blocking writes: the writer thread waits on a slow reader.
                // SAFETY: fcntl on a descriptor this function owns.
                unsafe {
                    let fl = libc::fcntl(f.as_raw_fd(), libc::F_GETFL);
                    libc::fcntl(f.as_raw_fd(), libc::F_SETFL, fl & !libc::O_NONBLOCK);
                }
                return Ok(f);
            }
            Err(e) if e.raw_os_error() == Some(libc::ENXIO) => {
                if pipeline::interrupted() {
                    anyhow::bail!(
                        "--frames {}: interrupted while waiting for a reader",
                        path.display()
                    );
                }
                if t0.elapsed().as_secs_f64() > FRAMES_READER_WAIT_S {
                    anyhow::bail!(
                        "--frames {}: nobody opened the pipe for reading in {FRAMES_READER_WAIT_S} \
                         s; start the reader first",
                        path.display()
                    );
                }
                if !said {
                    tracing::info!(
                        "--frames {}: waiting for a reader on the pipe (up to \
                         {FRAMES_READER_WAIT_S} s)",
                        path.display()
                    );
                    said = true;
                }
                std::thread::sleep(std::time::Duration::from_millis(50));
            }
            Err(e) => {
                return Err(e).with_context(|| format!("cannot open {}", path.display()));
            }
        }
    }
}

/// How long `--frames PIPE` waits for a reader \[s\].
const FRAMES_READER_WAIT_S: f64 = 60.0;

/// `--until`: a simulated time, finite and not negative.
fn finite_time(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(t) if t.is_finite() && t >= 0.0 => Ok(t),
        Ok(t) => Err(format!(
            "{t} is not a time to stop at: give a finite time ≥ 0 in seconds"
        )),
        Err(e) => Err(format!(
            "{s:?}: {e}: give a time in seconds, e.g. --until 2.5"
        )),
    }
}

/// MPI guard (kept alive to the end of the command) and this rank's communicator, when the
/// binary has the `mpi` feature and an MPI launcher started it on several ranks.
#[cfg(feature = "mpi")]
fn ranks() -> Result<Ranks<Option<runup::mpi_comm::Mpi>>> {
    Ok(match runup::mpi_comm::init()? {
        Some((guard, comm)) => (Some(guard), Some(Box::new(comm))),
        None => (None, None),
    })
}

/// Without the `mpi` feature: one process (refused when an MPI launcher started several).
#[cfg(not(feature = "mpi"))]
fn ranks() -> Result<Ranks<()>> {
    let size = ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE"]
        .iter()
        .find_map(|v| std::env::var(v).ok())
        .and_then(|s| s.parse::<usize>().ok())
        .unwrap_or(1);
    if size > 1 {
        anyhow::bail!(
            "started by an MPI launcher on {size} ranks, but this runup was built without MPI: \
             rebuild with `cargo build --release --features mpi` (needs libopenmpi-dev)"
        );
    }
    Ok(((), None))
}

fn main() -> ExitCode {
    // Die quietly on a closed pipe (`runup check | head`), like other Unix tools, instead of
    // panicking in println!.
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    runup::return_freed_memory();
    let cli = Cli::parse();
    // The commands that poll for Ctrl-C / SIGTERM stop cleanly on the first one (a second
    // exits at once); the others keep the default disposition and end at once.
    if matches!(
        cli.command,
        Command::Run { .. } | Command::Resume { .. } | Command::Sweep(_) | Command::Study { .. }
    ) {
        pipeline::install_signal_handlers();
    }
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .with_writer(std::io::stderr)
        .init();
    match main_inner(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn main_inner(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Bench(args) => runup::bench::main(&args)?,
        Command::Sweep(args) => runup::sweep::main(&args)?,
        Command::Check {
            scene,
            sets,
            preview,
            ranks,
            calibrate,
            threads,
        } => {
            let p = scene::prepare(&source(scene), &sets)?;
            check(&p, ranks.is_empty());
            if !ranks.is_empty() {
                runup::census::print(&p, &ranks)?;
            }
            if let Some(out) = preview {
                runup::preview::write(&p, &out)?;
                println!("preview: {}", out.display());
            }
            if let Some(n) = calibrate {
                let c = study::calibrate(&p, n, threads)?;
                println!(
                    "projected wall time to {} s: ≈ {} — a projection, not a measurement: {} \
                     timed steps of this scene (after 1 warm-up) took {:.3} s/step on {} \
                     thread(s), × {:.0} steps at their mean dt {:.3e} s (setup {:.2} s; dt \
                     shrinks as the flow speeds up, and output is not counted)",
                    p.scene.run.end_time,
                    study::human(c.projected_wall_s),
                    c.steps,
                    c.s_per_step,
                    c.threads,
                    c.projected_steps,
                    c.mean_dt,
                    c.setup_s
                );
                println!(
                    "  from CPU time ({:.3} CPU s/step): ≈ {} if the {} thread(s) had their \
                     cores to themselves (the wall figure above includes other jobs' load)",
                    c.cpu_s_per_step,
                    study::human(c.projected_idle_s),
                    c.threads
                );
            }
        }
        Command::Study { study: path, out } => {
            let st = study::Study::load(&path)?;
            let out = out.unwrap_or_else(|| {
                let stem = path
                    .file_stem()
                    .map_or("study".into(), |s| s.to_string_lossy());
                PathBuf::from("out").join(format!("study-{stem}"))
            });
            eprintln!(
                "{}: {} runs ({}), output in {}",
                st.name,
                st.runs.len(),
                st.reference.metric_names().join(", "),
                out.display()
            );
            let o = study::run(
                &st,
                &study::Options {
                    out: out.clone(),
                    progress: std::io::stderr().is_terminal(),
                },
            )?;
            for f in o.fits.iter().filter(|f| f.order.is_some()) {
                let ord = f.order.expect("filtered");
                println!(
                    "{} ({}): observed order {:.2} over {} spacings (r² {:.2})",
                    f.metric, f.label, ord.order, ord.points, ord.r2
                );
            }
            println!(
                "done: {} runs made, {} found in study.csv; outputs: {d}/study.csv {d}/study.md \
                 {d}/error_vs_wall.png {d}/error_vs_dp.png",
                o.ran,
                o.reused,
                d = out.display()
            );
        }
        Command::Run {
            scene,
            out,
            until,
            threads,
            sets,
            overwrite,
            frames,
            rebalance,
        } => {
            let p = scene::prepare(&source(scene), &sets)?;
            let (_mpi, comm) = ranks()?;
            let comm = match comm {
                Some(c) if c.rank() > 0 => {
                    return runup::ranks::follow_run(p, None, threads, rebalance, c);
                }
                c => c,
            };
            // The folder's lock first: no other run may be writing what --overwrite removes.
            std::fs::create_dir_all(&out)
                .with_context(|| format!("cannot create output folder {}", out.display()))?;
            let lock = runup::lock::OutputLock::acquire(&out)?;
            for gone in runup::outdir::fresh(&out, overwrite)? {
                tracing::info!("--overwrite: removed {}", gone.display());
            }
            for w in &p.warnings {
                tracing::warn!("{}: {w}", p.name);
            }
            tracing::info!(
                "{}: {} fluid + {} other particles, to t = {} s, output in {}",
                p.name,
                p.generated.particles.count(Kind::Fluid),
                p.generated.particles.len() - p.generated.particles.count(Kind::Fluid),
                until.unwrap_or(p.scene.run.end_time),
                out.display()
            );
            let mut opts = RunOptions::new(&out);
            opts.until = until;
            opts.threads = threads;
            opts.progress = std::io::stderr().is_terminal();
            opts.comm = comm;
            opts.rebalance = rebalance;
            opts.lock = Some(lock);
            let to_stdout = frames.as_deref() == Some(std::path::Path::new("-"));
            if frames.is_some() {
                // A reader that quits early is a broken pipe the writer handles (streaming
                // stops, the run goes on), not a signal that kills the run.
                // SAFETY: setting a signal's disposition; no handler runs.
                unsafe {
                    libc::signal(libc::SIGPIPE, libc::SIG_IGN);
                }
            }
            opts.frames_stream = match &frames {
                None => None,
                Some(_) if to_stdout => Some((
                    Box::new(std::io::stdout()) as Box<dyn std::io::Write + Send>,
                    "<stdout>".to_string(),
                )),
                Some(path) => Some((
                    Box::new(open_frames(path)?) as Box<dyn std::io::Write + Send>,
                    path.display().to_string(),
                )),
            };
            let s = pipeline::run(p, opts)?;
            let lines = [
                format!(
                    "done: {} steps to t = {:.3} s in {:.1} s wall ({:.3e} particle-steps/s, \
                     {:.1} neighbours), {} frames written, {} skipped, {} particles lost",
                    s.steps,
                    s.sim_time,
                    s.wall_s,
                    s.particle_steps_per_s,
                    s.neighbours_per_particle,
                    s.frames_written,
                    s.frames_skipped,
                    s.particles_lost
                ),
                format!(
                    "outputs: {0}/diagnostics.csv {0}/run.mcap {0}/summary.json {0}/report.md",
                    out.display()
                ),
            ];
            for l in lines {
                // With the frames on stdout, everything else goes to stderr.
                if to_stdout {
                    eprintln!("{l}");
                } else {
                    println!("{l}");
                }
            }
        }
        Command::Resume {
            checkpoint,
            out,
            until,
            threads,
            force,
            scene,
            rebalance,
        } => {
            let ck = runup_writers::read_checkpoint(&checkpoint)?;
            if let Some(path) = &scene {
                let given = scene::prepare(&Source::File(path.clone()), &[])?;
                if given.hash != ck.scene_hash {
                    anyhow::bail!(
                        "{} was written by a run of another scene (hash {:016x}), not of {} \
                         (hash {:016x}); resume it without --scene, or pass the scene it came from",
                        checkpoint.display(),
                        ck.scene_hash,
                        path.display(),
                        given.hash
                    );
                }
            }
            let here = env!("CARGO_PKG_VERSION");
            if ck.code_version != here && !force {
                anyhow::bail!(
                    "{}: written by runup {}, this is runup {here}; a different version may step \
                     differently, so the run would not continue bit for bit. Pass --force to \
                     resume anyway (safe when the checkpoint format version matches, which was \
                     checked)",
                    checkpoint.display(),
                    ck.code_version
                );
            }
            let src = Source::Text {
                text: ck.scene_text.clone(),
                name: format!("scene stored in {}", checkpoint.display()),
            };
            let p = scene::prepare(&src, &[])?;
            if p.hash != ck.scene_hash {
                anyhow::bail!(
                    "{}: the stored scene hashes to {:016x} here but {:016x} when written; \
                     refusing to resume a different scene (a newer runup may fill scene \
                     defaults the writing one did not: see solver.preset)",
                    checkpoint.display(),
                    p.hash,
                    ck.scene_hash
                );
            }
            let (_mpi, comm) = ranks()?;
            let comm = match comm {
                Some(c) if c.rank() > 0 => {
                    return runup::ranks::follow_run(p, Some(ck), threads, rebalance, c);
                }
                c => c,
            };
            let out = out.unwrap_or_else(|| {
                checkpoint
                    .parent()
                    .map_or(PathBuf::from("."), PathBuf::from)
            });
            runup::outdir::same_scene(&out, ck.scene_hash)?;
            tracing::info!(
                "resuming {} at t = {} s (step {}) into {}",
                checkpoint.display(),
                ck.time,
                ck.step,
                out.display()
            );
            let mut opts = RunOptions::new(&out);
            opts.until = until;
            opts.threads = threads;
            opts.progress = std::io::stderr().is_terminal();
            opts.resume = Some(ck);
            opts.comm = comm;
            opts.rebalance = rebalance;
            let s = pipeline::run(p, opts)?;
            println!(
                "done: step {} at t = {:.3} s, {:.1} s wall, {} particles lost, final state {}",
                s.steps, s.sim_time, s.wall_s, s.particles_lost, s.final_state_hash
            );
        }
        Command::Info { file } => logs::info(&file)?,
        Command::Export { file, vtu, csv } => logs::export(&file, vtu, csv)?,
        Command::Checkpoint {
            command: CheckpointCommand::Info { file },
        } => {
            let bytes = std::fs::metadata(&file).map(|m| m.len()).unwrap_or(0);
            let ck = runup_writers::read_checkpoint(&file)?;
            let p = &ck.particles;
            println!(
                "checkpoint: {} ({bytes} bytes, format {}, checksum ok)",
                file.display(),
                runup_writers::FORMAT_VERSION
            );
            println!("written by: runup {}", ck.code_version);
            println!("scene hash: {:016x}", ck.scene_hash);
            println!(
                "step {}, t = {} s, next dt = {:.6e} s ({})",
                ck.step,
                ck.time,
                ck.dt,
                ck.dt_limit.as_str()
            );
            println!(
                "particles: {} fluid, {} boundary, {} piston; {} lost so far",
                p.count(Kind::Fluid),
                p.count(Kind::Boundary),
                p.count(Kind::Piston),
                ck.lost
            );
            println!("state hash: {:016x}", p.state_hash());
            println!(
                "{:.1} bytes per particle",
                bytes as f64 / p.len().max(1) as f64
            );
        }
    }
    Ok(())
}
