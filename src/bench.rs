//! `runup bench`: fixed cases stepped through the solver's public API, timed, and reported as
//! a table or as JSON (one object per line).
//!
//! Each case in [`CASES`] is a scene text prepared like any scene
//! ([`scene::prepare`]); `--particles N` rescales its spacings to reach
//! about N fluid particles. A run builds the solver inside a rayon pool of `--threads` threads,
//! takes `--warmup` steps, then times `--repeat` blocks of `--steps` steps and reports the
//! fastest block. What it reports:
//!
//! - throughput: fluid particle-steps per second, and interactions per second, where an
//!   interaction is an ordered pair i ≠ j within 2h evaluated by one right-hand side
//!   ([`Solver::pairs`]): a fluid particle and a fluid or boundary neighbour, and (dynamic
//!   boundaries) a boundary particle and a fluid neighbour of its density sum, reported apart
//!   as `boundary_interactions_per_step`; per core = divided by the threads;
//! - where the step's time went ([`Solver::profile`], measured steps only), and the cost of one
//!   [`Solver::snapshot`] (the copy the pipeline hands to the writers) next to one step;
//! - memory: resident and peak RSS (`/proc/self/status`) above the RSS before the scene was
//!   generated, per particle (fluid, boundary and piston);
//! - where it ran: git revision (recorded at build time by `src/build.rs`), CPU model and cores.
//!
//! `--scaling` runs one case at each of `--sizes` fluid particles (time per step against N).
//! `--speedup` times one solver's blocks alternately on 1 thread and on `--threads` threads
//! ([`run_speedup`]): the speed-up pair by pair, each pair's blocks adjacent in time.
//! When several runs are asked for (no `--case`, or `--scaling`), each runs in a child
//! `runup bench --json --case …` process, so its RSS starts clean.

use crate::pipeline::cpu_time;
use crate::scene::{self, Prepared, Source};
use anyhow::{bail, Context, Result};
use clap::Args;
use runup_solver::Solver;
use runup_state::Kind;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::process::{Command, Stdio};
use std::time::Instant;

/// One benchmark case: a scene as text plus what it stands for. Adding a case is one entry
/// of [`CASES`].
pub struct Case {
    /// Name given to `--case`.
    pub name: &'static str,
    /// One line on what it is and why it is here.
    pub about: &'static str,
    /// The scene text (TOML). Its spacing sets the default size.
    pub scene: fn() -> String,
    /// `--set` overrides applied to the text (as `runup run --set`).
    pub sets: &'static [&'static str],
}

/// SPHERIC benchmark 2's tank and column (Kleefsman et al. 2005, without the obstacle):
/// tank 3.22 × 1.0 × 1.0 m, water 1.228 × 1.0 × 0.55 m; dp = 18.8 mm gives ≈ 10⁵ fluid.
fn dam_break(h_over_dp: f64) -> String {
    format!(
        r#"
[run]
end_time = 1.0
frame_interval = 0.0

[particles]
setup = "tank"
fluid_spacing = 0.0188

[particles.tank]
size = [3.22, 1.0, 1.0]
fluid = [ {{ min = [0.0, 0.0, 0.0], max = [1.228, 1.0, 0.55] }} ]

[solver]
h_over_dp = {h_over_dp}

[solver.viscosity]
alpha = 0.02
"#
    )
}

/// Still water 0.5 m deep in a 1 × 1 × 0.6 m tank; dp = 17 mm gives ≈ 10⁵ fluid.
fn still_water() -> String {
    r#"
[run]
end_time = 1.0
frame_interval = 0.0

[particles]
setup = "tank"
fluid_spacing = 0.017

[particles.tank]
size = [1.0, 1.0, 0.6]
fluid = [ { min = [0.0, 0.0, 0.0], max = [1.0, 1.0, 0.5] } ]

[solver.viscosity]
alpha = 0.1
"#
    .to_string()
}

