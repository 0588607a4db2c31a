//! Viscosity: Cleary's (the paper's eq. 4), Monaghan's artificial α, and laminar
//! (Morris 1997 / Lo & Shao 2002). Each in f64 ([`Viscosity`], the reference passes) and as
//! its f32 lane twin (the constants [`ClearyV`], [`ArtificialV`], [`LaminarV`] and the lane
//! maths in [`viscosity_lanes`]), side by side.

use crate::forces::Packed;
use runup_state::Vec3;

/// A viscosity term of the momentum equation.
pub(crate) trait Viscosity: Copy + Send + Sync {
    /// The viscous acceleration of a due to b and its power a_visc · v_ab (≤ 0).
    fn pair(&self, a: &Packed, b: &Packed, r_ab: &Vec3, r2: f64, vdotr: f64, f: f64)
        -> (Vec3, f64);
}

/// Cleary's term of eq. (4) for a uniform μ: ξ·2μ (v_ab·r_ab)/(ρaρb(r² + η²)) · r_ab F.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Cleary {
    /// ξ · 4μaμb/(μa+μb) = ξ·2μ.
    pub k: f64,
    pub eta2: f64,
}

impl Viscosity for Cleary {
    #[inline(always)]
    fn pair(
        &self,
        a: &Packed,
        b: &Packed,
        r_ab: &Vec3,
        r2: f64,
        vdotr: f64,
        f: f64,
    ) -> (Vec3, f64) {
        let s = b.mass * self.k * vdotr / (a.rho * b.rho * (r2 + self.eta2)) * f;
        (r_ab * s, s * vdotr)
    }
}

/// Monaghan's artificial viscosity, approaching pairs only:
/// Π = −α c_s h (v_ab·r_ab)/((r² + η²) ρ̄), a = −m_b Π ∇W.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Artificial {
    /// α c_s h.
    pub ach: f64,
    pub eta2: f64,
}

impl Viscosity for Artificial {
    #[inline(always)]
    fn pair(
        &self,
        a: &Packed,
        b: &Packed,
        r_ab: &Vec3,
        r2: f64,
        vdotr: f64,
        f: f64,
    ) -> (Vec3, f64) {
        if vdotr < 0.0 {
            let pi = -self.ach * vdotr / ((r2 + self.eta2) * 0.5 * (a.rho + b.rho));
            let s = -b.mass * pi * f;
            (r_ab * s, s * vdotr)
        } else {
            (Vec3::zeros(), 0.0)
        }
    }
}

/// Laminar viscosity (Lo & Shao 2002): m_b 4ν r²F/((ρa+ρb)(r² + η²)) v_ab.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Laminar {
    /// 4ν.
    pub four_nu: f64,
    pub eta2: f64,
}

impl Viscosity for Laminar {
    #[inline(always)]
    fn pair(&self, a: &Packed, b: &Packed, _: &Vec3, r2: f64, _: f64, f: f64) -> (Vec3, f64) {
        let vab = a.vel - b.vel;
        let s = b.mass * self.four_nu * r2 * f / ((a.rho + b.rho) * (r2 + self.eta2));
        (vab * s, s * vab.norm_squared())
    }
}

/// Cleary's term in f32.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ClearyV {
    pub(crate) k: f32,
    pub(crate) eta2: f32,
}

impl ClearyV {
    pub fn of(v: &Cleary) -> Self {
        Self {
            k: v.k as f32,
            eta2: v.eta2 as f32,
        }
    }
}

/// Monaghan's artificial viscosity in f32 (approaching pairs).
#[derive(Debug, Clone, Copy)]
pub(crate) struct ArtificialV {
    pub(crate) ach: f32,
    pub(crate) eta2: f32,
}

impl ArtificialV {
    pub fn of(v: &Artificial) -> Self {
        Self {
            ach: v.ach as f32,
            eta2: v.eta2 as f32,
        }
    }
}

/// Laminar viscosity in f32.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LaminarV {
    pub(crate) four_nu: f32,
    pub(crate) eta2: f32,
}

impl LaminarV {
    pub fn of(v: &Laminar) -> Self {
        Self {
            four_nu: v.four_nu as f32,
            eta2: v.eta2 as f32,
        }
    }
}

