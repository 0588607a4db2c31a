//! Scene files: TOML, one section per stage, unknown keys and out-of-range values rejected
//! with the key's path. `--set key=value` overrides are applied before validation.
//!
//! [`prepare`] loads a scene (a file, text or the built-in default), reads its DEM, generates
//! its particles and measures the solver's limits on it: what `runup check` prints, what
//! `runup run` runs, and what the solver's tests step. The cross-stage checks (gauges on the
//! DEM, sampling intervals against the time step, a wet paddle) live in `checks`.

use anyhow::{anyhow, bail, Context, Result};
use runup_dem::Dem;
use runup_solver::Derived;
use runup_state::{Fnv64, Generated};
use std::path::{Path, PathBuf};

mod checks;
mod config;
mod diagnostics;
pub mod memory;

pub use config::{RunConfig, Scene};
pub use diagnostics::diagnostics_stage;

use checks::{check_intervals, check_paddle_wet, refuse_off_transect};

/// The built-in default scene (the paper's setting on the project's synthetic coast).
pub const DEFAULT_SCENE: &str = include_str!("../../../configs/default.toml");
/// The default scene's DEM, made by `tools/make-coast-dem`.
pub const DEFAULT_DEM: &str = include_str!("../../../configs/coast_default.asc");
const DEFAULT_DEM_NAME: &str = "coast_default.asc";

/// Where a scene came from.
#[derive(Debug, Clone)]
pub enum Source {
    /// The built-in default scene.
    Builtin,
    /// A scene file.
    File(PathBuf),
    /// Scene text given directly (relative DEM paths resolve from the current folder).
    Text {
        /// The TOML text.
        text: String,
        /// Name used in messages.
        name: String,
    },
}

/// A loaded, validated scene with everything generated: what `check` prints and `run` runs.
pub struct Prepared {
    /// The scene (after overrides).
    pub scene: Scene,
    /// The scene as TOML text (after overrides), stored in the MCAP metadata.
    pub text: String,
    /// The scene hash: FNV-1a of `text` without `solver.simd` and `solver.max_lost_fraction`
    /// ([`scene_hash`]).
    pub hash: u64,
    /// Name for messages.
    pub name: String,
    /// The DEM, for coasts.
    pub dem: Option<Dem>,
    /// Generated particles and domain.
    pub generated: Generated,
    /// Derived solver constants.
    pub derived: Derived,
    /// The solver's limits measured on the scene (Mach number, fewest steps).
    pub limits: runup_solver::limits::Limits,
    /// Warnings about the scene (`runup check` prints them, `runup run` logs them).
    pub warnings: Vec<String>,
    /// The memory the scene was estimated to need before it was generated.
    pub memory: memory::Estimate,
}

