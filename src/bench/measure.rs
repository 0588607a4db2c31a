//! One measured run of a case: its scene scaled to a particle count, the solver built in a
//! pool, warm-up steps, then timed blocks of steps.

use super::cases::Case;
use super::machine::{machine, reset_peak_rss, rss_now, rss_peak};
use super::report::{Counts, Phases, Report};
use crate::process::cpu_time;
use anyhow::{bail, Result};
use runup_scene::{self, Prepared, Source};
use runup_solver::Solver;
use runup_state::Kind;
use std::time::Instant;

pub(super) fn source(case: &Case) -> Source {
    Source::Text {
        text: (case.scene)(),
        name: format!("bench case {}", case.name),
    }
}

/// The case's `sets`, then `extra` (`--set`).
fn case_sets(case: &Case, extra: &[String]) -> Vec<String> {
    case.sets
        .iter()
        .map(|s| s.to_string())
        .chain(extra.iter().cloned())
        .collect()
}

/// The case's `sets` and `extra`, plus the spacings of `base` multiplied by `scale` (those
/// the scene sets explicitly).
pub(super) fn scaled_sets(
    case: &Case,
    extra: &[String],
    base: &runup_particles::ParticlesConfig,
    scale: f64,
) -> Vec<String> {
    let mut sets = case_sets(case, extra);
    sets.push(format!(
        "particles.fluid_spacing={}",
        base.fluid_spacing * scale
    ));
    if let Some(b) = base.boundary_spacing {
        sets.push(format!("particles.boundary_spacing={}", b * scale));
    }
    if let Some(r) = base.repulsion_radius {
        sets.push(format!("particles.repulsion_radius={}", r * scale));
    }
    sets
}

pub(super) fn fluid(p: &Prepared) -> usize {
    p.generated.particles.count(Kind::Fluid)
}

/// The overrides that bring `case` to about `target` fluid particles: the spacings scaled by
/// (N/target)^(1/3), then once more from the count that gave, keeping whichever scale comes
/// closer (lattices round to whole rows, so the count jumps). The trial scenes are generated
/// and dropped here. `extra` (`--set`) follows the case's own overrides.
pub(super) fn sets_for(
    case: &Case,
    target: Option<usize>,
    extra: &[String],
) -> Result<Vec<String>> {
    let sets = case_sets(case, extra);
    let Some(target) = target else {
        return Ok(sets);
    };
    let src = source(case);
    let base = runup_scene::prepare(&src, &sets)?;
    let cfg = base.scene.particles.clone();
    let have = fluid(&base);
    drop(base);
    if have == 0 {
        bail!("bench case {}: the scene has no fluid particles", case.name);
    }
    let miss = |n: usize| (n as f64 / target as f64).ln().abs();
    // (scale, fluid count) of the last scene generated, and of the closest one.
    let mut last = (1.0, have);
    let mut best = last;
    for _ in 0..2 {
        if miss(best.1) < 0.02 {
            break;
        }
        let scale = last.0 * (last.1 as f64 / target as f64).cbrt();
        let n = fluid(&runup_scene::prepare(
            &src,
            &scaled_sets(case, extra, &cfg, scale),
        )?);
        last = (scale, n);
        if miss(n) < miss(best.1) {
            best = last;
        }
    }
    Ok(scaled_sets(case, extra, &cfg, best.0))
}

/// Generates a case's scene with `sets` applied: its solver section, its particles (the DEM
/// is dropped) and their counts.
pub(super) fn generate(
    case: &Case,
    sets: &[String],
) -> Result<(runup_solver::SolverConfig, runup_state::Generated, Counts)> {
    let prepared = runup_scene::prepare(&source(case), sets)?;
    let g = &prepared.generated;
    let counts = Counts {
        fluid: g.particles.count(Kind::Fluid),
        boundary: g.particles.count(Kind::Boundary),
        piston: g.particles.count(Kind::Piston),
        total: g.particles.len(),
    };
    Ok((prepared.scene.solver, prepared.generated, counts))
}

/// What one block of measured steps counted.
pub(super) struct Block {
    pub wall: f64,
    pub cpu: f64,
    pub particle_steps: u64,
    pub pairs: u64,
    pub boundary_pairs: u64,
    pub neighbours: f64,
    pub phases: Phases,
    pub sim_time: f64,
    pub lost: u64,
}

