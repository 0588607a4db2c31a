//! Scenario ensembles: `runup sweep SWEEP.toml`.
//!
//! A sweep file names a base scene and the settings that vary (see
//! `configs/sweeps/example.toml`):
//!
//! ```toml
//! [sweep]
//! base = "../default.toml"   # scene file, relative to this file; "builtin": the built-in scene
//! name = "paddle"            # optional (default: the file's stem)
//!
//! [set]                      # overrides every scenario gets, like --set
//! "run.end_time" = 60
//!
//! [grid]                     # cartesian product of these lists
//! "wavemaker.v_max" = [120, 180]
//! "wavemaker.aim.angle" = [0, 15]
//!
//! [[scenario]]               # and/or an explicit list (each is combined with every grid point)
//! name = "high-tide"
//! "particles.sea_level" = 2.0
//! ```
//!
//! [`expand`] turns it into one folder per scenario, `DIR/NAME/scene.toml`, NAME made from the
//! settings ([`Scenario::name`]). [`run_local`] runs them N at a time as child `runup run`
//! processes ([`runner`]), with bookkeeping in `DIR/NAME/status.json`, and [`table`] gathers
//! `DIR/summary.csv` and `DIR/summary.md`; [`slurm`] writes a job-array script instead.

pub mod runner;
mod scenario;
pub mod slurm;
pub mod status;
pub mod table;

use anyhow::{anyhow, bail, Context, Result};
use runup_scene as scene;
use runup_state::Fnv64;
use serde::Deserialize;
use std::path::{Path, PathBuf};

pub use runner::{run_local, LocalOptions};
pub use scenario::{value_text, Scenario, Setting};

use scenario::sanitize;

/// `[sweep]` of a sweep file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepSection {
    /// The base scene: a path relative to the sweep file, or "builtin".
    base: String,
    /// Name of the sweep (default: the sweep file's stem).
    #[serde(default)]
    name: Option<String>,
}

/// A sweep file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepFile {
    sweep: SweepSection,
    #[serde(default)]
    set: toml::Table,
    #[serde(default)]
    grid: toml::Table,
    #[serde(default)]
    scenario: Vec<toml::Table>,
}

/// A parsed sweep: its name and scenarios (not yet written).
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The sweep file.
    pub file: PathBuf,
    /// The sweep's name.
    pub name: String,
    /// The base scene's file (None: the built-in default scene).
    pub base: Option<PathBuf>,
    /// Settings every scenario gets (`[set]`).
    pub common: Vec<Setting>,
    /// The scenarios' own settings, with their `name` if given, in expansion order.
    pub points: Vec<(Option<String>, Vec<Setting>)>,
}

/// Flattens nested tables into dotted keys (so `a.b = 1` and `"a.b" = 1` mean the same).
fn flatten(prefix: &str, t: &toml::Table, out: &mut Vec<Setting>) {
    for (k, v) in t {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(inner) => flatten(&key, inner, out),
            v => out.push((key, v.clone())),
        }
    }
}

