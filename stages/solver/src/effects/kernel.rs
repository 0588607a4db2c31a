//! The kernels' f32 lane twins: the cubic spline's and Wendland C2's constants in f32 and their
//! lane maths ([`kernel_lanes`]). Their f64 forms ([`CubicSpline`], [`WendlandC2`]) live in
//! `runup-sph`, which the diagnostics share.

use runup_sph::{CubicSpline, WendlandC2};

/// The cubic spline's constants in f32.
#[derive(Debug, Clone, Copy)]
pub(crate) struct CubicV {
    pub(crate) h: f32,
    pub(crate) inv_h: f32,
    /// σ/h².
    pub(crate) s: f32,
    /// σ (W's scale).
    pub(crate) sigma: f32,
    pub(crate) support2: f32,
}

impl CubicV {
    pub fn of(k: &CubicSpline) -> Self {
        let (inv_h, sigma) = k.params();
        Self {
            h: (1.0 / inv_h) as f32,
            inv_h: inv_h as f32,
            s: (sigma * inv_h * inv_h) as f32,
            sigma: sigma as f32,
            support2: (4.0 / (inv_h * inv_h)) as f32,
        }
    }
}

/// Wendland C2's constants in f32 (F = −5σ(1 − q/2)³/h²).
#[derive(Debug, Clone, Copy)]
pub(crate) struct WendlandV {
    pub(crate) inv_h: f32,
    /// −5σ/h².
    pub(crate) s: f32,
    /// σ (W's scale).
    pub(crate) sigma: f32,
    pub(crate) support2: f32,
}

impl WendlandV {
    pub fn of(k: &WendlandC2) -> Self {
        let (inv_h, sigma) = k.params();
        Self {
            inv_h: inv_h as f32,
            s: (-5.0 * sigma * inv_h * inv_h) as f32,
            sigma: sigma as f32,
            support2: (4.0 / (inv_h * inv_h)) as f32,
        }
    }
}

/// The kernels' lane maths: the `GradV` trait (F(r) = (dW/dr)/r on lanes) and its impls for [`CubicV`] and [`WendlandV`].
/// Expanded by `lanes/passes.rs` inside each SIMD copy (AVX-512, AVX2, portable), over
/// that copy's `FV`/`MV` lane types, so the three copies share these tokens exactly.
macro_rules! kernel_lanes {
    () => {
        /// A kernel's F(r) = (dW/dr)/r on lanes.
        pub(crate) trait GradV: Copy + Send + Sync {
            /// F(r) from r and 1/r: lanes at or past the support give 0; at r = 0 the inner branch
            /// is taken, whatever 1/r is.
            fn gradv(&self, r: FV, inv_r: FV) -> FV;
            /// W(r) on lanes: lanes at or past the support give 0.
            fn wv(&self, r: FV) -> FV;
            /// (2h)².
            fn support2(&self) -> f32;
        }

        impl GradV for CubicV {
            #[inline(always)]
            fn gradv(&self, r: FV, inv_r: FV) -> FV {
                let q = r * FV::splat(self.inv_h);
                let s = FV::splat(self.s);
                let inner = s * (FV::splat(-3.0) + FV::splat(2.25) * q);
                let t = FV::splat(2.0) - q;
                // 1/q = h/r.
                let outer = FV::splat(-0.75) * s * t * t * (FV::splat(self.h) * inv_r);
                let outer = q.lt(FV::splat(2.0)).select(outer, FV::zero());
                q.lt(FV::splat(1.0)).select(inner, outer)
            }
            #[inline(always)]
            fn wv(&self, r: FV) -> FV {
                let q = r * FV::splat(self.inv_h);
                let sigma = FV::splat(self.sigma);
                let inner =
                    sigma * (FV::splat(1.0) - FV::splat(1.5) * q * q + FV::splat(0.75) * q * q * q);
                let t = FV::splat(2.0) - q;
                let outer = q
                    .lt(FV::splat(2.0))
                    .select(FV::splat(0.25) * sigma * t * t * t, FV::zero());
                q.lt(FV::splat(1.0)).select(inner, outer)
            }
            #[inline(always)]
            fn support2(&self) -> f32 {
                self.support2
            }
        }

        impl GradV for WendlandV {
            #[inline(always)]
            fn gradv(&self, r: FV, _: FV) -> FV {
                let q = r * FV::splat(self.inv_h);
                let t = FV::splat(1.0) - FV::splat(0.5) * q;
                q.lt(FV::splat(2.0))
                    .select(FV::splat(self.s) * t * t * t, FV::zero())
            }
            #[inline(always)]
            fn wv(&self, r: FV) -> FV {
                let q = r * FV::splat(self.inv_h);
                let t = FV::splat(1.0) - FV::splat(0.5) * q;
                let w =
                    FV::splat(self.sigma) * t * t * t * t * (FV::splat(2.0) * q + FV::splat(1.0));
                q.lt(FV::splat(2.0)).select(w, FV::zero())
            }
            #[inline(always)]
            fn support2(&self) -> f32 {
                self.support2
            }
        }
    };
}
pub(crate) use kernel_lanes;
