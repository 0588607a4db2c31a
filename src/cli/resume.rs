//! `runup resume`: continue a run from a checkpoint.

use super::shared::{finite_time, ranks};
use anyhow::Result;
use clap::Args;
use runup::pipeline::{self, RunOptions};
use std::io::IsTerminal;
use std::path::PathBuf;

/// Arguments of `runup resume`.
#[derive(Args)]
pub struct ResumeArgs {
    /// Checkpoint file (`checkpoint-STEP.runup`).
    pub checkpoint: PathBuf,
    /// Output folder: the diagnostics CSV there is continued, the MCAP log of this part
    /// is `run-from-STEP.mcap`. Default: the checkpoint's folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Stop at this simulated time, in s (finite, ≥ 0).
    #[arg(long, value_parser = finite_time)]
    pub until: Option<f64>,
    /// Solver threads (0: all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Resume a checkpoint written by another runup version (its format must still match).
    #[arg(long)]
    pub force: bool,
    /// The scene the run was started from: refused unless it is the checkpoint's scene.
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Override a key of the checkpoint's scene (repeatable): only one the scene hash leaves
    /// out, which is `solver.simd` alone (e.g. --set solver.simd=avx2 under valgrind).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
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

/// `runup resume`: the checkpoint's own scene, checked ([`runup::resume::scene_of`]), run on
/// into `--out` (default: the checkpoint's folder).
pub fn main(args: ResumeArgs) -> Result<()> {
    let ResumeArgs {
        checkpoint,
        out,
        until,
        threads,
        force,
        scene,
        sets,
        rebalance,
        census,
    } = args;
    let (ck, p) = pipeline::preparing(|| -> Result<_> {
        let ck = runup_writers::read_checkpoint(&checkpoint)?;
        let p = runup::resume::scene_of(&checkpoint, &ck, &scene, &sets, force)?;
        Ok((ck, p))
    })?;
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
    opts.census = census;
    let s = pipeline::run(p, opts)?;
    println!(
        "done: step {} at t = {:.3} s, {:.1} s wall, {} particles lost, final state {}",
        s.steps, s.sim_time, s.wall_s, s.particles_lost, s.final_state_hash
    );
    Ok(())
}