/// Reads a sweep file and lists its scenarios (nothing is written).
pub fn load(file: &Path) -> Result<Sweep> {
    let text = std::fs::read_to_string(file)
        .with_context(|| format!("cannot read sweep file {}", file.display()))?;
    let f: SweepFile = toml::from_str(&text).map_err(|e| {
        anyhow!(
            "{}: {e}(a sweep file has [sweep] base = \"SCENE\", optional [set], [grid] and \
             [[scenario]]; see configs/sweeps/example.toml)",
            file.display()
        )
    })?;
    let at = file.display();
    let dir = file.parent().unwrap_or(Path::new("."));
    let base = match f.sweep.base.as_str() {
        "builtin" => None,
        p => Some(dir.join(p)),
    };
    let name = match &f.sweep.name {
        Some(n) => n.clone(),
        None => file
            .file_stem()
            .map_or("sweep".into(), |s| s.to_string_lossy().into_owned()),
    };
    let mut common = Vec::new();
    flatten("", &f.set, &mut common);
    // The grid: each leaf is a non-empty list of values (tables of keys are flattened).
    let mut axes: Vec<Setting> = Vec::new();
    flatten("", &f.grid, &mut axes);
    let mut grid: Vec<(String, Vec<toml::Value>)> = Vec::new();
    for (k, v) in axes {
        match v {
            toml::Value::Array(a) if !a.is_empty() => grid.push((k, a)),
            _ => bail!(
                "{at}: [grid] key `{k}`: expected a non-empty list of values, e.g. {k} = [1, 2]"
            ),
        }
    }
    let mut points: Vec<Vec<Setting>> = vec![Vec::new()];
    for (k, values) in &grid {
        points = points
            .into_iter()
            .flat_map(|p| {
                values.iter().map(move |v| {
                    let mut q = p.clone();
                    q.push((k.clone(), v.clone()));
                    q
                })
            })
            .collect();
    }
    let mut explicit: Vec<(Option<String>, Vec<Setting>)> = Vec::new();
    for (i, s) in f.scenario.iter().enumerate() {
        let mut t = s.clone();
        let name = match t.remove("name") {
            None => None,
            Some(toml::Value::String(n)) if !sanitize(&n).is_empty() => Some(n),
            Some(v) => bail!(
                "{at}: [[scenario]] {} : name = {v}: expected a non-empty string",
                i + 1
            ),
        };
        let mut set = Vec::new();
        flatten("", &t, &mut set);
        if let Some((k, _)) = set.iter().find(|(k, _)| grid.iter().any(|(g, _)| g == k)) {
            bail!(
                "{at}: [[scenario]] {}: `{k}` is also a [grid] key; set it in one of them",
                i + 1
            );
        }
        explicit.push((name, set));
    }
    if explicit.is_empty() {
        explicit.push((None, Vec::new()));
    }
    let mut all = Vec::new();
    for (name, set) in &explicit {
        for p in &points {
            let mut s = set.clone();
            s.extend(p.iter().cloned());
            all.push((name.clone(), s));
        }
    }
    Ok(Sweep {
        file: file.to_path_buf(),
        name,
        base,
        common,
        points: all,
    })
}

/// Folder names for the scenarios: the scenario's `name` (if given), then `key=value` for each
/// of its settings, joined by `_`. The key is its last component unless two varying keys share
/// it (then the whole key). Values that are lists or tables, and names over 100 characters,
/// are shortened with a hash of what they stand for. Two scenarios with the same name are
/// refused.
fn names(points: &[(Option<String>, Vec<Setting>)], at: &str) -> Result<Vec<String>> {
    let keys: Vec<&String> = points
        .iter()
        .flat_map(|(_, s)| s.iter().map(|(k, _)| k))
        .collect();
    let last = |k: &str| k.rsplit('.').next().unwrap_or(k).to_string();
    let short = |k: &String| {
        let l = last(k);
        if keys.iter().any(|o| *o != k && last(o) == l) {
            k.clone()
        } else {
            l
        }
    };
    let hash = |s: &str| format!("h{:08x}", Fnv64::of(s.as_bytes()) as u32);
    let mut out: Vec<String> = Vec::new();
    for (name, set) in points {
        let mut parts: Vec<String> = name.iter().map(|n| sanitize(n)).collect();
        for (k, v) in set {
            let val = match v {
                toml::Value::Array(_) | toml::Value::Table(_) => hash(&v.to_string()),
                v => sanitize(&value_text(v)),
            };
            parts.push(format!("{}={val}", sanitize(&short(k))));
        }
        let mut n = if parts.is_empty() {
            "base".to_string()
        } else {
            parts.join("_")
        };
        if n.len() > 100 {
            let h = hash(&n);
            n = format!("{}-{h}", &n[..90]);
        }
        if let Some(i) = out.iter().position(|o| *o == n) {
            bail!(
                "{at}: scenarios {} and {} would share the folder `{n}`; give them different \
                 `name`s or settings",
                i + 1,
                out.len() + 1
            );
        }
        out.push(n);
    }
    Ok(out)
}

