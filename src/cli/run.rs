//! `runup run`: run a scene into an output folder, optionally streaming its frames.

use super::shared::{finite_time, memory_size, ranks, source};
use anyhow::{Context, Result};
use clap::Args;
use runup::pipeline::{self, RunOptions};
use runup_scene as scene;
use runup_state::Kind;
use std::io::IsTerminal;
use std::path::PathBuf;

/// Arguments of `runup run`.
#[derive(Args)]
pub struct RunArgs {
    /// Scene file (TOML).
    pub scene: Option<PathBuf>,
    /// Output folder.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Stop at this simulated time, in s (finite, ≥ 0).
    #[arg(long, value_parser = finite_time)]
    pub until: Option<f64>,
    /// Solver threads (0: all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Refuse, before generating, a scene estimated to need more memory than this (e.g. 8G,
    /// 512M; default: the machine's memory).
    #[arg(long, value_name = "SIZE", value_parser = memory_size)]
    pub max_memory: Option<u64>,
    /// Override a scene key, e.g. --set solver.cfl=0.2 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Remove an earlier run's checkpoints, logs and summary from --out first (a folder
    /// holding them is refused otherwise).
    #[arg(long)]
    pub overwrite: bool,
    /// Also stream the log's frames as MCAP (one chunk per frame) to this file or pipe;
    /// `-` is stdout (messages then all go to stderr).
    #[arg(long, value_name = "PATH|-")]
    pub frames: Option<PathBuf>,
    /// Under mpirun: rebalance the ranks' rectangles when one owns more than this × the
    /// mean fluid count.
    #[arg(long, default_value_t = 1.2)]
    pub rebalance: f64,
    /// Check after every step that each particle is owned by exactly one rank and owned +
    /// lost is the count at the start; a failure ends the run with an error (a test of the
    /// rank machinery: one all-gather a step).
    #[arg(long)]
    pub census: bool,
}

/// `runup run`: rank 0 runs the pipeline, the other ranks follow it.
pub fn main(args: RunArgs) -> Result<()> {
    let RunArgs {
        scene,
        out,
        until,
        threads,
        sets,
        max_memory,
        overwrite,
        frames,
        rebalance,
        census,
    } = args;
    let p = pipeline::preparing(|| scene::prepare_within(&source(scene), &sets, max_memory))?;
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
    opts.census = census;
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
    Ok(())
}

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
