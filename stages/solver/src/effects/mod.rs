//! The effects a scene may name beyond the paper's model, each with its parameters and a
//! default. What a scene does not name is not computed: the pair loops are generic over the
//! enabled terms and monomorphised per combination (see `forces.rs`), so a disabled term
//! leaves no branch in the loop.

pub(crate) mod adami;
pub mod damping;
pub(crate) mod diffusion;
pub(crate) mod kernel;
pub(crate) mod shifting;
pub(crate) mod tensile;
pub(crate) mod viscosity;

use serde::{Deserialize, Serialize};

/// `solver.kernel`: the smoothing kernel (support 2h for both).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KernelChoice {
    /// Cubic B-spline (Monaghan 1992): the paper's kernel.
    #[default]
    CubicSpline,
    /// Wendland C2 (Wendland 1995): no pairing instability, smoother pressure fields; the
    /// DualSPHysics default.
    WendlandC2,
}

/// `solver.pair_precision`: the arithmetic of the pair passes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PairPrecision {
    /// f64 throughout (default).
    #[default]
    F64,
    /// f32 pair arithmetic, sixteen pairs at a time (`lanes::L`), with f64 positions and state: faster, at
    /// about seven significant digits per pair term (see docs/performance.md, "The f32 pair passes").
    F32,
}

impl PairPrecision {
    /// The name in scene files.
    pub fn name(self) -> &'static str {
        match self {
            Self::F64 => "f64",
            Self::F32 => "f32",
        }
    }
}

/// `solver.viscosity.model`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ViscosityModel {
    /// Cleary's term of eq. (4): ξ/(ρaρb)·4μaμb/(μa+μb)·(v_ab·r_ab)/(r_ab²+η²), with μ from
    /// `mu` or `alpha`.
    #[default]
    Cleary,
    /// Monaghan's artificial viscosity Π_ab = −α c_s h (v_ab·r_ab)/((r_ab²+η²) ρ̄_ab) for
    /// approaching pairs, with α = `alpha` (DualSPHysics' "Artificial", typical 0.01–0.1).
    Artificial,
    /// Laminar viscosity (Lo & Shao 2002): 4ν (r_ab·∇W)/((ρa+ρb)(r_ab²+η²)) v_ab with
    /// ν = μ/ρ0 from `mu` (or `alpha` as for Cleary).
    Laminar,
}

/// `[solver.density_diffusion]`: a diffusive term in the continuity equation that removes
/// the pressure noise of weakly compressible SPH. Fluid–fluid pairs only.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DensityDiffusionConfig {
    /// `none` (the paper), `molteni` (Molteni & Colagrossi 2009, δ-SPH) or `fourtakas`
    /// (Fourtakas et al. 2019: the same term on the dynamic density, ρ minus its
    /// hydrostatic part, so it does not drive a still column away from hydrostatics).
    pub model: DiffusionModel,
    /// δ. Default 0.1 (the usual value).
    pub delta: Option<f64>,
}

/// The density diffusion term.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DiffusionModel {
    /// No diffusion (the paper).
    #[default]
    None,
    /// Molteni & Colagrossi (2009): 2δhc_s Σ (m_b/ρ_b)(ρ_b−ρ_a) r_ab·∇W/(r²+η²).
    Molteni,
    /// Fourtakas, Domínguez, Vacondio & Rogers (2019): as Molteni on ρ − ρ_hydrostatic.
    Fourtakas,
}

/// `solver.boundary.model`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BoundaryModel {
    /// Dynamic boundary particles (Crespo et al. 2007) plus Monaghan's repulsion closer than
    /// r0: the library's default and the paper preset's; no fluid crosses a wall, but the
    /// water keeps about h off it.
    #[default]
    DynamicRepulsive,
    /// Dynamic boundary particles only (DualSPHysics' DBC).
    Dynamic,
    /// Monaghan's (1994) repulsive boundary particles only: boundary particles take no part
    /// in the SPH sums and push fluid away closer than r0.
    Repulsive,
    /// Boundary particles take the pressure of the fluid around them, extrapolated with its
    /// hydrostatic head (Adami, Hu & Adams 2012), every evaluation; no repulsion. No standoff
    /// from the wall: a thin sheet runs up a beach. The scene default (`solver.preset =
    /// "default"`, see [`crate::Preset`]); a violent splash may land a fraction of a spacing
    /// past a wall's face.
    Adami,
}

