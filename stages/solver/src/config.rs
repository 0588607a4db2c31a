//! The `[solver]` scene section.

use crate::effects::damping::DampingZone;
use crate::effects::{
    BoundaryModel, DensityDiffusionConfig, DiffusionModel, EffectName, Integrator, KernelChoice,
    PairPrecision, ShiftingConfig, ShiftingForm, TensileControlConfig, ViscosityModel, XsphConfig,
};
use serde::{Deserialize, Serialize};

/// Scene section `[solver]`: the paper's WCSPH model and its time-step control.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SolverConfig {
    /// The model a scene gets for the keys it does not give: `"default"` (density diffusion
    /// and a viscosity, right for laboratory and coastal scenes: see [`Preset`]) or
    /// `"debroux2001"` (the paper's model, nothing added). Applied by the scene loader
    /// ([`Preset::fill`]) before the section is read.
    pub preset: Preset,
    /// Smoothing length over fluid spacing, h/dp. Default 1.3 (kernel support 2h = 2.6 dp,
    /// about 57 fluid neighbours in 3D).
    pub h_over_dp: f64,
    /// Tait exponent γ. Default 7 (paper, after Monaghan 1994).
    pub gamma: f64,
    /// Characteristic (maximum) fluid velocity V [m/s] of eq. (6). Default: the larger of the
    /// wave-maker's v_max and sqrt(2·g·H) for the water depth H.
    pub characteristic_velocity: Option<f64>,
    /// c_s = sound_speed_factor · V. Default 10 (eq. 6: c_s² = 100 V²).
    pub sound_speed_factor: f64,
    /// Gravity [m/s²], acting along −z. Default 9.81.
    pub gravity: f64,
    /// Acoustic CFL number: dt ≤ cfl · h / (c_s + |v|max). Default 0.3.
    pub cfl: f64,
    /// Force condition: dt ≤ force_factor · sqrt(h / |a|max). Default 0.25.
    pub force_factor: f64,
    /// Viscous condition: dt ≤ viscous_factor · h² / ν. Default 0.125.
    pub viscous_factor: f64,
    /// Largest allowed step \[s\]. Default: none.
    pub max_dt: Option<f64>,
    /// Smoothing kernel: `cubic_spline` (the paper) or `wendland_c2`.
    pub kernel: KernelChoice,
    /// Time integrator: `leapfrog` (default), `symplectic` or `predictor_corrector`.
    pub integrator: Integrator,
    /// The viscosity term (Cleary's of eq. (4) by default).
    pub viscosity: ViscosityConfig,
    /// The boundary model and Monaghan's repulsive force.
    pub boundary: BoundaryConfig,
    /// Density diffusion (none by default).
    pub density_diffusion: DensityDiffusionConfig,
    /// XSPH velocity correction (off unless the section is given).
    pub xsph: Option<XsphConfig>,
    /// Particle shifting (off unless the section is given).
    pub shifting: Option<ShiftingConfig>,
    /// The tensile instability control of δ+-SPH (off unless the section is given).
    pub tensile_control: Option<TensileControlConfig>,
    /// Damping zones (`[[solver.damping]]`), applied after each step. Default: none.
    pub damping: Vec<DampingZone>,
    /// A damped settling run before t = 0 (off unless the section is given).
    pub settle: Option<SettleConfig>,
    /// Keep each fluid particle's neighbours (slot and kernel gradient factor, 12 bytes a
    /// pair) from the continuity pass for the momentum pass. Default true: faster; false finds
    /// the neighbours again in the momentum pass, for about 900 bytes less per fluid
    /// particle (see docs/performance.md).
    pub neighbour_lists: bool,
    /// The arithmetic of the pair passes: `f64` (the default with preset `debroux2001`, or
    /// where the scene names XSPH, shifting, the tensile control or the repulsive-only walls)
    /// or `f32` (the default preset's otherwise: sixteen pairs at a time,
    /// positions and the particle state still f64; no neighbour lists are kept). `f32` does
    /// not take XSPH, shifting or the tensile control.
    pub pair_precision: PairPrecision,
    /// Which compiled copy of the pair passes runs ([`Simd`]): `"auto"` (default, the widest
    /// the CPU runs), `"avx512"`, `"avx2"` or `"portable"`. Every copy gives the same bits,
    /// so the key changes no result, and the scene hash leaves it out. Not serialized when
    /// `"auto"`, so a scene written out reads as it did before the key existed.
    #[serde(skip_serializing_if = "Simd::is_auto")]
    pub simd: Simd,
    /// [min, max] of ρ/ρ0 a fluid particle may take: one outside it is removed and counted
    /// as lost, as DualSPHysics excludes particles outside [RhopOutMin, RhopOutMax]
    /// (700–1300 kg/m³ for water). Default [0.7, 1.3]: c_s = 10 V keeps the density within
    /// ~1% and an impact within ~15%, so a particle beyond 30% is one squeezed between
    /// boundary particles, whose pressure would otherwise blow it out at thousands of m/s.
    pub density_range: [f64; 2],
    /// The fluid particles a run may lose, for any reason, as a fraction of the fluid
    /// particles at its start (across resumes: fluid now + lost). Past it the run writes a
    /// checkpoint and stops with an error naming the first particles lost, where and why.
    /// Default [`SolverConfig::MAX_LOST_FRACTION`] (1%); 0 stops at the first loss, 1 never
    /// stops. The pipeline reads it, not the solver; it changes no result, so the scene hash
    /// leaves it out (a stopped run may resume with a larger budget) and it is not
    /// serialized at its default.
    #[serde(skip_serializing_if = "SolverConfig::is_default_budget")]
    pub max_lost_fraction: f64,
}

