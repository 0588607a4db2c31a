//! The `runup` command line: `runup run [SCENE]`, `runup check SCENE`.

use anyhow::Result;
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
            let s = pipeline::run(p, opts)?;
            println!(
                "done: {} steps to t = {:.3} s in {:.1} s wall ({:.3e} particle-steps/s, {:.1} neighbours), \
                 {} frames written, {} skipped, {} particles lost",
                s.steps, s.sim_time, s.wall_s, s.particle_steps_per_s, s.neighbours_per_particle,
                s.frames_written, s.frames_skipped, s.particles_lost
            );
            println!(
                "outputs: {0}/diagnostics.csv {0}/run.mcap {0}/summary.json {0}/report.md",
                out.display()
            );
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