/// `solver.integrator`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Integrator {
    /// Kick–drift–kick leapfrog with density advanced with the positions (default).
    #[default]
    Leapfrog,
    /// DualSPHysics' symplectic position-Verlet: half-step predictor, one evaluation at the
    /// midpoint, density corrected by ρ(2−ε)/(2+ε), ε = −(Dρ/ρ)·dt.
    Symplectic,
    /// Monaghan's predictor–corrector (SPHysics): predict to the half step with the last
    /// rates, evaluate there, correct, extrapolate to the full step.
    PredictorCorrector,
}

/// `[solver.xsph]`: XSPH velocity correction (Monaghan 1989): particles move with
/// v + ε Σ_b 2m_b/(ρa+ρb) (v_b − v_a) W_ab (fluid neighbours).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct XsphConfig {
    /// ε. Typical 0.5 (Monaghan), range (0, 1].
    pub epsilon: f64,
}

/// `[solver.shifting]`: particle shifting, which keeps the particle distribution regular by
/// moving each fluid particle down the gradient of the particle concentration,
/// ∇C = Σ_b (m_b/ρ_b) ∇W_ab, with an extra drift velocity δv (the particle moves by δv·dt a
/// step). Two forms (`form`):
/// - `skillen` (Skillen et al. 2013, as in DualSPHysics): δv = −A h |v_a| ∇C, none where
///   ∇·r < `surface_threshold` (the free surface);
/// - `sun` (δ+-SPH, Sun, Colagrossi, Marrone & Zhang 2017, CMAME 315): the displacement a step
///   δr = −CFL·Ma·(2h)²·∇C, whose size is set by the sound speed, not by the particle's own
///   speed. With the acoustic step Δt = CFL·h/c_s and Ma = V/c_s (V the characteristic
///   velocity) this is δv = δr/Δt = −A h V ∇C with A = 4; at a shorter step the shift a step
///   shrinks with it (the same shift per unit time). Free surface: no shift where ∇·r <
///   `surface_threshold`; in the surface region (∇·r < `region_threshold`) only the part
///   tangent to the surface, (I − n⊗n)δv, with n the outward normal of the concentration
///   field smoothed over the neighbours, n ∝ −Σ_b V_b ∇C_b w_ab; the displacement a step is
///   capped at `max_step`·h; ∇C takes δ+-SPH's anti-clumping weight 1 + R (W_ab/W(dp))⁴
///   (`anti_clumping` = R), summed in a neighbour pass of its own.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShiftingConfig {
    /// `skillen` (default) or `sun`.
    #[serde(default)]
    pub form: ShiftingForm,
    /// A. Default 2 for `skillen` (Skillen et al.), 4 for `sun` (the (2h)² of δ+-SPH).
    #[serde(default)]
    pub coefficient: Option<f64>,
    /// ∇·r below which a particle counts as on the free surface and is not shifted. Default
    /// for `skillen` 2.75 in 3D and 1.5 in 2D (bulk values 3 and 2; DualSPHysics' ShiftTFS);
    /// for `sun` 1.2 in 3D and 0.8 in 2D (the top row of a flat surface, ∇·r ≈ 1 in 2D, is
    /// then in the surface region and shifted along the surface: with 1.5 the rotating patch
    /// of the stability suite clumps, 16% of it closer than dp/2 at ωt = 3 against 0%).
    #[serde(default)]
    pub surface_threshold: Option<f64>,
    /// `sun` only: ∇·r below which a particle is in the surface region and is shifted only
    /// along the surface. Default 2.9 in 3D and 1.95 in 2D, as the tensile control's region:
    /// it must hold every particle whose kernel the surface truncates (on a 2D square lattice
    /// with the cubic spline at h = 1.3 dp the second row of a flat surface has ∇·r between
    /// 1.8 and 1.95, and below the region it would be shifted outwards, across the surface).
    #[serde(default)]
    pub region_threshold: Option<f64>,
    /// `sun` only: the largest displacement a step, as a fraction of h. Default 0.2.
    #[serde(default)]
    pub max_step: Option<f64>,
    /// `sun` only: R of δ+-SPH's anti-clumping weight, ∇C = Σ_b V_b [1 + R (W_ab/W(dp))⁴]
    /// ∇W_ab, which pushes close pairs apart (the plain ∇C barely does: ∇W → 0 as r → 0).
    /// Default 0.2 (Sun et al.); 0 drops the term and the extra neighbour pass it costs.
    #[serde(default)]
    pub anti_clumping: Option<f64>,
}

/// The form of particle shifting (`solver.shifting.form`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShiftingForm {
    /// Skillen et al. (2013): δv = −A h |v| ∇C.
    #[default]
    Skillen,
    /// δ+-SPH (Sun et al. 2017): δv = −A h V ∇C, tangential in the surface region, capped.
    Sun,
}