/// Scene key `solver.preset`: which keys a scene gets when it does not give them.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Preset {
    /// Where the scene is silent: Fourtakas density diffusion with δ = 0.1
    /// (`solver.density_diffusion.model = "fourtakas"`), a viscosity of
    /// `solver.viscosity.alpha = 0.02` unless `mu` or `alpha` is given, and, unless the scene
    /// names `solver.boundary.model` (or tunes the repulsion, or turns density diffusion
    /// off), the extrapolated free-slip walls of Adami et al. (2012)
    /// (`model = "adami"`, `solver.viscosity.boundary_factor = 0` unless given), and the f32
    /// pair passes (`solver.pair_precision = "f32"`) unless the scene names XSPH, shifting,
    /// the tensile control or `boundary.model = "repulsive"` ([`Preset::f64_fallback`]). Measured
    /// (docs/scene-reference.md, Scene defaults): without the first two, still water against a slope rings to
    /// 40× the kinetic energy and a breaking bore develops −198 kPa pressures and stalls;
    /// with the paper's walls a solitary wave's runup on 1:3 reaches a tenth of the law.
    #[default]
    Default,
    /// Debroux, Prakash & Cleary (2001) as written: no density diffusion, μ = 10⁻³ Pa·s unless
    /// the scene gives `mu` or `alpha`.
    Debroux2001,
}

/// Scene key `solver.simd`: which compiled copy of the pair passes a solver runs. The
/// copies do the same IEEE operations in the same order (no fused multiply–add, no
/// approximate reciprocal), so every setting gives bitwise the same results; only the
/// instructions, and so the speed, differ. Read when the solver is built: two solvers in
/// one process may run different copies.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Simd {
    /// The widest copy the CPU runs: the f32 lanes' AVX-512 copy on x86-64-v4, else the
    /// x86-64-v3 (AVX2, FMA) copies, else the portable ones. The f64 passes have no AVX-512
    /// copy: they run their x86-64-v3 one on x86-64-v4.
    #[default]
    Auto,
    /// The f32 lanes' AVX-512 copy, as `auto` gives on x86-64-v4; refused (by
    /// [`SolverConfig::validate`] and at construction) on a CPU without AVX-512 F, VL, BW
    /// and DQ, so that a run asking for it never silently runs another copy.
    Avx512,
    /// At most the x86-64-v3 (AVX2, FMA) copies: no AVX-512, e.g. under valgrind, which has
    /// none. A CPU without AVX2 runs the portable copies.
    Avx2,
    /// The portable (baseline x86-64) copies everywhere.
    Portable,
}

impl Simd {
    /// Whether this is `"auto"`, the default.
    pub fn is_auto(&self) -> bool {
        *self == Simd::Auto
    }
}

impl EffectName for Simd {
    fn name(&self) -> &'static str {
        match self {
            Simd::Auto => "auto",
            Simd::Avx512 => "avx512",
            Simd::Avx2 => "avx2",
            Simd::Portable => "portable",
        }
    }
}