/// The benchmark cases, in the order `runup bench` runs them when no `--case` is given (all but
/// the `effect_*` cases — `dam_break_h13` with one effect switched on —, `lean_lists_off`, and the
/// `idle_boundary_*` cases — still water in taller and taller tanks, whose walls above the
/// water are idle boundary particles — which run by name, see `tools/bench_effects.sh`).
pub const CASES: &[Case] = &[
    Case {
        name: "dam_break_h13",
        about:
            "3D dam break (SPHERIC test 2 tank, no obstacle), h = 1.3 dp, ~1e5 fluid, at release",
        scene: || dam_break(1.3),
        sets: &[],
    },
    Case {
        name: "dam_break_h2",
        about: "the same dam break at h = 2 dp (~240 neighbours, DualSPHysics' usual setting)",
        scene: || dam_break(2.0),
        sets: &[],
    },
    Case {
        name: "coast",
        about: "the built-in default scene (synthetic coast, piston), as written: ~4.3e3 fluid",
        scene: || scene::DEFAULT_SCENE.to_string(),
        sets: &["dem.path=builtin:coast_default.asc"],
    },
    Case {
        name: "paper",
        about: "configs/debroux2001.toml with the f64 pair passes: the paper's scene at 13 m (~1.5e5 fluid, 5.6e5 boundary)",
        scene: || include_str!("../configs/debroux2001.toml").to_string(),
        sets: &[
            "dem.path=builtin:coast_default.asc",
            "solver.pair_precision=f64",
        ],
    },
    Case {
        name: "still_water",
        about: "still water 0.5 m deep in a 1 m square tank, ~1e5 fluid",
        scene: still_water,
        sets: &[],
    },
    Case {
        name: "effect_wendland",
        about: "dam_break_h13 with kernel = wendland_c2",
        scene: || dam_break(1.3),
        sets: &["solver.kernel=wendland_c2"],
    },
    Case {
        name: "effect_artificial",
        about: "dam_break_h13 with artificial viscosity (α = 0.02)",
        scene: || dam_break(1.3),
        sets: &[
            "solver.viscosity.model=artificial",
            "solver.viscosity.alpha=0.02",
        ],
    },
    Case {
        name: "effect_laminar",
        about: "dam_break_h13 with laminar viscosity",
        scene: || dam_break(1.3),
        sets: &["solver.viscosity.model=laminar"],
    },
    Case {
        name: "effect_molteni",
        about: "dam_break_h13 with Molteni δ-SPH (δ = 0.1)",
        scene: || dam_break(1.3),
        sets: &["solver.density_diffusion.model=molteni"],
    },
    Case {
        name: "effect_fourtakas",
        about: "dam_break_h13 with Fourtakas density diffusion",
        scene: || dam_break(1.3),
        sets: &["solver.density_diffusion.model=fourtakas"],
    },
    Case {
        name: "effect_xsph",
        about: "dam_break_h13 with XSPH (ε = 0.5)",
        scene: || dam_break(1.3),
        sets: &["solver.xsph.epsilon=0.5"],
    },
    Case {
        name: "effect_shifting",
        about: "dam_break_h13 with particle shifting (A = 2)",
        scene: || dam_break(1.3),
        sets: &["solver.shifting.coefficient=2.0"],
    },
    Case {
        name: "effect_shifting_sun",
        about: "dam_break_h13 with δ+-SPH's particle shifting (form = sun)",
        scene: || dam_break(1.3),
        sets: &["solver.shifting.form=sun"],
    },
    Case {
        name: "effect_tensile",
        about: "dam_break_h13 with the δ+-SPH tensile instability control",
        scene: || dam_break(1.3),
        sets: &["solver.tensile_control.surface_threshold=2.9"],
    },
    Case {
        name: "effect_dynamic",
        about: "dam_break_h13 with dynamic boundaries only (no repulsion)",
        scene: || dam_break(1.3),
        sets: &["solver.boundary.model=dynamic"],
    },
    Case {
        name: "effect_repulsive",
        about: "dam_break_h13 with Monaghan repulsive boundaries only",
        scene: || dam_break(1.3),
        sets: &["solver.boundary.model=repulsive"],
    },
    Case {
        name: "effect_symplectic",
        about: "dam_break_h13 with the symplectic integrator (two evaluations a step)",
        scene: || dam_break(1.3),
        sets: &["solver.integrator=symplectic"],
    },
    Case {
        name: "lean_lists_off",
        about: "dam_break_h13 with solver.neighbour_lists = false (neighbours found twice, \
                ~900 B less per fluid particle)",
        scene: || dam_break(1.3),
        sets: &["solver.neighbour_lists=false"],
    },
    Case {
        name: "f32_dam_break_h13",
        about: "dam_break_h13 with solver.pair_precision = f32 (sixteen pairs at a time, no lists)",
        scene: || dam_break(1.3),
        sets: &["solver.pair_precision=f32"],
    },
    Case {
        name: "f32_dam_break_h2",
        about: "dam_break_h2 with solver.pair_precision = f32",
        scene: || dam_break(2.0),
        sets: &["solver.pair_precision=f32"],
    },
    Case {
        name: "f32_paper",
        about: "configs/debroux2001.toml as written (solver.pair_precision = f32)",
        scene: || include_str!("../configs/debroux2001.toml").to_string(),
        sets: &[
            "dem.path=builtin:coast_default.asc",
            "solver.pair_precision=f32",
        ],
    },
    Case {
        name: "idle_boundary_x1",
        about: "still_water in a tank 0.6 m tall: the walls above the water are idle boundary",
        scene: still_water,
        sets: &["particles.tank.size=[1.0, 1.0, 0.6]"],
    },
    Case {
        name: "idle_boundary_x4",
        about: "still_water in a tank 2.4 m tall: the walls above the water are idle boundary",
        scene: still_water,
        sets: &["particles.tank.size=[1.0, 1.0, 2.4]"],
    },
    Case {
        name: "idle_boundary_x8",
        about: "still_water in a tank 4.8 m tall: the walls above the water are idle boundary",
        scene: still_water,
        sets: &["particles.tank.size=[1.0, 1.0, 4.8]"],
    },
];

