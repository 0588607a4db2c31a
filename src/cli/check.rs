//! `runup check`: validate a scene and print what a run of it would hold and cost.

use super::shared::{memory_size, source};
use anyhow::Result;
use clap::Args;
use runup::logs;
use runup::study;
use runup_scene::{self as scene, Prepared};
use runup_solver::EffectName;
use runup_state::Kind;
use std::path::PathBuf;

/// Arguments of `runup check`.
#[derive(Args)]
pub struct CheckArgs {
    /// Scene file (TOML); the built-in default scene if omitted.
    pub scene: Option<PathBuf>,
    /// Refuse, before generating, a scene estimated to need more memory than this (e.g. 8G,
    /// 512M; default: the machine's memory).
    #[arg(long, value_name = "SIZE", value_parser = memory_size)]
    pub max_memory: Option<u64>,
    /// Override a scene key (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Also draw the set-up (shaded relief, sea level, fluid, wave-maker, walls) to this PNG.
    #[arg(long, value_name = "OUT.png")]
    pub preview: Option<PathBuf>,
    /// Print the domain decomposition census for R ranks (a list: 8,64,512) and the
    /// parallel efficiency projected from it; skips the solver set-up (first dt,
    /// neighbours), whose neighbour lists would not fit for large scenes.
    #[arg(long, value_name = "R[,R...]", value_delimiter = ',')]
    pub ranks: Vec<usize>,
    /// Also time N steps (default 10, after one warm-up step) of the generated scene and
    /// print the projected wall time to run.end_time.
    #[arg(long, value_name = "N", num_args = 0..=1, default_missing_value = "10")]
    pub calibrate: Option<u64>,
    /// Solver threads of the calibration (0: all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
}

/// `runup check`: the scene's particles, spacing and effects, the solver's first dt (unless
/// `--ranks`), the decomposition census, the preview and the calibration asked for.
pub fn main(args: CheckArgs) -> Result<()> {
    let CheckArgs {
        scene,
        sets,
        max_memory,
        preview,
        ranks,
        calibrate,
        threads,
    } = args;
    let p = scene::prepare_within(&source(scene), &sets, max_memory)?;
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
             thread(s), × {:.0} steps at their mean dt {:.3e} s (setup {:.2} s; output is \
             not counted)",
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
            "  the steps timed are the start's, with the fluid at rest: once it moves at \
             2 V (as the paper scene's does) dt shrinks to {:.3e} s, {:.0} steps, ≈ {}",
            c.mean_dt * c.projected_steps / c.projected_steps_flowing,
            c.projected_steps_flowing,
            study::human(c.projected_wall_flowing_s)
        );
        println!(
            "  from CPU time ({:.3} CPU s/step): ≈ {} if the {} thread(s) had their \
             cores to themselves (the wall figure above includes other jobs' load)",
            c.cpu_s_per_step,
            study::human(c.projected_idle_s),
            c.threads
        );
    }
    Ok(())
}

/// A run's resident memory besides its arrays \[MiB\]: code (~11 MiB touched), stacks, zstd
/// contexts and the log's chunk buffer; measured as the rest of the peak on the built-in scene
/// and DualSPHysics' dam break (18–21 MiB, 2026-12-25).
const FIXED_RSS_MIB: f64 = 20.0;

/// Bytes of one particle in a snapshot (id, kind, position, velocity, ρ, P, m).
const SNAPSHOT_BYTES: usize = std::mem::size_of::<u32>()
    + std::mem::size_of::<Kind>()
    + 2 * std::mem::size_of::<runup_state::Vec3>()
    + 3 * std::mem::size_of::<f64>();

/// The peak resident memory a run of `p` is expected to reach \[bytes\], from the solver's
/// arrays as built (`solver_bytes`): they, plus a snapshot of every particle and a
/// checkpoint's rates (accelerations of the fluid, Dρ/Dt of all) in flight at once, plus
/// (with frames) the walls' point cloud encoded for the log once, plus
/// [`FIXED_RSS_MIB`]. `tests/memory.rs` holds a run to it.
fn expected_peak_rss(p: &Prepared, solver_bytes: usize) -> f64 {
    let g = &p.generated.particles;
    let (n, fluid) = (g.len() as f64, g.count(Kind::Fluid) as f64);
    let walls = g.count(Kind::Boundary) as f64;
    let rates = fluid * std::mem::size_of::<runup_state::Vec3>() as f64
        + n * std::mem::size_of::<f64>() as f64;
    let cloud = if logs::frame_count(p) > 0 {
        walls * f64::from(p.scene.output.layout().stride())
    } else {
        0.0
    };
    solver_bytes as f64 + n * SNAPSHOT_BYTES as f64 + rates + cloud + FIXED_RSS_MIB * 1048576.0
}

/// Prints what a prepared scene holds; `with_solver`: also builds the solver (first dt,
/// neighbours, memory).
fn check(p: &Prepared, with_solver: bool) {
    let g = &p.generated;
    let n = g.particles.len();
    let d = p.derived;
    println!("scene: {}", p.name);
    for w in &p.warnings {
        eprintln!("warning: {w}");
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
    // (A setting this CPU cannot run was refused with the scene.)
    if let Ok(copy) = runup_solver::pair_copy(&p.scene.solver) {
        println!(
            "pair passes: the {copy} copy (solver.simd = \"{}\"; every copy gives the same bits)",
            p.scene.solver.simd.name()
        );
    }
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
        let peak = expected_peak_rss(p, mem);
        println!(
            "expected peak RSS of `runup run`: {:.1} MiB ({:.0} B/particle): the solver arrays, a \
             snapshot and a checkpoint's rates in flight, the walls' cloud for the log, and \
             {FIXED_RSS_MIB} MiB of code, stacks and buffers (measured at 1 thread: within 3% on \
             the built-in scene and configs/dam_break_dsph.toml, ~4 MiB over on small tanks)",
            peak / 1048576.0,
            peak / n as f64
        );
    }
    let e = &p.memory;
    println!(
        "memory estimate (before generating; refused above --max-memory or the machine's): {} \
         ({:.3e} fluid at ~{:.0} B, {:.3e} boundary at ~{:.0} B, {:.3e} inundation cells)",
        scene::memory::human(e.bytes),
        e.fluid,
        e.per_fluid,
        e.boundary,
        e.per_boundary,
        e.cells
    );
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