impl Preset {
    /// The `alpha` the default preset gives a scene that names no viscosity.
    pub const DEFAULT_ALPHA: f64 = 0.02;

    /// What in a scene's `[solver]` table keeps the default preset on the f64 pair passes:
    /// an effect they lack (XSPH, shifting, the tensile control), or the repulsive-only walls
    /// (under a violent paddle the f32 passes blow up against them: docs/limitations.md);
    /// `None` when there is none.
    pub fn f64_fallback(solver: &toml::Table) -> Option<&'static str> {
        let repulsive = solver
            .get("boundary")
            .and_then(|b| b.get("model"))
            .and_then(|m| m.as_str())
            == Some("repulsive");
        [
            ("xsph", "[solver.xsph]"),
            ("shifting", "[solver.shifting]"),
            ("tensile_control", "[solver.tensile_control]"),
        ]
        .into_iter()
        .find(|(key, _)| solver.contains_key(*key))
        .map(|(_, section)| section)
        .or(repulsive.then_some("solver.boundary.model = \"repulsive\""))
    }

    /// Fills the preset's keys into a scene's `[solver]` table where it gives none; returns
    /// the keys filled (dotted paths), for the record. Refuses an unknown preset by name.
    pub fn fill(solver: &mut toml::Table) -> Result<Vec<&'static str>, String> {
        let preset = match solver.get("preset") {
            None => Preset::Default,
            Some(v) => match v.as_str() {
                Some("default") => Preset::Default,
                Some("debroux2001") => Preset::Debroux2001,
                _ => {
                    return Err(format!(
                        "solver.preset = {v}: unknown preset; use \"default\" (density diffusion \
                         and a viscosity for lab and coastal scenes) or \"debroux2001\" (the \
                         paper's model)"
                    ))
                }
            },
        };
        let mut filled = Vec::new();
        if preset == Preset::Debroux2001 {
            return Ok(filled);
        }
        solver.insert("preset".into(), toml::Value::String("default".into()));
        let table = || toml::Value::Table(toml::Table::new());
        // (A section that is not a table is left for the section's reader to refuse.)
        if let Some(dd) = solver
            .entry("density_diffusion")
            .or_insert_with(table)
            .as_table_mut()
        {
            if !dd.contains_key("model") {
                dd.insert("model".into(), toml::Value::String("fourtakas".into()));
                filled.push("solver.density_diffusion.model = \"fourtakas\"");
            }
        }
        // The extrapolated walls need density diffusion: without it, still water in a 3D tank
        // rings to 1.2e-3 M g H (docs/limitations.md, Laboratory scenes); such a scene keeps the paper's walls.
        let diffusion = solver
            .get("density_diffusion")
            .and_then(|d| d.get("model"))
            .and_then(|m| m.as_str())
            != Some("none");
        let walls = match solver
            .entry("boundary")
            .or_insert_with(table)
            .as_table_mut()
        {
            // A scene that tunes the repulsion keeps the walls that have it.
            Some(b)
                if diffusion
                    && !["model", "strength", "p1", "p2"]
                        .iter()
                        .any(|k| b.contains_key(*k)) =>
            {
                b.insert("model".into(), toml::Value::String("adami".into()));
                filled.push("solver.boundary.model = \"adami\"");
                true
            }
            _ => false,
        };
        if let Some(v) = solver
            .entry("viscosity")
            .or_insert_with(table)
            .as_table_mut()
        {
            if !v.contains_key("alpha") && !v.contains_key("mu") {
                v.insert("alpha".into(), toml::Value::Float(Self::DEFAULT_ALPHA));
                filled.push("solver.viscosity.alpha = 0.02");
            }
            if walls && !v.contains_key("boundary_factor") {
                v.insert("boundary_factor".into(), toml::Value::Float(0.0));
                filled.push("solver.viscosity.boundary_factor = 0");
            }
        }
        // The f32 pair passes, as accurate as the f64 ones in every study (docs/accuracy.md,
        // Pair precision) and faster in less memory, unless the scene names an effect they
        // lack or the repulsive-only walls: then the f64 passes, which `check` says
        // ([`Preset::f64_fallback`]).
        if !solver.contains_key("pair_precision") && Self::f64_fallback(solver).is_none() {
            solver.insert("pair_precision".into(), toml::Value::String("f32".into()));
            filled.push("solver.pair_precision = \"f32\"");
        }
        Ok(filled)
    }
}