/// Parses `value` of a `--set key=value` as TOML (number, bool, array, quoted string), or as a
/// bare string if it is not valid TOML.
fn parse_value(value: &str) -> toml::Value {
    toml::from_str::<toml::Table>(&format!("v = {value}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(value.to_string()))
}

/// The scene hash of a canonical scene text (as [`parse`] returns it): FNV-1a of the text
/// without `solver.simd` and `solver.max_lost_fraction`. The first picks which compiled copy
/// of the pair passes runs, and every copy gives the same bits; the second is how many
/// particles a run may lose before it stops, which changes no bit of what it computes. So
/// neither is part of what a scene computes: a run may resume (a run stopped for its losses,
/// with a larger budget), or a sweep scenario count as done, under another setting. A text
/// without either key hashes as it is.
pub fn scene_hash(canonical: &str) -> u64 {
    let without = toml::from_str::<toml::Table>(canonical)
        .ok()
        .and_then(|mut t| {
            let solver = t.get_mut("solver")?.as_table_mut()?;
            let simd = solver.remove("simd");
            let budget = solver.remove("max_lost_fraction");
            (simd.is_some() || budget.is_some()).then_some(())?;
            toml::to_string(&t).ok()
        });
    Fnv64::of(without.as_deref().unwrap_or(canonical).as_bytes())
}

/// Applies `key.path=value` overrides to a TOML table.
pub fn apply_overrides(table: &mut toml::Table, sets: &[String]) -> Result<()> {
    for set in sets {
        let (key, value) = set
            .split_once('=')
            .ok_or_else(|| anyhow!("--set {set}: expected key=value, e.g. --set solver.cfl=0.2"))?;
        set_key(table, key.trim(), parse_value(value.trim()))
            .map_err(|e| anyhow!("--set {set}: {e}"))?;
    }
    Ok(())
}

/// Sets the dotted scene key `key` (e.g. `wavemaker.v_max`) of `table` to `value`, creating
/// the sections on its way, as `--set` does.
pub fn set_key(table: &mut toml::Table, key: &str, value: toml::Value) -> Result<()> {
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        bail!("`{key}` is not a scene key (expected e.g. solver.cfl)");
    }
    let mut t = &mut *table;
    for part in &parts[..parts.len() - 1] {
        t = t
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .ok_or_else(|| anyhow!("`{part}` is a value, not a section"))?;
    }
    t.insert(parts[parts.len() - 1].to_string(), value);
    Ok(())
}

/// Prefix of `dem.path` naming a DEM built into the binary.
pub const BUILTIN_PREFIX: &str = "builtin:";

/// Makes `dem.path` and `wavemaker.series` independent of the current folder, so the scene
/// text stored in outputs and checkpoints names the same files wherever it is resumed:
/// relative paths are joined to `base` (the scene file's folder). For the built-in scene
/// (`base` None) a relative DEM path names a built-in DEM and a series resolves from the
/// current folder.
fn anchor_paths(table: &mut toml::Table, base: Option<&Path>) {
    // Mesh solids' files resolve from the scene's folder (the current one for the built-in).
    if let Some(solids) = table
        .get_mut("particles")
        .and_then(|p| p.as_table_mut())
        .and_then(|p| p.get_mut("solids"))
        .and_then(|s| s.as_array_mut())
    {
        for s in solids.iter_mut().filter_map(|s| s.as_table_mut()) {
            if let Some(toml::Value::String(f)) = s.get_mut("file") {
                if !Path::new(f.as_str()).is_absolute() {
                    let joined = base.unwrap_or(Path::new(".")).join(f.as_str());
                    let abs = std::fs::canonicalize(&joined)
                        .or_else(|_| std::path::absolute(&joined))
                        .unwrap_or(joined);
                    *f = abs.display().to_string();
                }
            }
        }
    }
    for (section, key) in [
        ("dem", "path"),
        ("wavemaker", "series"),
        ("diagnostics", "reference"),
    ] {
        let Some(path) = table
            .get_mut(section)
            .and_then(|d| d.as_table_mut())
            .and_then(|d| d.get_mut(key))
        else {
            continue;
        };
        let Some(p) = path.as_str().map(str::to_string) else {
            continue;
        };
        if p.starts_with(BUILTIN_PREFIX) || Path::new(&p).is_absolute() {
            continue;
        }
        let anchored = match (base, section) {
            (None, "dem" | "diagnostics") => format!("{BUILTIN_PREFIX}{p}"),
            (base, _) => {
                let joined = base.unwrap_or(Path::new(".")).join(&p);
                let abs = std::fs::canonicalize(&joined)
                    .or_else(|_| std::path::absolute(&joined))
                    .unwrap_or(joined);
                abs.display().to_string()
            }
        };
        *path = toml::Value::String(anchored);
    }
}

/// Parses and validates a scene text; errors name `name`, the key's path and the fix.
/// Relative DEM and series paths are anchored at `base` (None: the built-in DEM).
pub fn parse(
    text: &str,
    name: &str,
    sets: &[String],
    base: Option<&Path>,
) -> Result<(Scene, String)> {
    let mut table: toml::Table = toml::from_str(text).map_err(|e| anyhow!("{name}: {e}"))?;
    apply_overrides(&mut table, sets)?;
    anchor_paths(&mut table, base);
    // The solver preset's keys, where the scene gives none (recorded in the canonical text).
    if let Some(solver) = table
        .entry("solver")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()))
        .as_table_mut()
    {
        runup_solver::Preset::fill(solver).map_err(|e| anyhow!("{name}: {e}"))?;
    }
    let canonical = toml::to_string(&table)?;
    let de = toml::Deserializer::parse(&canonical).map_err(|e| anyhow!("{name}: {e}"))?;
    let scene: Scene = serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        let msg = inner.message().to_string();
        if path == "." || path.is_empty() {
            anyhow!("{name}: {msg}")
        } else {
            anyhow!("{name}: key `{path}`: {msg}")
        }
    })?;
    let checks = [
        scene.run.validate(),
        scene.particles.validate(),
        scene.wavemaker.as_ref().map_or(Ok(()), |w| w.validate()),
        scene.solver.validate(),
        scene.dem.as_ref().map_or(Ok(()), |d| d.validate()),
        scene.checkpoint.validate(),
        scene.output.validate(),
        scene.diagnostics.validate(scene.dem.is_some()),
        scene
            .diagnostics
            .reference
            .as_ref()
            .map_or(Ok(()), |r| runup_writers::Reference::read(r).map(|_| ())),
    ];
    for c in checks {
        c.map_err(|e| anyhow!("{name}: {e}"))?;
    }
    if scene.particles.setup == runup_particles::Setup::Coast && scene.dem.is_none() {
        bail!("{name}: particles.setup = \"coast\" needs a [dem] section with the terrain's path");
    }
    let r0 = scene.particles.repulsion_radius();
    let support = 2.0 * scene.solver.smoothing_length(scene.particles.fluid_spacing);
    if r0 > support {
        bail!(
            "{name}: particles.repulsion_radius = {r0} exceeds the kernel support 2h = {support}; \
             lower it or raise solver.h_over_dp"
        );
    }
    Ok((scene, canonical))
}