/// The default output folder of a sweep: `out/NAME`.
pub fn default_out(sweep: &Sweep) -> PathBuf {
    PathBuf::from("out").join(sanitize(&sweep.name))
}

/// Expands the sweep into `dir`: writes `dir/NAME/scene.toml` for every scenario (only when
/// its text changed, so a finished scenario's folder is left as it is) after validating it as
/// `runup run` would (unknown keys and bad values name the scenario and key), and
/// `dir/manifest.json` listing them.
pub fn expand(sweep: &Sweep, dir: &Path) -> Result<Vec<Scenario>> {
    let at = sweep.file.display().to_string();
    let (base_text, base_dir) = match &sweep.base {
        None => (scene::DEFAULT_SCENE.to_string(), None),
        Some(p) => (
            std::fs::read_to_string(p)
                .with_context(|| format!("{at}: cannot read the base scene {}", p.display()))?,
            Some(p.parent().unwrap_or(Path::new(".")).to_path_buf()),
        ),
    };
    let base_name = sweep
        .base
        .as_ref()
        .map_or("the built-in scene".to_string(), |p| {
            p.display().to_string()
        });
    let base: toml::Table = toml::from_str(&base_text).map_err(|e| anyhow!("{base_name}: {e}"))?;
    let names = names(&sweep.points, &at)?;
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create sweep folder {}", dir.display()))?;
    let mut out = Vec::new();
    for (name, (_, settings)) in names.into_iter().zip(&sweep.points) {
        let mut t = base.clone();
        for (k, v) in sweep.common.iter().chain(settings) {
            scene::set_key(&mut t, k, v.clone())
                .map_err(|e| anyhow!("{at}: scenario {name}: key `{k}`: {e}"))?;
        }
        let label = format!("{at}: scenario {name}");
        let text = toml::to_string(&t)?;
        // Validated and anchored (relative DEM paths become absolute) as `runup run` would.
        let (_, canonical) = scene::parse(&text, &label, &[], base_dir.as_deref())?;
        let sdir = dir.join(&name);
        std::fs::create_dir_all(&sdir)
            .with_context(|| format!("cannot create {}", sdir.display()))?;
        let path = sdir.join("scene.toml");
        let settings_line = settings
            .iter()
            .map(|(k, v)| format!("{k} = {v}"))
            .collect::<Vec<_>>()
            .join(", ");
        let file_text = format!(
            "# Scenario `{name}` of the sweep {at} (base {base_name}): {settings_line}\n\
             # Written by `runup sweep`; edit the sweep file, not this file.\n\n{canonical}"
        );
        if std::fs::read_to_string(&path).ok().as_deref() != Some(&file_text) {
            std::fs::write(&path, &file_text)
                .with_context(|| format!("cannot write {}", path.display()))?;
        }
        // The hash `runup run` will compute for this file.
        let (_, reparsed) = scene::parse(&file_text, &label, &[], Some(&sdir))?;
        out.push(Scenario {
            name,
            settings: settings.clone(),
            scene: path,
            hash: scene::scene_hash(&reparsed),
            text: reparsed,
        });
    }
    let manifest: Vec<serde_json::Value> = out
        .iter()
        .map(|s| {
            serde_json::json!({
                "name": s.name,
                "settings": s.settings_text(),
                "scene": s.scene,
                "scene_hash": format!("{:016x}", s.hash),
            })
        })
        .collect();
    let m = dir.join("manifest.json");
    runup_writers::write_atomic(&m, serde_json::to_string_pretty(&manifest)?.as_bytes())?;
    Ok(out)
}

