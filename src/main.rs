//! The `runup` command line: `runup run [SCENE]`, `runup check SCENE`, `runup resume`,
//! `runup checkpoint info`, `runup info LOG`, `runup export LOG`, `runup render LOG`, `runup bench`, `runup sweep`,
//! `runup study STUDY`.

mod cli;

use anyhow::Result;
use clap::{Parser, Subcommand};
use cli::{check, resume, run, study};
use runup::logs;
use runup::pipeline;
use runup_state::Kind;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "runup",
    version = runup::VERSION,
    about = "3D SPH simulator of tsunamis running up real coastlines"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene (the built-in default scene if none is given).
    Run(run::RunArgs),
    /// Print an MCAP log's topics, message counts, time range and sizes (also of a log cut
    /// short by a crash, up to its last complete chunk, or with a damaged chunk, which is
    /// skipped and reported first). A run's folder or its `run.mcap` is read with its
    /// resumed parts (`run-from-STEP.mcap`) as one log.
    Info {
        /// MCAP log (`run.mcap`), or a run's output folder.
        file: PathBuf,
        /// Read this file alone, not with the run's resumed parts.
        #[arg(long)]
        alone: bool,
    },
    /// Convert an MCAP log's particle frames to ParaView VTU files (+ .pvd index) or CSV; a
    /// run's folder or its `run.mcap` is read with its resumed parts as one log.
    Export {
        /// MCAP log (`run.mcap`), or a run's output folder; a log cut short is exported up
        /// to its last complete chunk, a damaged chunk is skipped.
        file: PathBuf,
        /// Read this file alone, not with the run's resumed parts.
        #[arg(long)]
        alone: bool,
        /// Write `particles_NNNNNN.vtu`, `particles.pvd` and `boundary.vtu` here.
        #[arg(long, value_name = "DIR")]
        vtu: Option<PathBuf>,
        /// Write `particles_NNNNNN.csv` and `boundary.csv` here.
        #[arg(long, value_name = "DIR")]
        csv: Option<PathBuf>,
    },
    /// PNG snapshots of the fluid over the shaded terrain at chosen times and views (like the
    /// paper's Fig. 2 and 3), from a run's log alone; adds a strip to the run's report.md.
    Render(runup::render::RenderArgs),
    /// Continue a run from a checkpoint (it carries its scene); outputs continue in --out.
    Resume(resume::ResumeArgs),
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
    Check(check::CheckArgs),
    /// Run a study: a base scene over a grid of settings, each run scored against a reference
    /// case; writes study.csv, study.md and PNG plots of error against cost. Resumable.
    Study(study::StudyArgs),
}

#[derive(Subcommand)]
enum CheckpointCommand {
    /// Print a checkpoint's header and particle counts, verifying its checksum.
    Info {
        /// Checkpoint file.
        file: PathBuf,
    },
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
        Command::Run(_) | Command::Resume(_) | Command::Sweep(_) | Command::Study(_)
    ) {
        pipeline::install_signal_handlers();
    }
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .with_writer(std::io::stderr)
        .with_ansi(colour())
        .init();
    match main_inner(cli) {
        // An interrupted run (or sweep, study) stopped cleanly but did not finish: 128 + the
        // signal, as a shell reports a process the signal ended, so `&&` chains and batch
        // systems see it.
        Ok(()) => match pipeline::interrupting_signal() {
            Some(sig) => ExitCode::from(128 + sig as u8),
            None => ExitCode::SUCCESS,
        },
        Err(e) => {
            eprintln!("error: {}", runup::error_text(&e));
            match pipeline::interrupting_signal() {
                Some(sig) => ExitCode::from(128 + sig as u8),
                None => ExitCode::FAILURE,
            }
        }
    }
}

/// Colour in the log only on a terminal, and never with `NO_COLOR` set (no-color.org).
fn colour() -> bool {
    use std::io::IsTerminal;
    std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty())
}

/// Runs the subcommand.
fn main_inner(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Bench(args) => runup::bench::main(&args)?,
        Command::Sweep(args) => runup::sweep::main(&args)?,
        Command::Check(args) => check::main(args)?,
        Command::Study(args) => study::main(args)?,
        Command::Run(args) => run::main(args)?,
        Command::Resume(args) => resume::main(args)?,
        Command::Render(args) => runup::render::main(args)?,
        Command::Info { file, alone } => logs::info(&file, alone)?,
        Command::Export {
            file,
            vtu,
            csv,
            alone,
        } => logs::export(&file, vtu, csv, alone)?,
        Command::Checkpoint {
            command: CheckpointCommand::Info { file },
        } => checkpoint_info(file)?,
    }
    Ok(())
}

/// `runup checkpoint info`: a checkpoint's header and particle counts, its checksum verified.
fn checkpoint_info(file: PathBuf) -> Result<()> {
    let bytes = std::fs::metadata(&file).map(|m| m.len()).unwrap_or(0);
    let (ck, version) = runup_writers::read_versioned(&file)?;
    let p = &ck.particles;
    println!(
        "checkpoint: {} ({bytes} bytes, format {version}, checksum ok)",
        file.display()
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
        "particles: {} fluid, {} boundary, {} piston; {} lost so far ({})",
        p.count(Kind::Fluid),
        p.count(Kind::Boundary),
        p.count(Kind::Piston),
        ck.losses.total(),
        ck.losses.by_reason()
    );
    for l in &ck.losses.first {
        println!("  {l}");
    }
    println!("state hash: {:016x}", p.state_hash());
    println!(
        "{:.1} bytes per particle",
        bytes as f64 / p.len().max(1) as f64
    );
    Ok(())
}