/// The warning for a DEM whose file states no coordinate system, whose coordinates were
/// guessed to be longitude/latitude (`dem.crs = "auto"`) and which starts within a unit of
/// (0, 0): what a laboratory grid in metres from the origin looks like (a real lon/lat grid
/// there, off West Africa, is rare).
fn guessed_lonlat(grid: &runup_dem::MapGrid, cfg: &runup_dem::DemConfig) -> Option<String> {
    let (x0, x1, y0, y1) = grid.extent();
    let guessed = cfg.crs == runup_dem::CrsChoice::Auto
        && grid.crs.is_none()
        && grid.guess_crs() == runup_dem::Crs::Geographic
        && x0.abs() < 1.0
        && y0.abs() < 1.0;
    guessed.then(|| {
        format!(
            "dem.crs: {} states no coordinate system (no .prj, no GeoKeys) and its nodes \
             (x ∈ [{x0}, {x1}], y ∈ [{y0}, {y1}], spacing {}) were taken as longitude/latitude \
             degrees; if they are metres (a laboratory grid), set dem.crs = \"projected\", \
             else dem.crs = \"geographic\" to silence this",
            cfg.path.display(),
            grid.dx.min(grid.dy)
        )
    })
}

/// Loads a scene (file or built-in), applies overrides, reads the DEM and generates particles,
/// refusing a scene estimated to need more than the machine's memory.
pub fn prepare(source: &Source, sets: &[String]) -> Result<Prepared> {
    prepare_within(source, sets, None)
}

