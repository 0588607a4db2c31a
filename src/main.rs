//! The `runup` command line: `runup run [SCENE]`, `runup check SCENE`, `runup resume`,
//! `runup checkpoint info`, `runup info LOG`, `runup export LOG`.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use runup::pipeline::{self, RunOptions};
use runup::scene::{self, Prepared, Source};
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
        /// Stop at this simulated time [s].
        #[arg(long)]
        until: Option<f64>,
        /// Solver threads (0: all cores).
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Override a scene key, e.g. --set solver.cfl=0.2 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Also stream the log's frames as MCAP (one chunk per frame) to this file or pipe;
        /// `-` is stdout (messages then all go to stderr).
        #[arg(long, value_name = "PATH|-")]
        frames: Option<PathBuf>,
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
        /// Stop at this simulated time [s].
        #[arg(long)]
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
    },
    /// Inspect checkpoints.
    Checkpoint {
        #[command(subcommand)]
        command: CheckpointCommand,
    },
    /// Validate a scene and print particle counts, memory, first dt and projected steps.
    Check {
        /// Scene file (TOML); the built-in default scene if omitted.
        scene: Option<PathBuf>,
        /// Override a scene key (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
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

/// Resident bytes per particle of the solver's arrays (state, rates, packed copy, cell list).
const BYTES_PER_PARTICLE: usize = 4 + 1 + 24 + 24 + 8 + 8 + 8 + 24 + 8 + 72 + 40 + 8;

fn check(p: &Prepared) {
    let g = &p.generated;
    let n = g.particles.len();
    let d = p.derived;
    println!("scene: {}", p.name);
    println!(
        "particles: {} fluid, {} boundary, {} piston ({} total)",
        g.particles.count(Kind::Fluid),
        g.particles.count(Kind::Boundary),
        g.particles.count(Kind::Piston),
        n
    );
    println!(
        "spacing: fluid {} m, boundary {} m; h = {:.4} m; r0 = {:.4} m",
        g.fluid_spacing, g.boundary_spacing, d.h, d.r0
    );
    println!(
        "V = {:.3} m/s, c_s = {:.3} m/s, boundary strength D = {:.4e} m²/s²",
        d.velocity, d.sound_speed, d.strength
    );
    let mem = n * BYTES_PER_PARTICLE;
    println!(
        "memory estimate: {:.1} MiB ({} B/particle)",
        mem as f64 / 1048576.0,
        BYTES_PER_PARTICLE
    );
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
    let (raw, packed) = log_size_estimate(p);
    println!(
        "MCAP log estimate: {:.1} MB uncompressed, ~{:.1} MB with zstd ({} frames of {} B/point; \
         zstd ratio {ZSTD_RATIO} as measured on the default scene's log)",
        raw as f64 / 1e6,
        packed as f64 / 1e6,
        frame_count(p),
        p.scene.output.layout().stride()
    );
}

/// Compressed / uncompressed size of the default scene's MCAP log, measured on its 100 s run
/// (10.48 MB of chunks from 22.44 MB; README "Output cost").
const ZSTD_RATIO: f64 = 0.47;

/// Frames a full run writes.
fn frame_count(p: &Prepared) -> u64 {
    let (end, dt) = (p.scene.run.end_time, p.scene.run.frame_interval());
    if dt <= 0.0 {
        0
    } else {
        (end / dt + 1e-9).floor() as u64 + 1
    }
}

/// Uncompressed and estimated compressed bytes of a full run's MCAP log.
fn log_size_estimate(p: &Prepared) -> (u64, u64) {
    let g = &p.generated.particles;
    let o = runup::pipeline::mcap_options(p);
    let stride = u64::from(o.layout.stride());
    let frames = frame_count(p);
    let moving = (g.len() - g.count(Kind::Boundary)) as u64;
    // Point data plus ~150 B of message, index and header per frame.
    let mut raw = frames * (moving * stride + 150);
    if frames > 0 {
        raw += g.count(Kind::Boundary) as u64 * stride;
        if let Some(m) = &o.terrain {
            // A Point3 and a Color per vertex (29 + 38 B encoded), 4 B per index.
            raw += m.points.len() as u64 * 67 + m.indices.len() as u64 * 4;
        }
        if o.piston.is_some() {
            raw += frames * 250;
        }
    }
    let rows = (p.scene.run.end_time / p.scene.run.diagnostics_interval()).floor() as u64 + 1;
    // A diagnostics message is ~470 B of JSON.
    raw += rows * 470;
    (raw, (raw as f64 * ZSTD_RATIO) as u64)
}

/// `runup info LOG`.
fn info(file: &std::path::Path) -> Result<()> {
    let bytes = std::fs::read(file).with_context(|| format!("cannot read {}", file.display()))?;
    let i = runup_writers::log_info(&bytes, file)?;
    let s = |ns: u64| ns as f64 * 1e-9;
    println!(
        "log: {} ({} bytes, {})",
        file.display(),
        i.file_bytes,
        if i.complete {
            "complete: summary and footer present"
        } else {
            "INCOMPLETE: no summary/footer (cut short?)"
        }
    );
    if let Some(v) = i.metadata.get("code_version") {
        println!(
            "written by: runup {v}, log format {}",
            i.metadata.get("log_format").map_or("?", String::as_str)
        );
    }
    println!(
        "time: {:.3} s to {:.3} s (simulated); {} messages in {} chunks ({}, {} B compressed, \
         {} B uncompressed)",
        s(i.time_range.0),
        s(i.time_range.1),
        i.messages(),
        i.chunks,
        if i.compression.is_empty() {
            "none"
        } else {
            &i.compression
        },
        i.chunk_bytes.0,
        i.chunk_bytes.1
    );
    println!(
        "{:<14} {:<22} {:>9} {:>14} {:>10} {:>10}",
        "topic", "schema", "messages", "bytes", "first [s]", "last [s]"
    );
    for t in &i.topics {
        println!(
            "{:<14} {:<22} {:>9} {:>14} {:>10.3} {:>10.3}",
            t.topic,
            t.schema,
            t.messages,
            t.bytes,
            s(t.time_range.0),
            s(t.time_range.1)
        );
    }
    if let Some(why) = &i.stopped {
        println!(
            "read up to the last complete chunk; then: {why}. `runup export` recovers the frames \
             read here"
        );
    }
    Ok(())
}

/// `runup export LOG --vtu DIR --csv DIR`.
fn export(file: &std::path::Path, vtu: Option<PathBuf>, csv: Option<PathBuf>) -> Result<()> {
    if vtu.is_none() && csv.is_none() {
        anyhow::bail!(
            "runup export {}: give --vtu DIR and/or --csv DIR",
            file.display()
        );
    }
    let bytes = std::fs::read(file).with_context(|| format!("cannot read {}", file.display()))?;
    for d in vtu.iter().chain(csv.iter()) {
        std::fs::create_dir_all(d).with_context(|| format!("cannot create {}", d.display()))?;
    }
    let mut pvd = vtu
        .as_ref()
        .map(|d| runup_writers::PvdIndex::new(d.join("particles.pvd")));
    let write = |frame: &runup_writers::PointFrame, stem: &str| -> Result<()> {
        if let Some(d) = &vtu {
            runup_writers::write_vtu(frame, &d.join(format!("{stem}.vtu")))?;
        }
        if let Some(d) = &csv {
            runup_writers::write_csv(frame, &d.join(format!("{stem}.csv")))?;
        }
        Ok(())
    };
    let mut boundary = 0;
    let end = runup_writers::read_frames(&bytes, file, runup_writers::TOPIC_BOUNDARY, |f| {
        boundary += 1;
        write(&f, "boundary")
    })?;
    let mut frames = 0usize;
    let end = runup_writers::read_frames(&bytes, file, runup_writers::TOPIC_PARTICLES, |f| {
        let name = runup_writers::vtu_name(frames);
        let stem = name.trim_end_matches(".vtu");
        write(&f, stem)?;
        if let Some(p) = pvd.as_mut() {
            p.add(f.time, &name)?;
        }
        frames += 1;
        anyhow::Ok(())
    })?
    .or(end);
    println!(
        "exported {frames} frames{} from {}{}",
        if boundary > 0 {
            " and the boundary"
        } else {
            ""
        },
        file.display(),
        [
            vtu.as_ref()
                .map(|d| format!(" to {} (VTU, particles.pvd)", d.display())),
            csv.as_ref().map(|d| format!(" to {} (CSV)", d.display()))
        ]
        .into_iter()
        .flatten()
        .collect::<String>()
    );
    if let Some(why) = end {
        eprintln!(
            "warning: {} is cut short ({why}); exported every complete chunk",
            file.display()
        );
    }
    Ok(())
}

fn main() -> ExitCode {
    // Die quietly on a closed pipe (`runup check | head`), like other Unix tools, instead of
    // panicking in println!.
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    pipeline::install_signal_handlers();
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
        Command::Check { scene, sets } => {
            let p = scene::prepare(&source(scene), &sets)?;
            check(&p);
        }
        Command::Run {
            scene,
            out,
            until,
            threads,
            sets,
            frames,
        } => {
            let p = scene::prepare(&source(scene), &sets)?;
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
                    Box::new(
                        std::fs::File::create(path)
                            .with_context(|| format!("cannot create {}", path.display()))?,
                    ) as Box<dyn std::io::Write + Send>,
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
                    "outputs: {0}/diagnostics.csv {0}/run.mcap {0}/summary.json",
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
                     refusing to resume a different scene",
                    checkpoint.display(),
                    p.hash,
                    ck.scene_hash
                );
            }
            let out = out.unwrap_or_else(|| {
                checkpoint
                    .parent()
                    .map_or(PathBuf::from("."), PathBuf::from)
            });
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
            let s = pipeline::run(p, opts)?;
            println!(
                "done: step {} at t = {:.3} s, {:.1} s wall, {} particles lost, final state {}",
                s.steps, s.sim_time, s.wall_s, s.particles_lost, s.final_state_hash
            );
        }
        Command::Info { file } => info(&file)?,
        Command::Export { file, vtu, csv } => export(&file, vtu, csv)?,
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