impl Default for SolverConfig {
    fn default() -> Self {
        Self {
            preset: Preset::Debroux2001,
            h_over_dp: 1.3,
            gamma: 7.0,
            characteristic_velocity: None,
            sound_speed_factor: 10.0,
            gravity: 9.81,
            cfl: 0.3,
            force_factor: 0.25,
            viscous_factor: 0.125,
            max_dt: None,
            kernel: KernelChoice::default(),
            integrator: Integrator::default(),
            viscosity: ViscosityConfig::default(),
            boundary: BoundaryConfig::default(),
            density_diffusion: DensityDiffusionConfig::default(),
            xsph: None,
            shifting: None,
            tensile_control: None,
            damping: Vec::new(),
            settle: None,
            neighbour_lists: true,
            pair_precision: PairPrecision::F64,
            simd: Simd::Auto,
            density_range: [0.7, 1.3],
            max_lost_fraction: Self::MAX_LOST_FRACTION,
        }
    }
}

/// `[solver.viscosity]`: ξ/(ρa ρb) · 4 μa μb/(μa + μb) · (v_ab·r_ab)/(r_ab² + η²) in eq. (4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ViscosityConfig {
    /// `cleary` (the paper, default), `artificial` (Monaghan's α) or `laminar`.
    pub model: ViscosityModel,
    /// Dynamic viscosity μ [Pa·s], the same for every fluid particle. Default 1.0e-3 (water).
    /// Coarse runs need an effective viscosity many orders larger: give `alpha` instead.
    pub mu: f64,
    /// If set, μ = ρ0·α·h·c_s/10: the effective viscosity of Monaghan's artificial viscosity
    /// with parameter α in 3D (ν = α h c_s / (2(d+2)), Monaghan 2005, Rep. Prog. Phys. 68).
    /// Overrides `mu`. Typical 0.01–0.1.
    pub alpha: Option<f64>,
    /// Cleary's factor ξ. Default 4.96333 in 3D, the value Cleary (1996, SPH Technical Note
    /// 8) fitted to Couette flow for the cubic spline and quoted by Cleary & Monaghan (1999,
    /// J. Comput. Phys. 148) for the analogous conduction term; 4 in 2D (the projected form's
    /// effective viscosity is ξμ/(ρ(d+2)), so ξ ≈ d + 2 gives ν = μ/ρ).
    pub xi: Option<f64>,
    /// η² as a fraction of h² (the singularity guard). Default 0.01 (η = 0.1 h, Monaghan 1992).
    pub eta2: f64,
    /// The factor on the viscous term between fluid and boundary particles (DualSPHysics'
    /// `ViscoBoundFactor`): 1 as between fluid particles, 0 a free-slip wall. Default 1;
    /// the default preset gives 0 with the walls it chooses (see [`Preset`]).
    pub boundary_factor: f64,
}

impl Default for ViscosityConfig {
    fn default() -> Self {
        Self {
            model: ViscosityModel::default(),
            mu: 1.0e-3,
            alpha: None,
            xi: None,
            eta2: 0.01,
            boundary_factor: 1.0,
        }
    }
}

/// `[solver.settle]`: before t = 0 the generated scene is stepped for `time` seconds with the
/// wave-maker held at its starting pose and every fluid velocity divided by 1 + dt·`rate`
/// after each step; then the clock, the step count and the energy ledger start from zero on
/// the settled particles. This removes the start-up transient of a lattice that is not in
/// equilibrium with its walls (the fall onto Monaghan's repulsive force, which otherwise
/// throws particles up; the acoustic ringing of the first steps). A restart never settles
/// again: the checkpoint holds the settled state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SettleConfig {
    /// Simulated time of the settling run \[s\]: a few fall times sqrt(dp/g) and sound
    /// crossings of the depth.
    pub time: f64,
    /// Damping rate κ [1/s]. Default 10/time (free motion decays by e⁻¹⁰ over the run).
    pub rate: Option<f64>,
}

impl SettleConfig {
    /// The damping rate in force [1/s].
    pub fn rate(&self) -> f64 {
        self.rate.unwrap_or(10.0 / self.time)
    }
}