/// [`prepare`], refusing before generating a scene estimated ([`memory::estimate`]) to need
/// more than `max_memory` bytes (`None`: the machine's memory).
pub fn prepare_within(
    source: &Source,
    sets: &[String],
    max_memory: Option<u64>,
) -> Result<Prepared> {
    let (text, name, dir) = match source {
        Source::Builtin => (
            DEFAULT_SCENE.to_string(),
            "built-in default scene".to_string(),
            None,
        ),
        Source::File(p) => {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("cannot read scene file {}", p.display()))?;
            (
                text,
                p.display().to_string(),
                Some(p.parent().unwrap_or(Path::new(".")).to_path_buf()),
            )
        }
        Source::Text { text, name } => (text.clone(), name.clone(), Some(PathBuf::from("."))),
    };
    let (mut scene, canonical) = parse(&text, &name, sets, dir.as_deref())?;
    let mut crs_note = None;
    let mut dem = match &scene.dem {
        None => None,
        Some(cfg) => {
            let path = cfg.path.to_string_lossy();
            Some(match path.strip_prefix(BUILTIN_PREFIX) {
                Some(DEFAULT_DEM_NAME) => {
                    let raw = runup_dem::parse_esri_ascii(DEFAULT_DEM, DEFAULT_DEM_NAME)?;
                    runup_dem::prepare(runup_dem::MapGrid::from_dem(raw), cfg)?
                }
                Some(other) => bail!(
                    "{name}: dem.path = \"{path}\": no built-in DEM named {other:?}; the built-in \
                     one is \"{BUILTIN_PREFIX}{DEFAULT_DEM_NAME}\""
                ),
                None => {
                    let grid = runup_dem::read_grid(&cfg.path, cfg.format, cfg.nodata)?;
                    crs_note = guessed_lonlat(&grid, cfg);
                    runup_dem::prepare(grid, cfg)?
                }
            })
        }
    };
    // A 2D coast runs as the flume along its transect: from here on the scene is that 2D tank
    // (its bed the DEM's profile), and gauges, probes and inundation are in the flume's frame.
    if let Some(flume) = runup_particles::flume(&scene.particles, dem.as_ref())
        .map_err(|e| anyhow!("{name}: {e}"))?
    {
        refuse_off_transect(&scene).map_err(|e| anyhow!("{name}: {e}"))?;
        scene.particles = flume;
        dem = None;
    }
    // Gauges and probes must stand on the DEM: refuse them here, before anything is generated.
    let dp = scene.particles.fluid_spacing;
    let h = scene.solver.smoothing_length(dp);
    runup_diagnostics::Gauges::new(&scene.diagnostics.gauges, dem.as_ref(), h, dp)
        .map_err(|e| anyhow!("{name}: {e}"))?;
    runup_diagnostics::Probes::new(
        &scene.diagnostics.probes,
        scene.intervals().gauges,
        dem.as_ref(),
        h,
        dp,
        scene.solver.gravity,
        scene.particles.dimensions,
    )
    .map_err(|e| anyhow!("{name}: {e}"))?;
    let estimate = memory::estimate(&scene, dem.as_ref());
    let (limit, from) = match max_memory {
        Some(m) => (Some(m), "--max-memory"),
        None => (memory::machine_memory(), "this machine's memory"),
    };
    if let Some(limit) = limit {
        memory::refuse_over(&estimate, limit, from).map_err(|e| anyhow!("{name}: {e}"))?;
    }
    let generated = generate(&scene, dem.as_ref()).map_err(|e| match &crs_note {
        Some(n) => anyhow!("{name}: {e}\n(warning: {n})"),
        None => anyhow!("{name}: {e}"),
    })?;
    let derived = runup_solver::derive(&scene.solver, &generated);
    let (limits, mut warnings) =
        runup_solver::limits::check_limits(&scene.solver, &generated, scene.run.end_time)
            .map_err(|e| anyhow!("{name}: {e}"))?;
    warnings.extend(generated.report.warnings.iter().cloned());
    warnings.extend(crs_note);
    if scene.particles.setup == runup_particles::Setup::Coast
        && scene.solver.boundary.model == runup_solver::BoundaryModel::Repulsive
    {
        let pc = &scene.particles;
        let (bs, r0) = (pc.boundary_spacing(), pc.repulsion_radius());
        let mut missing = Vec::new();
        if bs > 0.5 * dp * (1.0 + 1e-9) {
            missing.push(format!(
                "particles.boundary_spacing = {bs} (at most fluid_spacing/2 = {}, or fluid \
                 slips between boundary particles)",
                0.5 * dp
            ));
        }
        if r0 < 1.25 * dp {
            missing.push(format!(
                "particles.repulsion_radius = {r0} (about 1.5 × fluid_spacing = {}, or a thin \
                 film rests in the wells between boundary particles and the front stalls)",
                1.5 * dp
            ));
        }
        if scene.solver.settle.is_none() {
            missing.push(
                "no [solver.settle] (the water falls onto the repulsive force at the start and \
                 rebounds, throwing particles up)"
                    .to_string(),
            );
        }
        if !missing.is_empty() {
            warnings.push(format!(
                "solver.boundary.model = \"repulsive\" on a DEM coast, with {}: Monaghan's \
                 repulsive-only walls hold a thin runup only with all three set \
                 (docs/stability.md, case 5); or use \"adami\" (the scene default) or \
                 \"dynamic_repulsive\"",
                missing.join("; ")
            ));
        }
    }
    check_intervals(&scene, limits.dt_max).map_err(|e| anyhow!("{name}: {e}"))?;
    if let Some(h) = scene.wavemaker.as_ref().and_then(|w| w.height) {
        // Measured (docs/accuracy.md, Laboratory validation): non-breaking solitary runup at H/dp = 1,
        // 1.5, 2, 3, 6 came out 42%, 27%, 29%, 17%, 12% short of Synolakis' law; the breaking
        // bore of configs/flume_beach.toml at H/dp = 3 within 1% of his breaking law.
        let per = h / dp;
        if per < 3.0 - 1e-9 {
            warnings.push(format!(
                "wavemaker.height = {h} m is {per:.1} fluid spacings: with fewer than 3 particles \
                 over its height a non-breaking solitary wave runs up 27–42% short of the runup \
                 law (measured, docs/accuracy.md, Laboratory validation); particles.fluid_spacing ≤ {:.4} m \
                 gives 3",
                h / 3.0
            ));
        }
    }
    check_paddle_wet(&generated, derived.h, scene.run.end_time)
        .map_err(|e| anyhow!("{name}: {e}"))?;
    Ok(Prepared {
        limits,
        warnings,
        hash: scene_hash(&canonical),
        text: canonical,
        name,
        dem,
        generated,
        derived,
        scene,
        memory: estimate,
    })
}

