//! `runup study STUDY.toml [--out DIR]`: what accuracy costs in time.
//!
//! A study file names a base scene (`scene = "path.toml"`, relative to the study file, or an
//! inline `[base]` table), a reference case (`[reference] case = …`, see [`Reference`]) and
//! sweeps of settings (`[[sweep]] name = …, vary = { "key.path" = [values…] }`). Each knob is
//! any scene key, applied like `runup run --set key=value`, so a new knob needs no code. A sweep
//! runs the Cartesian product of its lists; the study runs every sweep's runs (a run two sweeps
//! share runs once). For each run it records wall and CPU time, particles, steps and the case's
//! error metrics, and writes (see [`report`]):
//!
//! - `study.csv`: one row per run, keyed by `id`, a hash of the run's whole scene (defaults
//!   filled in) and reference. A run whose id is already in `study.csv` is not run again, so a
//!   study stopped part-way (or extended with new sweeps) resumes where it stopped;
//! - `study.md`: the table, the Pareto front, the convergence orders;
//! - `error_vs_wall.png` (log–log, one point per run, Pareto front ringed) and
//!   `error_vs_dp.png` (the runs that differ only in `particles.fluid_spacing`, with the
//!   fitted order err ≈ C·dpᵖ).
//!
//! Runs step the solver directly (no output files) in a rayon pool of `threads` threads
//! (default 1), one after another; a progress bar shows the run and its simulated time.

mod calibrate;
pub mod cases;
pub mod probe;
pub mod report;
pub mod runup;
mod spec;

pub use calibrate::{calibrate, human, Calibration};
pub use cases::Reference;
pub use spec::{Row, RunSpec, Study, SPACING_KEY};

use crate::process::cpu_time;
use anyhow::{anyhow, bail, Context, Result};
use runup_scene as scene;
use runup_solver::Solver;
use runup_state::Kind;
use std::collections::HashMap;
use std::path::PathBuf;
use std::time::Instant;

/// How a study runs.
#[derive(Debug, Clone)]
pub struct Options {
    /// Output folder (created).
    pub out: PathBuf,
    /// Show a progress bar (on a terminal).
    pub progress: bool,
}

/// What [`run`] did.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// Every run's row, in the study's order.
    pub rows: Vec<Row>,
    /// Runs made now.
    pub ran: usize,
    /// Runs whose rows were found in `study.csv` and not redone.
    pub reused: usize,
    /// The convergence fits of the report.
    pub fits: Vec<report::Fit>,
}

/// Runs a study's missing runs, rewriting `study.csv` after each, then writes the report.
pub fn run(study: &Study, opts: &Options) -> Result<Outcome> {
    std::fs::create_dir_all(&opts.out)
        .with_context(|| format!("cannot create {}", opts.out.display()))?;
    let csv_path = opts.out.join("study.csv");
    let previous = report::read_csv(&csv_path, study)?;
    let (pool, _) = crate::process::thread_pool(study.threads, "runup-study")?;
    let n = study.runs.len();
    let pb = if opts.progress {
        indicatif::ProgressBar::new(1000)
    } else {
        indicatif::ProgressBar::hidden()
    };
    pb.set_style(
        indicatif::ProgressStyle::with_template("{prefix} [{bar:30}] {msg}")
            .map_err(|e| anyhow!("progress bar template: {e}"))?
            .progress_chars("=> "),
    );
    let say = |line: String| {
        if pb.is_hidden() {
            eprintln!("{line}");
        } else {
            pb.println(line);
        }
    };
    let mut done: HashMap<String, Row> = previous;
    let (mut ran, mut reused) = (0, 0);
    for (k, spec) in study.runs.iter().enumerate() {
        let label = describe(&spec.settings);
        if done.contains_key(&spec.id) {
            reused += 1;
            say(format!(
                "run {}/{n} ({label}): in {} already, not redone",
                k + 1,
                csv_path.display()
            ));
            continue;
        }
        pb.set_prefix(format!("run {}/{n}", k + 1));
        pb.set_position(0);
        let row = pool
            .install(|| execute(study, spec, &pb, &label))
            .with_context(|| format!("{}: run {}/{n} ({label})", study.path.display(), k + 1))?;
        say(format!(
            "run {}/{n} ({label}): {} fluid, {} steps, {:.1} s wall, {} = {}",
            k + 1,
            row.fluid,
            row.steps,
            row.wall_s,
            study.reference.metric_names()[0],
            report::fmt_metric(row.metrics[0])
        ));
        report::write_series(&opts.out, &row)?;
        done.insert(spec.id.clone(), row);
        ran += 1;
        let rows: Vec<Row> = study
            .runs
            .iter()
            .filter_map(|r| done.get(&r.id).cloned())
            .collect();
        report::write_csv(&csv_path, study, &rows)?;
    }
    pb.finish_and_clear();
    let rows: Vec<Row> = study
        .runs
        .iter()
        .filter_map(|r| done.get(&r.id).cloned())
        .collect();
    report::write_csv(&csv_path, study, &rows)?;
    let fits = report::write_report(&opts.out, study, &rows)?;
    Ok(Outcome {
        rows,
        ran,
        reused,
        fits,
    })
}

/// `key=value …` of a run's overrides, keys shortened to their last part.
pub fn describe(settings: &[(String, String)]) -> String {
    settings
        .iter()
        .map(|(k, v)| {
            format!(
                "{}={}",
                k.rsplit('.').next().unwrap_or(k),
                v.trim_matches('"')
            )
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// One run: generate, step to each of the probe's instants, observe, score.
fn execute(study: &Study, spec: &RunSpec, pb: &indicatif::ProgressBar, label: &str) -> Result<Row> {
    let t0 = Instant::now();
    let c0 = cpu_time();
    let sets: Vec<String> = (study.base_sets.iter().cloned())
        .chain(spec.settings.iter().map(|(k, v)| format!("{k}={v}")))
        .collect();
    let mut prep = crate::pipeline::preparing(|| scene::prepare(&study.source, &sets))?;
    let mut probe = study.reference.probe(&prep)?;
    probe.initialise(&mut prep.generated);
    let g = &prep.generated;
    let (dp, dimensions) = (g.fluid_spacing, g.dimensions);
    let fluid = g.particles.count(Kind::Fluid);
    let particles = g.particles.len();
    let cfg = prep.scene.solver.clone();
    let mut solver = Solver::new(&cfg, prep.generated);
    let times = probe.times();
    let end = times.last().copied().unwrap_or(0.0);
    for (k, &t) in times.iter().enumerate() {
        let target = t - 1e-12 * t.abs().max(1.0);
        while solver.state().time < target {
            if crate::pipeline::interrupted() {
                bail!(
                    "interrupted at t = {:.4} s: this run is not recorded; the runs before it \
                     are in study.csv, and the same `runup study` resumes",
                    solver.state().time
                );
            }
            solver.step(t);
            let st = solver.state();
            if st.step.is_multiple_of(16) {
                pb.set_position((1000.0 * st.time / end.max(1e-300)) as u64);
                pb.set_message(format!("{label}: t = {:.4} / {end:.4} s", st.time));
            }
        }
        probe.observe(k, &solver);
    }
    let st = solver.state();
    Ok(Row {
        spec: spec.clone(),
        dp,
        dimensions,
        fluid,
        particles,
        steps: st.step,
        sim_time: st.time,
        wall_s: t0.elapsed().as_secs_f64(),
        cpu_s: cpu_time() - c0,
        lost: st.losses.total(),
        metrics: probe.metrics(),
        series: probe.series(),
    })
}
