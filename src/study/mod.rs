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

pub use calibrate::{calibrate, human, Calibration};
pub use cases::Reference;

use crate::process::cpu_time;
use crate::scene::{self, Source};
use anyhow::{anyhow, bail, Context, Result};
use runup_solver::Solver;
use runup_state::{Fnv64, Kind};
use serde::Deserialize;
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The knob whose levels give the convergence order.
pub const SPACING_KEY: &str = "particles.fluid_spacing";

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct StudyFile {
    name: String,
    #[serde(default)]
    scene: Option<PathBuf>,
    #[serde(default)]
    base: Option<toml::Table>,
    #[serde(default = "default_threads")]
    threads: usize,
    reference: Reference,
    #[serde(default)]
    sweep: Vec<SweepFile>,
}

fn default_threads() -> usize {
    1
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepFile {
    name: String,
    vary: toml::Table,
}

/// One run of a study: a set of `--set` overrides of the base scene.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSpec {
    /// Hash of the run's full scene and reference (16 hex digits): its key in `study.csv`.
    pub id: String,
    /// The sweep it came from (the first, if several share it).
    pub sweep: String,
    /// (key, TOML value) overrides.
    pub settings: Vec<(String, String)>,
    /// Every knob of the study → its value in force in this run (TOML text).
    pub knobs: BTreeMap<String, String>,
}

/// A loaded, validated study.
#[derive(Debug, Clone)]
pub struct Study {
    /// The study's name.
    pub name: String,
    /// The study file.
    pub path: PathBuf,
    /// Where the base scene comes from.
    pub source: Source,
    /// Solver threads per run.
    pub threads: usize,
    /// The reference case.
    pub reference: Reference,
    /// Overrides every run takes before its own: `run.end_time` where the base names none
    /// (the reference sets the instants; a scene needs the key).
    pub base_sets: Vec<String>,
    /// Every knob any sweep varies, sorted.
    pub knobs: Vec<String>,
    /// The runs, in sweep order.
    pub runs: Vec<RunSpec>,
}

/// The value at a dotted key path of a TOML table, as TOML text.
fn lookup(table: &toml::Table, key: &str) -> Option<String> {
    let mut parts = key.split('.').peekable();
    let mut t = table;
    while let Some(part) = parts.next() {
        let v = t.get(part)?;
        if parts.peek().is_none() {
            return Some(v.to_string());
        }
        t = v.as_table()?;
    }
    None
}

