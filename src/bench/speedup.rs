//! `runup bench --speedup`: one solver's blocks alternately on 1 thread and on N threads.

use super::args::BenchArgs;
use super::cases::Case;
use super::machine::{machine, Machine};
use super::measure::{block, generate, sets_for, Block};
use super::report::Counts;
use anyhow::{bail, Result};
use runup_solver::Solver;
use serde::{Deserialize, Serialize};
use std::io::Write;

/// What `runup bench --speedup` reports (one JSON object).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SpeedupReport {
    /// Case name.
    pub case: String,
    /// Particle counts (fluid at the start of the measured blocks).
    pub particles: Counts,
    /// Mean neighbours per fluid particle over the measured blocks.
    pub neighbours_per_particle: f64,
    /// Threads of the second pool (the first has one).
    pub threads: usize,
    /// Warm-up steps (in each pool).
    pub warmup_steps: u64,
    /// Steps per block.
    pub steps: u64,
    /// Pairs of blocks.
    pub pairs: u64,
    /// Wall time per step of each pair's 1-thread block \[s\].
    pub one_thread_s_per_step: Vec<f64>,
    /// Wall time per step of each pair's `threads`-thread block \[s\].
    pub threads_s_per_step: Vec<f64>,
    /// Each pair's 1-thread time over its `threads`-thread time.
    pub pair_speedups: Vec<f64>,
    /// The median of `pair_speedups`.
    pub median_speedup: f64,
    /// The fastest 1-thread block over the fastest `threads`-thread block.
    pub best_block_speedup: f64,
    /// CPU time over (wall time × threads) of the `threads`-thread blocks together.
    pub cpu_utilisation: f64,
    /// Fluid particle-steps per second of the fastest `threads`-thread block.
    pub particle_steps_per_s: f64,
    /// Interactions per second per core of the fastest `threads`-thread block.
    pub interactions_per_s_per_core: f64,
    /// Git revision of the build.
    pub git_revision: String,
    /// Where it ran.
    pub machine: Machine,
}

/// The median of `v` (the mean of the middle two for an even count; NaN when empty).
fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    match s.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => s[n / 2],
        n => 0.5 * (s[n / 2 - 1] + s[n / 2]),
    }
}

/// `--speedup`: one solver, built in a pool of `threads` threads (0: all cores; at least 2),
/// takes `warmup` steps in a 1-thread pool and `warmup` in the other, then `pairs` pairs of
/// `steps`-step blocks, one block on each pool, in ABBA order (1, N, N, 1, 1, N, …) so that
/// a load that grows or fades through the run favours neither. `sets` overrides the case's
/// scene keys (`--set`). The solver's results do not
/// depend on the thread count (bitwise), so both pools step the same flow.
pub fn run_speedup(
    case: &Case,
    particles: Option<usize>,
    threads: usize,
    warmup: u64,
    steps: u64,
    pairs: u64,
    sets: &[String],
) -> Result<SpeedupReport> {
    if steps == 0 || pairs == 0 {
        bail!("--steps {steps} --repeat {pairs}: measure at least 1 step in at least 1 pair");
    }
    let (pool, threads) = crate::process::thread_pool(threads, "runup-bench")?;
    if threads < 2 {
        bail!(
            "--speedup compares 1 thread with --threads {threads}: give --threads 2 or more \
             (or 0, all cores, on a machine with several)"
        );
    }
    let (one, _) = crate::process::thread_pool(1, "runup-bench-1")?;
    let (cfg, generated, counts) = generate(case, &sets_for(case, particles, sets)?)?;
    let mut solver = pool.install(|| Solver::new(&cfg, generated));
    crate::trim_freed_memory();
    for p in [&one, &pool] {
        p.install(|| {
            for _ in 0..warmup {
                solver.step(f64::INFINITY);
            }
        });
    }
    let solid = counts.boundary + counts.piston;
    let fluid0 = solver.particles().len() - solid;
    let (mut ones, mut many) = (Vec::new(), Vec::new());
    for k in 0..pairs {
        let first_one = k % 2 == 0;
        for on_one in [first_one, !first_one] {
            if on_one {
                ones.push(one.install(|| block(&mut solver, solid, steps)));
            } else {
                many.push(pool.install(|| block(&mut solver, solid, steps)));
            }
        }
    }
    let per_step =
        |b: &Vec<Block>| -> Vec<f64> { b.iter().map(|b| b.wall / steps as f64).collect() };
    let (t1, tn) = (per_step(&ones), per_step(&many));
    let pair_speedups: Vec<f64> = t1.iter().zip(&tn).map(|(a, b)| a / b).collect();
    let fastest = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    let best = many
        .iter()
        .min_by(|a, b| a.wall.total_cmp(&b.wall))
        .expect("at least one pair");
    let (wall_n, cpu_n) = many
        .iter()
        .fold((0.0, 0.0), |(w, c), b| (w + b.wall, c + b.cpu));
    let all = ones.iter().chain(&many);
    let neighbours = all.map(|b| b.neighbours).sum::<f64>() / (2 * pairs) as f64;
    Ok(SpeedupReport {
        case: case.name.to_string(),
        particles: Counts {
            fluid: fluid0,
            ..counts
        },
        neighbours_per_particle: neighbours,
        threads,
        warmup_steps: warmup,
        steps,
        pairs,
        median_speedup: median(&pair_speedups),
        best_block_speedup: fastest(&t1) / fastest(&tn),
        one_thread_s_per_step: t1,
        threads_s_per_step: tn,
        pair_speedups,
        cpu_utilisation: cpu_n / (wall_n * threads as f64),
        particle_steps_per_s: best.particle_steps as f64 / best.wall,
        interactions_per_s_per_core: best.pairs as f64 / best.wall / threads as f64,
        git_revision: env!("RUNUP_GIT_REVISION").to_string(),
        machine: machine(),
    })
}

/// Prints a [`SpeedupReport`] as JSON or as a table of its pairs.
pub(super) fn emit_speedup(
    args: &BenchArgs,
    r: &SpeedupReport,
    out: &mut impl Write,
) -> Result<()> {
    if args.json {
        writeln!(out, "{}", serde_json::to_string(r)?)?;
        return Ok(());
    }
    writeln!(
        out,
        "{}: {} fluid, {} boundary, {:.1} neighbours; {} pairs of {}-step blocks (ABBA)",
        r.case,
        r.particles.fluid,
        r.particles.boundary + r.particles.piston,
        r.neighbours_per_particle,
        r.pairs,
        r.steps
    )?;
    writeln!(
        out,
        "{:>5} {:>11} {:>11} {:>8}",
        "pair",
        "1 thr s/st",
        format!("{} thr s/st", r.threads),
        "speed-up"
    )?;
    for (k, ((a, b), s)) in r
        .one_thread_s_per_step
        .iter()
        .zip(&r.threads_s_per_step)
        .zip(&r.pair_speedups)
        .enumerate()
    {
        writeln!(out, "{:>5} {a:>11.4} {b:>11.4} {s:>7.3}×", k + 1)?;
    }
    writeln!(
        out,
        "median {:.3}×, fastest blocks {:.3}×; {} threads {:.0}% busy; revision {}, {} ({} cores)",
        r.median_speedup,
        r.best_block_speedup,
        r.threads,
        100.0 * r.cpu_utilisation,
        r.git_revision,
        r.machine.cpu_model,
        r.machine.cores
    )?;
    out.flush()?;
    Ok(())
}