/// Finds a case by name.
pub fn case(name: &str) -> Result<&'static Case> {
    CASES.iter().find(|c| c.name == name).with_context(|| {
        let names: Vec<&str> = CASES.iter().map(|c| c.name).collect();
        format!(
            "--case {name}: no such benchmark case; the cases are {} (see runup bench --list)",
            names.join(", ")
        )
    })
}

/// Arguments of `runup bench`.
#[derive(Args, Debug, Clone)]
pub struct BenchArgs {
    /// Print one JSON object per measured run (one per line) instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Case to run (see --list); all of them if omitted.
    #[arg(long)]
    pub case: Option<String>,
    /// Rescale the case's spacings to reach about this many fluid particles (e.g. 3e5).
    #[arg(long, value_parser = parse_count)]
    pub particles: Option<usize>,
    /// Threads of the solver's pool (0: all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Measured steps.
    #[arg(long, default_value_t = 10)]
    pub steps: u64,
    /// Warm-up steps before measuring.
    #[arg(long, default_value_t = 2)]
    pub warmup: u64,
    /// Time this many blocks of --steps steps one after the other and report the fastest
    /// (on a shared machine the fastest block is the one least disturbed by other programs).
    #[arg(long, default_value_t = 1)]
    pub repeat: u64,
    /// Time per step against N: run the case (default dam_break_h13) at each of --sizes.
    #[arg(long)]
    pub scaling: bool,
    /// Fluid particle counts for --scaling, comma-separated (1e6 takes ~2 GB and minutes).
    #[arg(long, value_delimiter = ',', value_parser = parse_count, default_value = "1e4,3e4,1e5")]
    pub sizes: Vec<usize>,
    /// Two-thread speed-up measured in one process: one solver (default case f32_paper)
    /// steps its blocks alternately in a 1-thread pool and a pool of --threads threads (0: all
    /// cores), --repeat pairs of adjacent blocks (ABBA order), and the speed-up of each pair
    /// is reported. Adjacent blocks share the machine's load, so the ratio is steadier than
    /// that of two separate runs on a shared machine.
    #[arg(long, conflicts_with = "scaling")]
    pub speedup: bool,
    /// List the cases and exit.
    #[arg(long)]
    pub list: bool,
}