/// Generates the particles, with the initial density hydrostatic under the solver's EOS (whose
/// sound speed depends on the wave-maker's peak speed, so its motion is built first).
fn generate(scene: &Scene, dem: Option<&Dem>) -> Result<Generated, runup_particles::GenerateError> {
    let s = &scene.solver;
    let pc = &scene.particles;
    let h = s.smoothing_length(pc.fluid_spacing);
    let depth = runup_particles::water_depth(pc, dem);
    let wavemaker = match &scene.wavemaker {
        Some(w) => Some((w, runup_particles::motion(pc, w, dem, s.gravity)?)),
        None => None,
    };
    let v_piston = wavemaker.as_ref().map_or(0.0, |(_, m)| m.peak_speed());
    let c = runup_solver::sound_speed(s, depth, v_piston);
    let hydro = |d: f64| runup_solver::hydrostatic_density(s, pc.rho0, c, d);
    let wm = wavemaker.as_ref().map(|(w, m)| (*w, m));
    runup_particles::generate(pc, wm, dem, &hydro, 2.0 * h)
}

#[cfg(test)]
mod hash_tests {
    use super::{parse, scene_hash, DEFAULT_SCENE};
    use runup_state::Fnv64;

    /// `solver.simd` and `solver.max_lost_fraction`, by `--set` or in the text, leave the scene
    /// hash as without them; any other key changes it; a text without the keys hashes as its
    /// bytes.
    #[test]
    fn the_scene_hash_leaves_out_solver_simd_and_the_loss_budget_only() {
        let hash = |text: &str, sets: &[&str]| {
            let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
            scene_hash(&parse(text, "test", &sets, None).unwrap().1)
        };
        // The default scene states no loss budget: its text hashes as its bytes, and as the
        // same text stating one.
        let with_budget =
            DEFAULT_SCENE.replace("[solver]\n", "[solver]\nmax_lost_fraction = 0.05\n");
        assert_ne!(with_budget, DEFAULT_SCENE, "a budget was added");
        let plain = parse(DEFAULT_SCENE, "test", &[], None).unwrap().1;
        assert_eq!(scene_hash(&plain), Fnv64::of(plain.as_bytes()));
        let base = hash(DEFAULT_SCENE, &[]);
        assert_eq!(hash(&with_budget, &[]), base);
        assert_eq!(hash(DEFAULT_SCENE, &["solver.max_lost_fraction=0.5"]), base);
        for simd in ["auto", "avx2", "portable"] {
            assert_eq!(hash(DEFAULT_SCENE, &[&format!("solver.simd={simd}")]), base);
        }
        // (`avx512` is refused by validation where the CPU lacks it.)
        match parse(DEFAULT_SCENE, "test", &["solver.simd=avx512".into()], None) {
            Ok((_, text)) => assert_eq!(scene_hash(&text), base),
            Err(e) => assert!(e.to_string().contains("solver.simd"), "{e}"),
        }
        let in_text = DEFAULT_SCENE.replace("[solver]\n", "[solver]\nsimd = \"portable\"\n");
        assert_ne!(
            in_text, DEFAULT_SCENE,
            "the default scene has a [solver] section"
        );
        assert_eq!(hash(&in_text, &[]), base);
        assert_ne!(hash(DEFAULT_SCENE, &["solver.cfl=0.2"]), base);
    }
}