/// `[solver.boundary]`: the repulsive force D[(r0/r)^p1 − (r0/r)^p2]·r/r² for r < r0
/// (Monaghan 1994, J. Comput. Phys. 110, §3), with r0 from `[particles]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BoundaryConfig {
    /// `dynamic_repulsive` (default), `dynamic`, `repulsive` or `adami`.
    pub model: BoundaryModel,
    /// Strength D [m²/s²]. Default V² (Monaghan: of the order of the largest velocity squared).
    pub strength: Option<f64>,
    /// Exponent p1. Default 12.
    pub p1: i32,
    /// Exponent p2. Default 4.
    pub p2: i32,
}

impl Default for BoundaryConfig {
    fn default() -> Self {
        Self {
            model: BoundaryModel::default(),
            strength: None,
            p1: 12,
            p2: 4,
        }
    }
}

fn in_range(key: &str, v: f64, lo: f64, hi: f64, why: &str) -> Result<(), String> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(format!(
            "{key} = {v}: allowed range is [{lo}, {hi}] ({why})"
        ))
    }
}

impl ViscosityConfig {
    /// Cleary's ξ in force for `dimensions`.
    pub fn xi(&self, dimensions: u8) -> f64 {
        self.xi
            .unwrap_or(if dimensions == 2 { 4.0 } else { 4.96333 })
    }
}

impl SolverConfig {
    /// The default of `solver.max_lost_fraction`: a run may lose 1% of its fluid.
    pub const MAX_LOST_FRACTION: f64 = 0.01;

    /// Whether `f` is the default `solver.max_lost_fraction` (it is then not serialized).
    fn is_default_budget(f: &f64) -> bool {
        *f == Self::MAX_LOST_FRACTION
    }

    /// Whether `lost` of `start` fluid particles exceed `solver.max_lost_fraction`.
    pub fn losses_exceed_budget(&self, lost: u64, start: u64) -> bool {
        lost as f64 > self.max_lost_fraction * start as f64
    }

    /// The smoothing length h = `h_over_dp` · dp for fluid spacing `dp` \[m\]: the one place
    /// it is derived.
    pub fn smoothing_length(&self, dp: f64) -> f64 {
        self.h_over_dp * dp
    }