fn parse_count(s: &str) -> Result<usize, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number of particles (e.g. 1e5 or 100000)"))?;
    if !(v.is_finite() && v >= 1.0) {
        return Err(format!("`{s}`: give at least 1 particle"));
    }
    Ok(v.round() as usize)
}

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

/// Where the run ran.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Machine {
    /// CPU model (`model name` of /proc/cpuinfo).
    pub cpu_model: String,
    /// Cores available to this process.
    pub cores: usize,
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

/// Reads a `Vm*:` line of /proc/self/status in bytes.
fn proc_status_bytes(key: &str) -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with(key))?;
    let kib: u64 = line[key.len()..]
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    Some(kib * 1024)
}

/// Current resident set size \[bytes\] (0 where /proc is absent).
fn rss_now() -> u64 {
    proc_status_bytes("VmRSS:").unwrap_or(0)
}

/// Peak resident set size [bytes]: VmHWM, or getrusage's ru_maxrss (KiB on Linux).
fn rss_peak() -> u64 {
    proc_status_bytes("VmHWM:").unwrap_or_else(|| {
        // SAFETY: getrusage writes into the struct we pass; RUSAGE_SELF is always valid.
        let mut u: libc::rusage = unsafe { std::mem::zeroed() };
        if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) } != 0 {
            return 0;
        }
        u.ru_maxrss.max(0) as u64 * 1024
    })
}

/// Resets the peak RSS to the current RSS (Linux: "5" into /proc/self/clear_refs).
fn reset_peak_rss() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

/// The CPU model and the cores this process may use.
pub fn machine() -> Machine {
    let cpu_model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into());
    Machine {
        cpu_model,
        cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
    }
}

fn source(case: &Case) -> Source {
    Source::Text {
        text: (case.scene)(),
        name: format!("bench case {}", case.name),
    }
}

/// `sets` plus the spacings of `base` multiplied by `scale` (those the scene sets explicitly).
fn scaled_sets(case: &Case, base: &runup_particles::ParticlesConfig, scale: f64) -> Vec<String> {
    let mut sets: Vec<String> = case.sets.iter().map(|s| s.to_string()).collect();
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

fn fluid(p: &Prepared) -> usize {
    p.generated.particles.count(Kind::Fluid)
}

/// The overrides that bring `case` to about `target` fluid particles: the spacings scaled by
/// (N/target)^(1/3), then once more from the count that gave, keeping whichever scale comes
/// closer (lattices round to whole rows, so the count jumps). The trial scenes are generated
/// and dropped here.
fn sets_for(case: &Case, target: Option<usize>) -> Result<Vec<String>> {
    let sets: Vec<String> = case.sets.iter().map(|s| s.to_string()).collect();
    let Some(target) = target else {
        return Ok(sets);
    };
    let src = source(case);
    let base = scene::prepare(&src, &sets)?;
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
        let n = fluid(&scene::prepare(&src, &scaled_sets(case, &cfg, scale))?);
        last = (scale, n);
        if miss(n) < miss(best.1) {
            best = last;
        }
    }
    Ok(scaled_sets(case, &cfg, best.0))
}