impl ShiftingConfig {
    /// A in force.
    pub fn coefficient(&self) -> f64 {
        self.coefficient.unwrap_or(match self.form {
            ShiftingForm::Skillen => 2.0,
            ShiftingForm::Sun => 4.0,
        })
    }

    /// The free-surface threshold of ∇·r in force for `dimensions`.
    pub fn surface(&self, dimensions: u8) -> f64 {
        self.surface_threshold
            .unwrap_or(match (self.form, dimensions) {
                (ShiftingForm::Skillen, 2) => 1.5,
                (ShiftingForm::Skillen, _) => 2.75,
                (ShiftingForm::Sun, 2) => 0.8,
                (ShiftingForm::Sun, _) => 1.2,
            })
    }

    /// The surface-region threshold of ∇·r in force for `dimensions` (`sun`).
    pub fn region(&self, dimensions: u8) -> f64 {
        self.region_threshold
            .unwrap_or(if dimensions == 2 { 1.95 } else { 2.9 })
    }

    /// R of the anti-clumping weight in force (`sun`).
    pub fn anti_clumping(&self) -> f64 {
        self.anti_clumping.unwrap_or(0.2)
    }

    /// The largest displacement a step over h in force (`sun`).
    pub fn max_step(&self) -> f64 {
        self.max_step.unwrap_or(0.2)
    }
}

/// `[solver.tensile_control]`: the tensile instability control (TIC) of δ+-SPH (Sun,
/// Colagrossi, Marrone, Antuono & Zhang 2018, Comput. Phys. Commun. 224, eq. 9). In its own
/// momentum sum a fluid particle under tension (P_a < 0) away from the free surface takes
/// |P_a| in place of P_a: the pair term (P_a/ρ_a² + P_b/ρ_b²) becomes (|P_a|/ρ_a² + P_b/ρ_b²),
/// the difference form −(P_b − P_a) that has no tensile instability, while particles with
/// P_a ≥ 0 or in the free-surface region keep the standard form (the difference form there
/// would pull the surface apart). The free-surface region is where ∇·r = −Σ_b (m_b/ρ_b)
/// r_ab·∇W_ab is below `surface_threshold`. The pair force is then no longer antisymmetric
/// where the control acts, so momentum is conserved only approximately there.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TensileControlConfig {
    /// ∇·r below which a particle counts as in the free-surface region and keeps the standard
    /// pressure term. Default 1.95 in 2D and 2.9 in 3D, a few % under the bulk value (2 and 3;
    /// 2.02 and 2.98 on a square lattice with the cubic spline at h = 1.3 dp). The region
    /// must hold every particle whose kernel the surface truncates: there Σ_b V_b ∇W ≠ 0 and
    /// the difference form adds a spurious |P_a|·Σ_b V_b ∇W/ρ_a push outwards (with
    /// `[solver.shifting]`'s 1.5 the rotating patch of the stability suite blows up by ωt = 1.5).
    pub surface_threshold: Option<f64>,
}

impl TensileControlConfig {
    /// The threshold in force for `dimensions`.
    pub fn threshold(&self, dimensions: u8) -> f64 {
        self.surface_threshold
            .unwrap_or(if dimensions == 2 { 1.95 } else { 2.9 })
    }
}

/// The scene-file name of an effect choice (as `runup check` prints it).
pub trait EffectName {
    /// The name the scene file uses.
    fn name(&self) -> &'static str;
}

impl EffectName for KernelChoice {
    fn name(&self) -> &'static str {
        match self {
            Self::CubicSpline => "cubic_spline",
            Self::WendlandC2 => "wendland_c2",
        }
    }
}

impl EffectName for ViscosityModel {
    fn name(&self) -> &'static str {
        match self {
            Self::Cleary => "cleary",
            Self::Artificial => "artificial",
            Self::Laminar => "laminar",
        }
    }
}

impl EffectName for DiffusionModel {
    fn name(&self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Molteni => "molteni",
            Self::Fourtakas => "fourtakas",
        }
    }
}

impl EffectName for ShiftingForm {
    fn name(&self) -> &'static str {
        match self {
            Self::Skillen => "skillen",
            Self::Sun => "sun",
        }
    }
}

impl EffectName for BoundaryModel {
    fn name(&self) -> &'static str {
        match self {
            Self::DynamicRepulsive => "dynamic_repulsive",
            Self::Dynamic => "dynamic",
            Self::Repulsive => "repulsive",
            Self::Adami => "adami",
        }
    }
}

impl EffectName for Integrator {
    fn name(&self) -> &'static str {
        match self {
            Self::Leapfrog => "leapfrog",
            Self::Symplectic => "symplectic",
            Self::PredictorCorrector => "predictor_corrector",
        }
    }
}