    /// Checks ranges; the message names the key, the allowed range and why.
    pub fn validate(&self) -> Result<(), String> {
        in_range(
            "solver.h_over_dp",
            self.h_over_dp,
            1.0,
            3.0,
            "h below dp leaves too few neighbours; the default 1.3 gives ~57 in 3D",
        )?;
        in_range("solver.gamma", self.gamma, 1.0, 10.0, "Tait exponent")?;
        if let Some(v) = self.characteristic_velocity {
            in_range("solver.characteristic_velocity", v, 1e-6, 1e5, "m/s")?;
        }
        in_range(
            "solver.sound_speed_factor",
            self.sound_speed_factor,
            1.0,
            100.0,
            "below ~10 the density varies more than 1% (Mach > 0.1)",
        )?;
        in_range("solver.gravity", self.gravity, 0.0, 1000.0, "m/s²")?;
        in_range("solver.cfl", self.cfl, 1e-3, 1.0, "acoustic Courant number")?;
        in_range(
            "solver.force_factor",
            self.force_factor,
            1e-3,
            1.0,
            "force condition",
        )?;
        in_range(
            "solver.viscous_factor",
            self.viscous_factor,
            1e-3,
            1.0,
            "viscous condition",
        )?;
        if let Some(d) = self.max_dt {
            in_range("solver.max_dt", d, 1e-12, 1e3, "s")?;
        }
        in_range("solver.viscosity.mu", self.viscosity.mu, 0.0, 1e12, "Pa·s")?;
        if let Some(a) = self.viscosity.alpha {
            in_range(
                "solver.viscosity.alpha",
                a,
                0.0,
                1.0,
                "artificial-viscosity equivalent",
            )?;
        }
        if let Some(xi) = self.viscosity.xi {
            in_range("solver.viscosity.xi", xi, 0.0, 100.0, "Cleary's factor")?;
        }
        in_range(
            "solver.viscosity.eta2",
            self.viscosity.eta2,
            1e-6,
            1.0,
            "fraction of h²",
        )?;
        in_range(
            "solver.viscosity.boundary_factor",
            self.viscosity.boundary_factor,
            0.0,
            1.0,
            "0: free-slip walls, 1: walls as viscous as the fluid",
        )?;
        if let Some(d) = self.boundary.strength {
            in_range("solver.boundary.strength", d, 0.0, 1e12, "m²/s²")?;
        }
        if !(self.boundary.p1 > self.boundary.p2 && self.boundary.p2 >= 1 && self.boundary.p1 <= 24)
        {
            return Err(format!(
                "solver.boundary.p1 = {}, p2 = {}: need 1 ≤ p2 < p1 ≤ 24 (Monaghan: 12 and 4)",
                self.boundary.p1, self.boundary.p2
            ));
        }
        if self.viscosity.model == ViscosityModel::Artificial && self.viscosity.alpha.is_none() {
            return Err(
                "solver.viscosity.model = \"artificial\" needs solver.viscosity.alpha (Monaghan's α, \
                 typically 0.01–0.1)"
                    .into(),
            );
        }
        if self.pair_precision == PairPrecision::F32 {
            for (key, on) in [
                ("[solver.xsph]", self.xsph.is_some()),
                ("[solver.shifting]", self.shifting.is_some()),
                ("[solver.tensile_control]", self.tensile_control.is_some()),
            ] {
                if on {
                    return Err(format!(
                        "solver.pair_precision = \"f32\" does not take {key} (its sums run in \
                         the f64 passes only): set pair_precision = \"f64\" or drop {key}"
                    ));
                }
            }
        }
        let dd = &self.density_diffusion;
        if let Some(d) = dd.delta {
            if dd.model == DiffusionModel::None {
                return Err(format!(
                    "solver.density_diffusion.delta = {d} is set but model = \"none\": name the \
                     model (\"molteni\" or \"fourtakas\") or drop delta"
                ));
            }
            in_range(
                "solver.density_diffusion.delta",
                d,
                0.0,
                1.0,
                "δ, usually 0.1",
            )?;
        }
        if let Some(x) = &self.xsph {
            in_range(
                "solver.xsph.epsilon",
                x.epsilon,
                1e-6,
                1.0,
                "XSPH ε, usually 0.5",
            )?;
        }
        if let Some(s) = &self.shifting {
            if let Some(a) = s.coefficient {
                in_range(
                    "solver.shifting.coefficient",
                    a,
                    0.0,
                    10.0,
                    "A: Skillen's 2, δ+-SPH's 4",
                )?;
            }
            if let Some(t) = s.surface_threshold {
                in_range(
                    "solver.shifting.surface_threshold",
                    t,
                    0.0,
                    3.0,
                    "∇·r: 3 in the bulk (3D)",
                )?;
            }
            if s.form == ShiftingForm::Skillen {
                for (key, v) in [
                    ("region_threshold", s.region_threshold),
                    ("max_step", s.max_step),
                    ("anti_clumping", s.anti_clumping),
                ] {
                    if let Some(v) = v {
                        return Err(format!(
                            "solver.shifting.{key} = {v} applies to form = \"sun\" only, but \
                             form is \"skillen\" (the default): set form = \"sun\" or drop \
                             {key}"
                        ));
                    }
                }
            }
            if let Some(t) = s.region_threshold {
                in_range(
                    "solver.shifting.region_threshold",
                    t,
                    0.0,
                    3.0,
                    "∇·r: 3 in the bulk (3D), 2 (2D)",
                )?;
                if let Some(f) = s.surface_threshold {
                    if t < f {
                        return Err(format!(
                            "solver.shifting.region_threshold = {t} is below surface_threshold \
                             = {f}: the surface region (tangential shift) lies between the two, \
                             so region_threshold must be at least surface_threshold"
                        ));
                    }
                }
            }
            if let Some(m) = s.max_step {
                in_range(
                    "solver.shifting.max_step",
                    m,
                    1e-6,
                    1.0,
                    "largest shift a step over h, δ+-SPH's 0.2",
                )?;
            }
            if let Some(r) = s.anti_clumping {
                in_range(
                    "solver.shifting.anti_clumping",
                    r,
                    0.0,
                    1.0,
                    "δ+-SPH's R = 0.2; 0 turns the term off",
                )?;
            }
        }
        if let Some(t) = self
            .tensile_control
            .as_ref()
            .and_then(|t| t.surface_threshold)
        {
            in_range(
                "solver.tensile_control.surface_threshold",
                t,
                0.0,
                3.0,
                "∇·r: 3 in the bulk (3D), 2 (2D)",
            )?;
        }
        if let Some(st) = &self.settle {
            if !(st.time.is_finite() && st.time > 0.0) {
                return Err(format!(
                    "solver.settle.time = {}: must be a positive number of seconds (the \
                     settling run before t = 0), or drop [solver.settle]",
                    st.time
                ));
            }
            if let Some(r) = st.rate {
                if !(r.is_finite() && r > 0.0) {
                    return Err(format!(
                        "solver.settle.rate = {r}: must be a positive damping rate [1/s] \
                         (default 10/time = {})",
                        10.0 / st.time
                    ));
                }
            }
        }
        crate::cpu::Isa::resolve(self.simd)?;
        let [lo, hi] = self.density_range;
        if !((0.0..1.0).contains(&lo) && hi > 1.0) {
            return Err(format!(
                "solver.density_range = [{lo}, {hi}]: need 0 ≤ min < 1 < max (ρ/ρ0 bounds \
                 outside which a fluid particle is removed; default [0.7, 1.3], [0.0, inf] \
                 keeps every particle of finite density)"
            ));
        }
        let f = self.max_lost_fraction;
        if !(0.0..=1.0).contains(&f) {
            return Err(format!(
                "solver.max_lost_fraction = {f}: allowed range is [0, 1] (the fraction of the \
                 fluid particles a run may lose; default {})",
                Self::MAX_LOST_FRACTION
            ));
        }
        let m = self.boundary.model;
        if matches!(m, BoundaryModel::Dynamic | BoundaryModel::Adami)
            && self.boundary.strength.is_some()
        {
            return Err(format!(
                "solver.boundary.strength is set but model = \"{}\" has no repulsive force: \
                 use model = \"dynamic_repulsive\" or \"repulsive\", or drop strength",
                m.name()
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::Preset;

    /// What the default preset fills into a scene's `[solver]` text, as dotted keys.
    fn filled(solver: &str) -> (Vec<&'static str>, toml::Table) {
        let mut t: toml::Table = toml::from_str(solver).unwrap();
        let keys = Preset::fill(&mut t).unwrap();
        (keys, t)
    }

    /// A silent scene gets diffusion, viscosity and the extrapolated free-slip walls; a scene
    /// that names its walls, tunes the repulsion or turns diffusion off keeps the paper's;
    /// `debroux2001` fills nothing.
    #[test]
    fn the_default_preset_fills_the_walls_only_where_the_scene_is_silent() {
        let (keys, t) = filled("");
        assert_eq!(keys.len(), 5, "{keys:?}");
        assert_eq!(t["pair_precision"].as_str(), Some("f32"));
        assert_eq!(t["boundary"]["model"].as_str(), Some("adami"));
        assert_eq!(t["viscosity"]["boundary_factor"].as_float(), Some(0.0));
        for named in [
            "[boundary]\nmodel = \"dynamic\"",
            "[boundary]\nstrength = 100.0",
            "[density_diffusion]\nmodel = \"none\"",
        ] {
            let (keys, t) = filled(named);
            assert!(
                !keys.iter().any(|k| k.contains("boundary")),
                "{named}: {keys:?}"
            );
            assert!(t["viscosity"].get("boundary_factor").is_none(), "{named}");
        }
        let (keys, t) = filled("[viscosity]\nboundary_factor = 0.5");
        assert!(keys.contains(&"solver.boundary.model = \"adami\""));
        assert_eq!(t["viscosity"]["boundary_factor"].as_float(), Some(0.5));
        assert!(filled("preset = \"debroux2001\"").0.is_empty());
    }

    /// The f32 pair passes by default; the f64 ones where the scene names an effect the
    /// f32 passes lack, or asks for them.
    #[test]
    fn the_default_preset_takes_the_f32_pairs_unless_an_effect_needs_f64() {
        for (text, want) in [
            ("", Some("f32")),
            ("[xsph]\nepsilon = 0.5", None),
            ("[shifting]", None),
            ("[tensile_control]", None),
            ("[boundary]\nmodel = \"repulsive\"", None),
            ("[boundary]\nmodel = \"dynamic\"", Some("f32")),
            ("pair_precision = \"f64\"", Some("f64")),
        ] {
            let (_, t) = filled(text);
            assert_eq!(
                t.get("pair_precision").and_then(|v| v.as_str()),
                want,
                "{text}"
            );
        }
        let (_, t) = filled("[shifting]");
        assert_eq!(Preset::f64_fallback(&t), Some("[solver.shifting]"));
    }
}