/// Times `steps` steps of `solver`.
pub(super) fn block(solver: &mut Solver, solid: usize, steps: u64) -> Block {
    let (prof0, t_sim0, lost0) = (
        solver.profile(),
        solver.state().time,
        solver.state().losses.total(),
    );
    let mut particle_steps = 0u64;
    let mut pairs = 0u64;
    let mut boundary_pairs = 0u64;
    let mut neighbours = 0.0;
    let cpu0 = cpu_time();
    let t0 = Instant::now();
    for _ in 0..steps {
        solver.step(f64::INFINITY);
        particle_steps += (solver.particles().len() - solid) as u64;
        pairs += solver.pairs();
        boundary_pairs += solver.boundary_pairs();
        neighbours += solver.neighbours_mean();
    }
    let wall = t0.elapsed().as_secs_f64();
    let cpu = cpu_time() - cpu0;
    let prof = solver.profile();
    Block {
        wall,
        cpu,
        particle_steps,
        pairs,
        boundary_pairs,
        neighbours: neighbours / steps as f64,
        phases: Phases {
            search: prof.search - prof0.search,
            interactions: prof.interactions - prof0.interactions,
            integration: prof.integration - prof0.integration,
        },
        sim_time: solver.state().time - t_sim0,
        lost: solver.state().losses.total() - lost0,
    }
}

/// Runs one case: generation, solver set-up, warm-up, then `repeat` blocks of `steps`
/// measured steps (the fastest is reported), in a pool of `threads` threads (0: all cores).
/// `sets` overrides the case's scene keys (`--set`).
pub fn run_case(
    case: &Case,
    particles: Option<usize>,
    threads: usize,
    warmup: u64,
    steps: u64,
    repeat: u64,
    sets: &[String],
) -> Result<Report> {
    if steps == 0 || repeat == 0 {
        bail!("--steps {steps} --repeat {repeat}: measure at least 1 step in at least 1 block");
    }
    let (pool, threads) = crate::process::thread_pool(threads, "runup-bench")?;
    let sets = sets_for(case, particles, sets)?;
    let peak_rss_reset = reset_peak_rss();
    let baseline = rss_now();
    let (cfg, generated, counts) = generate(case, &sets)?;
    let dp = generated.fluid_spacing;
    pool.install(|| {
        let mut solver = Solver::new(&cfg, generated);
        crate::trim_freed_memory();
        for _ in 0..warmup {
            solver.step(f64::INFINITY);
        }
        let solid = counts.boundary + counts.piston;
        let fluid0 = solver.particles().len() - solid;
        let blocks: Vec<Block> = (0..repeat)
            .map(|_| block(&mut solver, solid, steps))
            .collect();
        let block_wall_s: Vec<f64> = blocks.iter().map(|b| b.wall).collect();
        let b = blocks
            .into_iter()
            .min_by(|a, b| a.wall.total_cmp(&b.wall))
            .expect("at least one block");
        let (wall, cpu, particle_steps, pairs) = (b.wall, b.cpu, b.particle_steps, b.pairs);
        let t1 = Instant::now();
        let snap = solver.snapshot();
        let snapshot_s = t1.elapsed().as_secs_f64();
        drop(snap);
        let rss = rss_now();
        let peak = rss_peak().max(rss);
        let phase_s = b.phases;
        let per = |x: f64| if wall > 0.0 { x / wall } else { 0.0 };
        let per_cpu = |x: f64| if cpu > 0.0 { x / cpu } else { 0.0 };
        let total = counts.total.max(1) as f64;
        let time_per_step = wall / steps as f64;
        let psteps = per(particle_steps as f64);
        let inter = per(pairs as f64);
        Ok(Report {
            case: case.name.to_string(),
            particles: Counts {
                fluid: fluid0,
                ..counts
            },
            fluid_spacing: dp,
            h_over_dp: cfg.h_over_dp,
            neighbours_per_particle: b.neighbours,
            warmup_steps: warmup,
            steps,
            repeat,
            block_wall_s,
            sim_time_s: b.sim_time,
            wall_s: wall,
            cpu_s: cpu,
            cpu_utilisation: per(cpu) / threads as f64,
            time_per_step_s: time_per_step,
            particle_steps_per_s: psteps,
            particle_steps_per_s_per_core: psteps / threads as f64,
            particle_steps_per_cpu_s: per_cpu(particle_steps as f64),
            interactions_per_step: pairs as f64 / steps as f64,
            boundary_interactions_per_step: b.boundary_pairs as f64 / steps as f64,
            interactions_per_s: inter,
            interactions_per_s_per_core: inter / threads as f64,
            interactions_per_cpu_s: per_cpu(pairs as f64),
            phase_s,
            fractions: Phases {
                search: per(phase_s.search),
                interactions: per(phase_s.interactions),
                integration: per(phase_s.integration),
            },
            snapshot_s,
            snapshot_per_step_fraction: if time_per_step > 0.0 {
                snapshot_s / time_per_step
            } else {
                0.0
            },
            lost: b.lost,
            baseline_rss_bytes: baseline,
            rss_bytes: rss,
            peak_rss_bytes: peak,
            peak_rss_reset,
            bytes_per_particle: rss.saturating_sub(baseline) as f64 / total,
            peak_bytes_per_particle: peak.saturating_sub(baseline) as f64 / total,
            threads,
            git_revision: env!("RUNUP_GIT_REVISION").to_string(),
            version: env!("CARGO_PKG_VERSION").to_string(),
            machine: machine(),
        })
    })
}