#[cfg(test)]
mod crs_note_tests {
    use super::guessed_lonlat;

    /// A lab-scale grid in metres from 0 with no CRS of its own is taken as lon/lat, with a
    /// warning naming `dem.crs` and the fix; a stated `crs`, coordinates that cannot be
    /// degrees, or a grid away from the origin (42° N) give none.
    #[test]
    fn a_guessed_lonlat_dem_is_warned() {
        let text = "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 0.05\n1 2 3\n4 5 6\n";
        let grid =
            runup_dem::MapGrid::from_dem(runup_dem::parse_esri_ascii(text, "lab.asc").unwrap());
        let cfg = |extra: &str| -> runup_dem::DemConfig {
            toml::from_str(&format!("path = \"lab.asc\"\n{extra}")).unwrap()
        };
        let note = guessed_lonlat(&grid, &cfg("")).expect("a warning");
        assert!(
            note.contains("lab.asc") && note.contains("dem.crs = \"projected\""),
            "{note}"
        );
        assert_eq!(guessed_lonlat(&grid, &cfg("crs = \"projected\"")), None);
        assert_eq!(guessed_lonlat(&grid, &cfg("crs = \"geographic\"")), None);
        for (from, to) in [
            ("xllcorner 0", "xllcorner 500000"),
            ("yllcorner 0", "yllcorner 42"),
        ] {
            let other = text.replace(from, to);
            let dem = runup_dem::parse_esri_ascii(&other, "other.asc").unwrap();
            let grid = runup_dem::MapGrid::from_dem(dem);
            assert_eq!(guessed_lonlat(&grid, &cfg("")), None, "{to}");
        }
    }
}