/// The viscosities' lane maths: [`PairV`](what a pair reads), the `ViscV` trait and its impls for [`ClearyV`], [`ArtificialV`], [`LaminarV`].
/// Expanded by `lanes/passes.rs` inside each SIMD copy (AVX-512, AVX2, portable), over
/// that copy's `FV`/`MV` lane types, so the three copies share these tokens exactly.
macro_rules! viscosity_lanes {
    () => {
        /// What a pair's viscous term reads, per lane.
        pub(crate) struct PairV<'a> {
            a: &'a AV,
            b: &'a B,
            /// ρ_b.
            rho_b: FV,
            /// v_a − v_b.
            dv: [FV; 3],
            r2: FV,
            /// (v_a − v_b)·r_ab.
            vdotr: FV,
            /// F(r).
            f: FV,
            /// 1/(r² + η²).
            inv_e: FV,
        }

        /// A viscosity term on lanes (see [`crate::effects::viscosity::Viscosity`]), as coefficients of r_ab and
        /// (with `DV`) of v_ab, so the momentum pass adds them to the pressure term's coefficient.
        pub(crate) trait ViscV: Copy + Send + Sync {
            /// Whether the term has a v_ab part (laminar viscosity).
            const DV: bool;
            /// η² \[m²\] of the term's 1/(r² + η²).
            fn eta2(&self) -> f32;
            /// (c_r, c_v, power): the viscous acceleration of a is c_r r_ab + c_v v_ab and its power
            /// a_visc · v_ab, per lane.
            fn pairv(&self, p: &PairV<'_>) -> (FV, FV, FV);
            /// [`ViscV::pairv`] per unit mass of b (the same for a and b: m_b is the only factor
            /// of a's not symmetric in the pair).
            fn unitv(&self, p: &PairV<'_>) -> (FV, FV, FV);
        }

        impl ViscV for ClearyV {
            const DV: bool = false;
            #[inline(always)]
            fn eta2(&self) -> f32 {
                self.eta2
            }
            #[inline(always)]
            fn pairv(&self, p: &PairV<'_>) -> (FV, FV, FV) {
                let s = p.b.m
                    * FV::splat(self.k)
                    * p.vdotr
                    * (p.a.inv_rho * p.b.inv_rho * p.inv_e)
                    * p.f;
                (s, FV::zero(), s * p.vdotr)
            }
            #[inline(always)]
            fn unitv(&self, p: &PairV<'_>) -> (FV, FV, FV) {
                let s = FV::splat(self.k) * p.vdotr * (p.a.inv_rho * p.b.inv_rho * p.inv_e) * p.f;
                (s, FV::zero(), s * p.vdotr)
            }
        }

        impl ViscV for ArtificialV {
            const DV: bool = false;
            #[inline(always)]
            fn eta2(&self) -> f32 {
                self.eta2
            }
            #[inline(always)]
            fn pairv(&self, p: &PairV<'_>) -> (FV, FV, FV) {
                let pi = FV::zero()
                    - FV::splat(self.ach) * p.vdotr * p.inv_e
                        / (FV::splat(0.5) * (p.a.rho + p.rho_b));
                let s = FV::zero() - p.b.m * pi * p.f;
                let s = p.vdotr.lt(FV::zero()).select(s, FV::zero());
                (s, FV::zero(), s * p.vdotr)
            }
            #[inline(always)]
            fn unitv(&self, p: &PairV<'_>) -> (FV, FV, FV) {
                let pi = FV::zero()
                    - FV::splat(self.ach) * p.vdotr * p.inv_e
                        / (FV::splat(0.5) * (p.a.rho + p.rho_b));
                let s = FV::zero() - pi * p.f;
                let s = p.vdotr.lt(FV::zero()).select(s, FV::zero());
                (s, FV::zero(), s * p.vdotr)
            }
        }

        impl ViscV for LaminarV {
            const DV: bool = true;
            #[inline(always)]
            fn eta2(&self) -> f32 {
                self.eta2
            }
            #[inline(always)]
            fn pairv(&self, p: &PairV<'_>) -> (FV, FV, FV) {
                let s =
                    p.b.m * FV::splat(self.four_nu) * p.r2 * p.f * p.inv_e / (p.a.rho + p.rho_b);
                let dv = &p.dv;
                let dv2 = dv[0] * dv[0] + dv[1] * dv[1] + dv[2] * dv[2];
                (FV::zero(), s, s * dv2)
            }
            #[inline(always)]
            fn unitv(&self, p: &PairV<'_>) -> (FV, FV, FV) {
                let s = FV::splat(self.four_nu) * p.r2 * p.f * p.inv_e / (p.a.rho + p.rho_b);
                let dv = &p.dv;
                let dv2 = dv[0] * dv[0] + dv[1] * dv[1] + dv[2] * dv[2];
                (FV::zero(), s, s * dv2)
            }
        }
    };
}
pub(crate) use viscosity_lanes;
