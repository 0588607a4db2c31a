//! Density diffusion: none, Molteni & Colagrossi (2009) and Fourtakas et al. (2019). Each in
//! f64 ([`Diffusion`], the reference passes) and as its f32 lane twin ([`NoDiffV`], [`DeltaV`]
//! and the lane maths in [`diffusion_lanes`]), side by side.

use crate::forces::Packed;
use runup_state::Vec3;

/// A density diffusion term of the continuity equation (fluid–fluid pairs).
pub(crate) trait Diffusion: Copy + Send + Sync {
    /// Whether the term exists (folds the call away when not).
    const ON: bool;
    /// The pair's contribution to Dρ_a/dt (r_ab = x_a − x_b).
    fn term(&self, a: &Packed, b: &Packed, r_ab: &Vec3, r2: f64, f: f64) -> f64;
}

/// No density diffusion (the paper).
#[derive(Debug, Clone, Copy)]
pub(crate) struct NoDiffusion;

impl Diffusion for NoDiffusion {
    const ON: bool = false;
    #[inline(always)]
    fn term(&self, _: &Packed, _: &Packed, _: &Vec3, _: f64, _: f64) -> f64 {
        0.0
    }
}

/// Molteni & Colagrossi (2009): 2δhc_s Σ (m_b/ρ_b)(ρ_b − ρ_a)(−r_ab·∇W)/(r² + η²).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Molteni {
    /// 2δhc_s.
    pub coef: f64,
    pub eta2: f64,
}

impl Diffusion for Molteni {
    const ON: bool = true;
    #[inline(always)]
    fn term(&self, a: &Packed, b: &Packed, _: &Vec3, r2: f64, f: f64) -> f64 {
        -self.coef * (b.mass / b.rho) * (b.rho - a.rho) * f * r2 / (r2 + self.eta2)
    }
}

/// Fourtakas et al. (2019): Molteni's term on the dynamic density difference
/// (ρ_b − ρ_a) − ρ0 g (z_a − z_b)/c_s² (the hydrostatic difference, linearised Tait).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Fourtakas {
    pub coef: f64,
    pub eta2: f64,
    /// ρ0 g / c_s².
    pub hydro: f64,
}

impl Diffusion for Fourtakas {
    const ON: bool = true;
    #[inline(always)]
    fn term(&self, a: &Packed, b: &Packed, r_ab: &Vec3, r2: f64, f: f64) -> f64 {
        let dynamic = (b.rho - a.rho) - self.hydro * r_ab.z;
        -self.coef * (b.mass / b.rho) * dynamic * f * r2 / (r2 + self.eta2)
    }
}

/// No density diffusion.
#[derive(Debug, Clone, Copy)]
pub(crate) struct NoDiffV;

/// Molteni & Colagrossi's term, and Fourtakas' with `hydro` ≠ 0, in f32.
#[derive(Debug, Clone, Copy)]
pub(crate) struct DeltaV {
    pub(crate) coef: f32,
    pub(crate) eta2: f32,
    pub(crate) hydro: f32,
    pub(crate) rho0: f32,
}

impl DeltaV {
    pub fn molteni(d: &Molteni, rho0: f64) -> Self {
        Self {
            coef: d.coef as f32,
            eta2: d.eta2 as f32,
            hydro: 0.0,
            rho0: rho0 as f32,
        }
    }
    pub fn fourtakas(d: &Fourtakas, rho0: f64) -> Self {
        Self {
            coef: d.coef as f32,
            eta2: d.eta2 as f32,
            hydro: d.hydro as f32,
            rho0: rho0 as f32,
        }
    }
}

/// The density diffusion terms' lane maths: the `DiffV` trait and its impls for [`NoDiffV`] and [`DeltaV`].
/// Expanded by `lanes/passes.rs` inside each SIMD copy (AVX-512, AVX2, portable), over
/// that copy's `FV`/`MV` lane types, so the three copies share these tokens exactly.
macro_rules! diffusion_lanes {
    () => {
        /// A density diffusion term on lanes (see [`crate::effects::diffusion::Diffusion`]).
        pub(crate) trait DiffV: Copy + Send + Sync {
            /// Whether the term exists.
            const ON: bool;
            /// The lanes' contributions to Dρ_a/dt.
            fn termv(&self, a: &AV, b: &B, r: &[FV; 3], r2: FV, f: FV) -> FV;
            /// The term for both of a pair: (the lanes' contributions to Dρ_a/dt, g), where b's to
            /// Dρ_b/dt is (m_a/ρ_a)·g (the term is antisymmetric but for the volume m/ρ).
            fn splitv(&self, a: &AV, b: &B, r: &[FV; 3], r2: FV, f: FV) -> (FV, FV);
        }

        impl DiffV for NoDiffV {
            const ON: bool = false;
            #[inline(always)]
            fn termv(&self, _: &AV, _: &B, _: &[FV; 3], _: FV, _: FV) -> FV {
                FV::zero()
            }
            #[inline(always)]
            fn splitv(&self, _: &AV, _: &B, _: &[FV; 3], _: FV, _: FV) -> (FV, FV) {
                (FV::zero(), FV::zero())
            }
        }

        impl DiffV for DeltaV {
            const ON: bool = true;
            #[inline(always)]
            fn termv(&self, a: &AV, b: &B, r: &[FV; 3], r2: FV, f: FV) -> FV {
                let rho_b = FV::splat(self.rho0) + b.dr;
                let dynamic = (b.dr - a.dr) - FV::splat(self.hydro) * r[2];
                FV::splat(-self.coef) * (b.m / rho_b) * dynamic * f * r2
                    / (r2 + FV::splat(self.eta2))
            }
            #[inline(always)]
            fn splitv(&self, a: &AV, b: &B, r: &[FV; 3], r2: FV, f: FV) -> (FV, FV) {
                let rho_b = FV::splat(self.rho0) + b.dr;
                let dynamic = (b.dr - a.dr) - FV::splat(self.hydro) * r[2];
                let g = FV::splat(self.coef) * dynamic * f * r2 / (r2 + FV::splat(self.eta2));
                (FV::zero() - (b.m / rho_b) * g, g)
            }
        }
    };
}
pub(crate) use diffusion_lanes;