/// `runup sweep`'s arguments.
#[derive(Debug, clap::Args)]
pub struct SweepArgs {
    /// Sweep file (TOML: `[sweep]` base, `[set]`, `[grid]`, `[[scenario]]`).
    pub file: PathBuf,
    /// Scenarios run at the same time on this machine.
    #[arg(long, default_value_t = 1)]
    pub jobs: usize,
    /// Output folder: one subfolder per scenario, summary.csv, summary.md (default out/NAME).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Solver threads in all, split over the jobs (0: all cores); with --slurm, the threads
    /// (--cpus-per-task) of each task.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Write a Slurm job-array script running the scenarios here instead of running them.
    #[arg(long, value_name = "FILE", conflicts_with = "gather")]
    pub slurm: Option<PathBuf>,
    /// With --slurm: each task's time limit (`#SBATCH --time`, Slurm's format, e.g. 12:00:00
    /// or 2-00:00:00); a task checkpoints 120 s before it and is requeued to resume.
    #[arg(long, value_name = "LIMIT", requires = "slurm", value_parser = slurm_time)]
    pub time: Option<String>,
    /// Only gather the summary table from the scenarios' outputs (e.g. after a Slurm run).
    #[arg(long)]
    pub gather: bool,
}

/// `--time`: Slurm's time format (`MM`, `MM:SS`, `HH:MM:SS`, `D-HH`, `D-HH:MM`,
/// `D-HH:MM:SS`): digits, `:` and one `-` after the days.
fn slurm_time(s: &str) -> std::result::Result<String, String> {
    let (days, clock) = match s.split_once('-') {
        Some((d, c)) => (Some(d), c),
        None => (None, s),
    };
    let digits = |t: &str| !t.is_empty() && t.bytes().all(|b| b.is_ascii_digit());
    let parts: Vec<&str> = clock.split(':').collect();
    if days.is_none_or(digits) && parts.len() <= 3 && parts.iter().all(|p| digits(p)) {
        Ok(s.to_string())
    } else {
        Err(format!(
            "`{s}` is not a Slurm time limit: use MM, HH:MM:SS or D-HH:MM:SS (e.g. 12:00:00)"
        ))
    }
}

/// Runs `runup sweep`.
pub fn main(args: &SweepArgs) -> Result<()> {
    let sweep = load(&args.file)?;
    let dir = args.out.clone().unwrap_or_else(|| default_out(&sweep));
    std::fs::create_dir_all(&dir)
        .with_context(|| format!("cannot create sweep folder {}", dir.display()))?;
    // Absolute, so the scene paths in the Slurm script and manifest work from anywhere.
    let dir = std::fs::canonicalize(&dir).unwrap_or(dir);
    let scenarios = expand(&sweep, &dir)?;
    println!(
        "sweep {}: {} scenarios in {}",
        sweep.name,
        scenarios.len(),
        dir.display()
    );
    let exe = std::env::current_exe().context("cannot find the runup executable")?;
    if let Some(path) = &args.slurm {
        let file = std::fs::canonicalize(&args.file).unwrap_or(args.file.clone());
        let gather = format!(
            "{} sweep {} --out {} --gather",
            slurm::quote(&exe.display().to_string()),
            slurm::quote(&file.display().to_string()),
            slurm::quote(&dir.display().to_string())
        );
        let job = slurm::Job {
            threads: (args.threads > 0).then_some(args.threads),
            time: args.time.as_deref(),
        };
        let text = slurm::script(path, &sweep.name, &scenarios, &dir, &job, &exe, &gather);
        std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))?;
        println!(
            "slurm script: {} (sbatch it; then gather with: {gather})",
            path.display()
        );
        return Ok(());
    }
    if args.gather {
        let paths = table::write(&scenarios, &dir, &sweep.name)?;
        println!("summary: {}", paths.join(", "));
        return Ok(());
    }
    let opts = LocalOptions {
        jobs: args.jobs,
        threads: args.threads,
        exe,
        name: sweep.name.clone(),
    };
    let r = run_local(&scenarios, &dir, &opts);
    println!("summary: {0}/summary.csv {0}/summary.md", dir.display());
    r
}
