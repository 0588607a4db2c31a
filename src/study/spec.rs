//! A study file, loaded and validated: its base scene, the runs its sweeps make, its reference
//! case; and the measured row of one run.

use super::cases::{self, Reference};
use anyhow::{anyhow, bail, Context, Result};
use runup_scene::{self, Source};
use runup_state::Fnv64;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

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
                let (mut sc, canonical) =
                    runup_scene::parse(&base_text, &what, &all, Some(&base_dir))?;
                // Hash the scene with its defaults filled in, so two ways of writing one run
                // are one run; `solver.simd` left out, as the scene hash leaves it (every copy
                // of the pair passes gives the same bits).
                sc.solver.simd = runup_solver::Simd::Auto;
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