impl Study {
    /// Reads and validates a study file: every run's scene is parsed and validated up front,
    /// so a bad knob or value is refused before anything runs.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read study file {}", path.display()))?;
        let name = path.display().to_string();
        let de = toml::Deserializer::parse(&text).map_err(|e| anyhow!("{name}: {e}"))?;
        let f: StudyFile = serde_path_to_error::deserialize(de).map_err(|e| {
            let key = e.path().to_string();
            anyhow!("{name}: key `{key}`: {}", e.into_inner().message())
        })?;
        f.reference.validate().map_err(|e| anyhow!("{name}: {e}"))?;
        if matches!(f.reference, Reference::Lobovsky(_)) && cases::lobovsky_folder().is_none() {
            bail!(
                "{name}: reference case lobovsky reads the measurements from \
                 $RUNUP_REFERENCE_DATA/dam_break/lobovsky_2014/: set RUNUP_REFERENCE_DATA to the \
                 shared data folder (see its SOURCES.md)"
            );
        }
        if f.threads > 1024 {
            bail!(
                "{name}: threads = {}: at most 1024 (0: all cores)",
                f.threads
            );
        }
        let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        let (source, base_text, base_dir) = match (&f.scene, &f.base) {
            (Some(p), None) => {
                let p = dir.join(p);
                let t = std::fs::read_to_string(&p)
                    .with_context(|| format!("{name}: scene = {}: cannot read it", p.display()))?;
                let d = p.parent().unwrap_or(Path::new(".")).to_path_buf();
                (Source::File(p), t, d)
            }
            (None, Some(table)) => {
                let t = toml::to_string(table)?;
                (
                    Source::Text {
                        text: t.clone(),
                        name: format!("[base] of {name}"),
                    },
                    t,
                    PathBuf::from("."),
                )
            }
            _ => bail!(
                "{name}: give the base scene either as `scene = \"file.toml\"` (relative to the \
                 study file) or as an inline [base] table, not both or neither"
            ),
        };
        if f.sweep.is_empty() {
            bail!("{name}: no [[sweep]]: add one, e.g. vary = {{ \"{SPACING_KEY}\" = [0.01, 0.005] }}");
        }
        let mut knobs: Vec<String> = f
            .sweep
            .iter()
            .flat_map(|s| s.vary.keys().cloned())
            .collect();
        knobs.sort();
        knobs.dedup();
        let reference_text = toml::to_string(&f.reference)?;
        // The reference sets the instants a run observes and steps to; a base scene that names
        // no `run.end_time` (which a scene needs) gets the runup case's end, else 1 s, unused.
        let base_table: toml::Table = toml::from_str(&base_text).unwrap_or_default();
        let no_end = !base_table
            .get("run")
            .and_then(|r| r.as_table())
            .is_some_and(|r| r.contains_key("end_time"));
        let base_sets: Vec<String> = no_end
            .then(|| match &f.reference {
                Reference::Runup(r) => format!("run.end_time={}", r.end),
                _ => "run.end_time=1.0".to_string(),
            })
            .into_iter()
            .collect();
        let mut runs: Vec<RunSpec> = Vec::new();
        for (si, sw) in f.sweep.iter().enumerate() {
            let mut lists: Vec<(String, Vec<String>)> = Vec::new();
            for (k, v) in &sw.vary {
                let vals = match v {
                    toml::Value::Array(a) if !a.is_empty() => {
                        a.iter().map(|x| x.to_string()).collect()
                    }
                    _ => bail!(
                        "{name}: key `sweep[{si}].vary.\"{k}\"`: give a non-empty list of values, \
                         e.g. [0.01, 0.005]"
                    ),
                };
                lists.push((k.clone(), vals));
            }
            if lists.is_empty() {
                bail!("{name}: key `sweep[{si}].vary` is empty: name at least one knob");
            }
            let mut combos: Vec<Vec<(String, String)>> = vec![Vec::new()];
            for (k, vals) in &lists {
                combos = combos
                    .into_iter()
                    .flat_map(|c| {
                        vals.iter().map(move |v| {
                            let mut c = c.clone();
                            c.push((k.clone(), v.clone()));
                            c
                        })
                    })
                    .collect();
            }
            for settings in combos {
                let sets: Vec<String> = settings.iter().map(|(k, v)| format!("{k}={v}")).collect();
                let what = format!("{name}: sweep `{}` with {}", sw.name, sets.join(" "));
                let all: Vec<String> = base_sets.iter().chain(&sets).cloned().collect();
                let (sc, canonical) = scene::parse(&base_text, &what, &all, Some(&base_dir))?;
                // Hash the scene with its defaults filled in, so two ways of writing one run
                // are one run.
                let full = toml::to_string(&sc).unwrap_or(canonical);
                let mut h = Fnv64::new();
                h.write(full.as_bytes());
                h.write(b"\n[reference]\n");
                h.write(reference_text.as_bytes());
                let id = format!("{:016x}", h.finish());
                if runs.iter().any(|r| r.id == id) {
                    continue;
                }
                let table: toml::Table = toml::from_str(&full).unwrap_or_default();
                let knob_values = knobs
                    .iter()
                    .map(|k| {
                        let v = settings
                            .iter()
                            .find(|(s, _)| s == k)
                            .map(|(_, v)| v.clone())
                            .or_else(|| lookup(&table, k))
                            .unwrap_or_else(|| "-".into());
                        (k.clone(), v)
                    })
                    .collect();
                runs.push(RunSpec {
                    id,
                    sweep: sw.name.clone(),
                    settings,
                    knobs: knob_values,
                });
            }
        }
        Ok(Self {
            name: f.name,
            path: path.to_path_buf(),
            source,
            threads: f.threads,
            reference: f.reference,
            base_sets,
            knobs,
            runs,
        })
    }
}

/// The measured outcome of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The run.
    pub spec: RunSpec,
    /// Fluid spacing in force \[m\].
    pub dp: f64,
    /// Spatial dimensions.
    pub dimensions: u8,
    /// Fluid particles.
    pub fluid: usize,
    /// All particles (fluid, boundary, piston).
    pub particles: usize,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time reached \[s\].
    pub sim_time: f64,
    /// Wall time of the run: scene generation, stepping and probing \[s\].
    pub wall_s: f64,
    /// CPU time of the process over the run \[s\].
    pub cpu_s: f64,
    /// Particles lost.
    pub lost: u64,
    /// The case's metrics, in [`Reference::metric_names`] order (NaN: not computable).
    pub metrics: Vec<f64>,
    /// The series behind the first metric (`runs/ID.csv`), for the self-convergence.
    pub series: Vec<(f64, f64)>,
}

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
    let mut prep = scene::prepare(&study.source, &sets)?;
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
            if st.step % 16 == 0 {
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
        lost: st.lost,
        metrics: probe.metrics(),
        series: probe.series(),
    })
}
