//! The tensile control (∇·r threshold): f64 only — the f32 lanes refuse it
//! ([`crate::SolverConfig::validate`]).

use crate::forces::{Aux, Packed};

/// A tensile-instability control of the momentum equation: what a fluid particle's own
/// pressure term P_a/ρ_a² is in its momentum sum.
pub(crate) trait Tensile: Copy + Send + Sync {
    /// Particle a's own term (packed slot `s`) in its pair terms (P_a/ρ_a² + P_b/ρ_b²).
    fn own(&self, a: &Packed, s: usize) -> f64;
}

/// No control (the paper): P_a/ρ_a².
#[derive(Debug, Clone, Copy)]
pub(crate) struct NoTensile;

impl Tensile for NoTensile {
    #[inline(always)]
    fn own(&self, a: &Packed, _: usize) -> f64 {
        a.p_over_rho2
    }
}

/// δ+-SPH's tensile instability control (Sun et al. 2018, eq. 9): |P_a|/ρ_a² where ∇·r ≥
/// the surface threshold (away from the free surface), P_a/ρ_a² in the free-surface region.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Tic<'a> {
    /// The continuity pass's sums by packed fluid slot (∇·r).
    pub aux: &'a [Aux],
    /// ∇·r below which a particle is in the free-surface region.
    pub threshold: f64,
}

impl Tensile for Tic<'_> {
    #[inline(always)]
    fn own(&self, a: &Packed, s: usize) -> f64 {
        if self.aux[s].div_r >= self.threshold {
            a.p_over_rho2.abs()
        } else {
            a.p_over_rho2
        }
    }
}
