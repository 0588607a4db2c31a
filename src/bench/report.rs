//! What a measured run reports (`--json`: one object per line) and its table row.

use super::args::BenchArgs;
use super::machine::Machine;
use anyhow::Result;
use serde::{Deserialize, Serialize};
use std::io::Write;

/// Particle counts of a run.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Counts {
    /// Fluid particles at the start of the measured steps.
    pub fluid: usize,
    /// Fixed boundary particles (terrain, walls).
    pub boundary: usize,
    /// Wave-maker particles.
    pub piston: usize,
    /// All particles.
    pub total: usize,
}

/// Seconds per phase over a block of measured steps ([`runup_solver::Profile`]).
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Phases {
    /// Cell lists: binning, counting sort, packing in cell order.
    pub search: f64,
    /// Pair loops (continuity and momentum passes).
    pub interactions: f64,
    /// The rest of a step: kicks, drift, wave-maker, escape check, dt.
    pub integration: f64,
}

/// One measured run: what `--json` prints.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Report {
    /// Case name.
    pub case: String,
    /// Particle counts.
    pub particles: Counts,
    /// Fluid spacing dp \[m\].
    pub fluid_spacing: f64,
    /// h / dp.
    pub h_over_dp: f64,
    /// Mean over the reported block's steps of the solver's neighbours per fluid particle (fluid and
    /// boundary within 2h).
    pub neighbours_per_particle: f64,
    /// Warm-up steps (not measured).
    pub warmup_steps: u64,
    /// Measured steps (of the reported block).
    pub steps: u64,
    /// Blocks of `steps` steps timed; the figures are the fastest block's.
    pub repeat: u64,
    /// Wall time of every block, in order \[s\].
    pub block_wall_s: Vec<f64>,
    /// Simulated time covered by the reported block \[s\].
    pub sim_time_s: f64,
    /// Wall time of the reported block \[s\].
    pub wall_s: f64,
    /// CPU time (user + system, all threads) of the reported block \[s\].
    pub cpu_s: f64,
    /// cpu_s / (wall_s · threads): how busy the pool's cores were.
    pub cpu_utilisation: f64,
    /// wall_s / steps \[s\].
    pub time_per_step_s: f64,
    /// Fluid particle-steps per second of wall time.
    pub particle_steps_per_s: f64,
    /// particle_steps_per_s / threads.
    pub particle_steps_per_s_per_core: f64,
    /// Fluid particle-steps per second of CPU time (less sensitive than the wall figures to
    /// other processes sharing the cores).
    pub particle_steps_per_cpu_s: f64,
    /// Interactions (ordered pairs) per right-hand side, mean over the reported block.
    pub interactions_per_step: f64,
    /// The part of interactions_per_step summed by boundary particles (density over fluid
    /// neighbours).
    pub boundary_interactions_per_step: f64,
    /// Interactions per second of wall time (one right-hand side per step).
    pub interactions_per_s: f64,
    /// interactions_per_s / threads.
    pub interactions_per_s_per_core: f64,
    /// Interactions per second of CPU time.
    pub interactions_per_cpu_s: f64,
    /// Wall seconds per phase over the reported block.
    pub phase_s: Phases,
    /// phase_s / wall_s: the fraction of step time per phase.
    pub fractions: Phases,
    /// One `Solver::snapshot()` (the copy handed to writers) \[s\], timed after the steps.
    pub snapshot_s: f64,
    /// snapshot_s / time_per_step_s: what a snapshot every step would add.
    pub snapshot_per_step_fraction: f64,
    /// Fluid particles lost during the reported block.
    pub lost: u64,
    /// RSS before the scene was generated \[bytes\].
    pub baseline_rss_bytes: u64,
    /// RSS after the measured steps \[bytes\].
    pub rss_bytes: u64,
    /// Peak RSS since the baseline (VmHWM, reset before generation where the kernel allows)
    /// \[bytes\].
    pub peak_rss_bytes: u64,
    /// Whether the peak was reset before generation (otherwise it may include earlier work).
    pub peak_rss_reset: bool,
    /// (rss − baseline) / total particles: resident bytes per particle while stepping.
    pub bytes_per_particle: f64,
    /// (peak − baseline) / total particles, including set-up transients.
    pub peak_bytes_per_particle: f64,
    /// Threads of the solver's pool.
    pub threads: usize,
    /// Git revision of the build (`src/build.rs`; "-dirty" if tracked files differed).
    pub git_revision: String,
    /// runup's version.
    pub version: String,
    /// Where it ran.
    pub machine: Machine,
}

pub(super) const HEADER: &str = "case            thr    fluid  boundary  neigh steps   s/step  busy  p-steps/s    per core  inter/s/core  inter/cpu-s search  inter  integ   snap  B/part  peak B/p";

pub(super) fn row(r: &Report) -> String {
    format!(
        "{:<15} {:>3} {:>8} {:>9} {:>6.1} {:>5} {:>8.4} {:>4.0}% {:>10.3e} {:>11.3e} {:>13.3e} {:>12.3e} {:>5.1}% {:>5.1}% {:>5.1}% {:>5.1}% {:>7.0} {:>9.0}",
        r.case,
        r.threads,
        r.particles.fluid,
        r.particles.boundary + r.particles.piston,
        r.neighbours_per_particle,
        r.steps,
        r.time_per_step_s,
        100.0 * r.cpu_utilisation,
        r.particle_steps_per_s,
        r.particle_steps_per_s_per_core,
        r.interactions_per_s_per_core,
        r.interactions_per_cpu_s,
        100.0 * r.fractions.search,
        100.0 * r.fractions.interactions,
        100.0 * r.fractions.integration,
        100.0 * r.snapshot_per_step_fraction,
        r.bytes_per_particle,
        r.peak_bytes_per_particle,
    )
}

pub(super) fn emit(args: &BenchArgs, r: &Report, out: &mut impl Write) -> Result<()> {
    if args.json {
        writeln!(out, "{}", serde_json::to_string(r)?)?;
    } else {
        writeln!(out, "{}", row(r))?;
    }
    out.flush()?;
    Ok(())
}