/// Generates a case's scene with `sets` applied: its solver section, its particles (the DEM
/// is dropped) and their counts.
fn generate(
    case: &Case,
    sets: &[String],
) -> Result<(
    runup_solver::SolverConfig,
    runup_particles::Generated,
    Counts,
)> {
    let prepared = scene::prepare(&source(case), sets)?;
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
struct Block {
    wall: f64,
    cpu: f64,
    particle_steps: u64,
    pairs: u64,
    boundary_pairs: u64,
    neighbours: f64,
    phases: Phases,
    sim_time: f64,
    lost: u64,
}

/// Times `steps` steps of `solver`.
fn block(solver: &mut Solver, solid: usize, steps: u64) -> Block {
    let (prof0, t_sim0, lost0) = (solver.profile(), solver.state().time, solver.state().lost);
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
        lost: solver.state().lost - lost0,
    }
}

/// Runs one case: generation, solver set-up, warm-up, then `repeat` blocks of `steps`
/// measured steps (the fastest is reported), in a pool of `threads` threads (0: all cores).
pub fn run_case(
    case: &Case,
    particles: Option<usize>,
    threads: usize,
    warmup: u64,
    steps: u64,
    repeat: u64,
) -> Result<Report> {
    if steps == 0 || repeat == 0 {
        bail!("--steps {steps} --repeat {repeat}: measure at least 1 step in at least 1 block");
    }
    let (pool, threads) = crate::pipeline::thread_pool(threads, "runup-bench")?;
    let sets = sets_for(case, particles)?;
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
/// a load that grows or fades through the run favours neither. The solver's results do not
/// depend on the thread count (bitwise), so both pools step the same flow.
pub fn run_speedup(
    case: &Case,
    particles: Option<usize>,
    threads: usize,
    warmup: u64,
    steps: u64,
    pairs: u64,
) -> Result<SpeedupReport> {
    if steps == 0 || pairs == 0 {
        bail!("--steps {steps} --repeat {pairs}: measure at least 1 step in at least 1 pair");
    }
    let (pool, threads) = crate::pipeline::thread_pool(threads, "runup-bench")?;
    if threads < 2 {
        bail!(
            "--speedup compares 1 thread with --threads {threads}: give --threads 2 or more \
             (or 0, all cores, on a machine with several)"
        );
    }
    let (one, _) = crate::pipeline::thread_pool(1, "runup-bench-1")?;
    let (cfg, generated, counts) = generate(case, &sets_for(case, particles)?)?;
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
fn emit_speedup(args: &BenchArgs, r: &SpeedupReport, out: &mut impl Write) -> Result<()> {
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

const HEADER: &str = "case            thr    fluid  boundary  neigh steps   s/step  busy  p-steps/s    per core  inter/s/core  inter/cpu-s search  inter  integ   snap  B/part  peak B/p";

fn row(r: &Report) -> String {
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

fn emit(args: &BenchArgs, r: &Report, out: &mut impl Write) -> Result<()> {
    if args.json {
        writeln!(out, "{}", serde_json::to_string(r)?)?;
    } else {
        writeln!(out, "{}", row(r))?;
    }
    out.flush()?;
    Ok(())
}

/// Runs one case in a child `runup bench --json` process and reads its report.
fn run_child(case: &Case, particles: Option<usize>, args: &BenchArgs) -> Result<Report> {
    let exe =
        std::env::current_exe().context("cannot find the runup executable to run a case in")?;
    let mut cmd = Command::new(exe);
    cmd.args(["bench", "--json", "--case", case.name])
        .args(["--threads", &args.threads.to_string()])
        .args(["--steps", &args.steps.to_string()])
        .args(["--warmup", &args.warmup.to_string()])
        .args(["--repeat", &args.repeat.to_string()]);
    if let Some(n) = particles {
        cmd.args(["--particles", &n.to_string()]);
    }
    let out = cmd
        .stderr(Stdio::inherit())
        .output()
        .with_context(|| format!("bench case {}: cannot start a child process", case.name))?;
    if !out.status.success() {
        bail!(
            "bench case {}: the child process failed ({})",
            case.name,
            out.status
        );
    }
    let text = String::from_utf8_lossy(&out.stdout);
    serde_json::from_str(text.trim()).with_context(|| {
        format!(
            "bench case {}: unreadable report from the child: {text}",
            case.name
        )
    })
}

/// `runup bench`.
pub fn main(args: &BenchArgs) -> Result<()> {
    let mut out = std::io::stdout().lock();
    if args.list {
        for c in CASES {
            writeln!(out, "{:<15} {}", c.name, c.about)?;
        }
        return Ok(());
    }
    if args.speedup {
        let c = case(args.case.as_deref().unwrap_or("f32_paper"))?;
        let r = run_speedup(
            c,
            args.particles,
            args.threads,
            args.warmup,
            args.steps,
            args.repeat,
        )?;
        return emit_speedup(args, &r, &mut out);
    }
    let cases: Vec<&Case> = match &args.case {
        Some(name) => vec![case(name)?],
        None if args.scaling => vec![case("dam_break_h13")?],
        // The effect and idle-boundary cases run only by name (tools/bench_effects.sh).
        None => CASES
            .iter()
            .filter(|c| !c.name.starts_with("effect_") && !c.name.starts_with("idle_"))
            .collect(),
    };
    if args.scaling && args.particles.is_some() {
        bail!("--scaling takes its sizes from --sizes, not --particles");
    }
    if args.steps == 0 || args.repeat == 0 {
        bail!(
            "--steps {} --repeat {}: measure at least 1 step in at least 1 block",
            args.steps,
            args.repeat
        );
    }
    if !args.json {
        writeln!(out, "{HEADER}")?;
    }
    let plan: Vec<(&Case, Option<usize>)> = if args.scaling {
        args.sizes.iter().map(|&n| (cases[0], Some(n))).collect()
    } else {
        cases.iter().map(|&c| (c, args.particles)).collect()
    };
    // Several runs go one per child process, so each one's RSS starts clean.
    let isolated = plan.len() > 1;
    let mut reports = Vec::new();
    for (c, n) in plan {
        let r = if isolated {
            run_child(c, n, args)?
        } else {
            run_case(c, n, args.threads, args.warmup, args.steps, args.repeat)?
        };
        emit(args, &r, &mut out)?;
        reports.push(r);
    }
    if !args.json {
        if args.scaling {
            writeln!(out, "\ntime per step against N ({}):", cases[0].name)?;
            writeln!(
                out,
                "{:>9} {:>9} {:>7} {:>10} {:>13} {:>13} {:>11} {:>7} {:>8}",
                "fluid",
                "total",
                "neigh",
                "s/step",
                "wall ns/p-st",
                "CPU ns/p-st",
                "CPU vs 1st",
                "search",
                "B/part"
            )?;
            let cpu_unit = |r: &Report| 1e9 / r.particle_steps_per_cpu_s.max(1e-300);
            let first = reports.first().map_or(1.0, cpu_unit);
            for r in &reports {
                writeln!(
                    out,
                    "{:>9} {:>9} {:>7.1} {:>10.4} {:>13.0} {:>13.0} {:>11.2} {:>6.1}% {:>8.0}",
                    r.particles.fluid,
                    r.particles.total,
                    r.neighbours_per_particle,
                    r.time_per_step_s,
                    1e9 / r.particle_steps_per_s.max(1e-300),
                    cpu_unit(r),
                    cpu_unit(r) / first,
                    100.0 * r.fractions.search,
                    r.bytes_per_particle
                )?;
            }
        }
        let m = machine();
        writeln!(
            out,
            "\nrevision {}, {} ({} cores); per core = per thread; p-steps = fluid particle-steps; \
             B/part = resident bytes per particle above the pre-scene RSS",
            env!("RUNUP_GIT_REVISION"),
            m.cpu_model,
            m.cores
        )?;
    }
    Ok(())
}
