//! Smoothing kernels with support radius 2h, in two or three dimensions: the cubic spline
//! (Monaghan 1992, the paper's) and Wendland C2 (Wendland 1995).

use std::f64::consts::PI;

/// A smoothing kernel: the pair loops are generic over it (monomorphised per kernel).
pub trait Kernel: Copy + Send + Sync + 'static {
    /// W(r).
    fn w(&self, r: f64) -> f64;
    /// F(r) = (dW/dr)/r, so that ∇_a W_ab = r_ab · F(|r_ab|). Finite at r → 0.
    fn grad_factor(&self, r: f64) -> f64;
    /// Support radius (2h).
    fn support(&self) -> f64;
}

/// Cubic spline kernel W(r, h) with compact support 2h, normalised in 3D (σ = 1/(π h³)) or
/// 2D (σ = 10/(7π h²)).
#[derive(Debug, Clone, Copy)]
pub struct CubicSpline {
    h: f64,
    inv_h: f64,
    sigma: f64,
}

impl CubicSpline {
    /// 3D kernel of smoothing length `h` \[m\].
    pub fn new(h: f64) -> Self {
        Self::with_dimensions(h, 3)
    }

    /// Kernel of smoothing length `h` \[m\] normalised in `dim` (2 or 3) dimensions.
    pub fn with_dimensions(h: f64, dim: u8) -> Self {
        let sigma = if dim == 2 {
            10.0 / (7.0 * PI * h * h)
        } else {
            1.0 / (PI * h * h * h)
        };
        Self {
            h,
            inv_h: 1.0 / h,
            sigma,
        }
    }

    /// 1/h and the normalisation σ.
    pub(crate) fn params(&self) -> (f64, f64) {
        (self.inv_h, self.sigma)
    }

    /// Smoothing length h.
    pub fn h(&self) -> f64 {
        self.h
    }

    /// Support radius 2h.
    pub fn support(&self) -> f64 {
        2.0 * self.h
    }

    /// W(r).
    pub fn w(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q < 1.0 {
            self.sigma * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
        } else if q < 2.0 {
            let t = 2.0 - q;
            self.sigma * 0.25 * t * t * t
        } else {
            0.0
        }
    }

    /// F(r) = (dW/dr)/r, so that ∇_a W_ab = r_ab · F(|r_ab|). Finite at r → 0.
    #[inline(always)]
    pub fn grad_factor(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        let s = self.sigma * self.inv_h * self.inv_h;
        if q < 1.0 {
            s * (-3.0 + 2.25 * q)
        } else if q < 2.0 {
            let t = 2.0 - q;
            -s * 0.75 * t * t / q
        } else {
            0.0
        }
    }
}

impl Kernel for CubicSpline {
    #[inline(always)]
    fn w(&self, r: f64) -> f64 {
        CubicSpline::w(self, r)
    }
    #[inline(always)]
    fn grad_factor(&self, r: f64) -> f64 {
        CubicSpline::grad_factor(self, r)
    }
    #[inline(always)]
    fn support(&self) -> f64 {
        2.0 * self.h
    }
}

/// Wendland C2 kernel with support 2h: W = σ (1 − q/2)⁴ (2q + 1), q = r/h, with
/// σ = 21/(16π h³) in 3D and 7/(4π h²) in 2D.
#[derive(Debug, Clone, Copy)]
pub struct WendlandC2 {
    h: f64,
    inv_h: f64,
    sigma: f64,
}

impl WendlandC2 {
    /// Kernel of smoothing length `h` \[m\] normalised in `dim` (2 or 3) dimensions.
    pub fn with_dimensions(h: f64, dim: u8) -> Self {
        let sigma = if dim == 2 {
            7.0 / (4.0 * PI * h * h)
        } else {
            21.0 / (16.0 * PI * h * h * h)
        };
        Self {
            h,
            inv_h: 1.0 / h,
            sigma,
        }
    }
}

impl WendlandC2 {
    /// 1/h and the normalisation σ.
    pub(crate) fn params(&self) -> (f64, f64) {
        (self.inv_h, self.sigma)
    }
}

impl Kernel for WendlandC2 {
    #[inline(always)]
    fn w(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q < 2.0 {
            let t = 1.0 - 0.5 * q;
            let t2 = t * t;
            self.sigma * t2 * t2 * (2.0 * q + 1.0)
        } else {
            0.0
        }
    }
    /// dW/dr = −5σ q (1 − q/2)³ / h, so F = −5σ (1 − q/2)³ / h².
    #[inline(always)]
    fn grad_factor(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q < 2.0 {
            let t = 1.0 - 0.5 * q;
            -5.0 * self.sigma * self.inv_h * self.inv_h * t * t * t
        } else {
            0.0
        }
    }
    #[inline(always)]
    fn support(&self) -> f64 {
        2.0 * self.h
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ∫ W dV = 1 (midpoint rule in spherical shells).
    #[test]
    fn normalised() {
        let k = CubicSpline::new(0.7);
        let n = 20_000;
        let dr = k.support() / n as f64;
        let integral: f64 = (0..n)
            .map(|i| {
                let r = (i as f64 + 0.5) * dr;
                4.0 * std::f64::consts::PI * r * r * k.w(r) * dr
            })
            .sum();
        assert!((integral - 1.0).abs() < 1e-6, "∫W = {integral}");
    }

    /// F(r)·r matches a central difference of W, including across q = 1.
    #[test]
    fn gradient_matches_derivative() {
        let k = CubicSpline::new(1.3);
        for i in 1..200 {
            let r = i as f64 * 0.013;
            let e = 1e-6;
            let numeric = (k.w(r + e) - k.w(r - e)) / (2.0 * e);
            let analytic = k.grad_factor(r) * r;
            assert!(
                (numeric - analytic).abs() < 1e-6,
                "r={r} {numeric} {analytic}"
            );
        }
        assert_eq!(k.w(2.6), 0.0);
        assert_eq!(k.grad_factor(2.6), 0.0);
    }

    /// Both kernels integrate to 1 in 2D and 3D, and F·r matches dW/dr.
    #[test]
    fn both_kernels_normalised_in_2d_and_3d() {
        fn check<K: Kernel>(k: K, dim: u8) {
            let n = 20_000;
            let dr = k.support() / n as f64;
            let integral: f64 = (0..n)
                .map(|i| {
                    let r = (i as f64 + 0.5) * dr;
                    let shell = if dim == 2 {
                        2.0 * PI * r
                    } else {
                        4.0 * PI * r * r
                    };
                    shell * k.w(r) * dr
                })
                .sum();
            assert!((integral - 1.0).abs() < 1e-6, "{dim}D: ∫W = {integral}");
            for i in 1..100 {
                let r = i as f64 * k.support() / 100.0;
                let e = 1e-6;
                let numeric = (k.w(r + e) - k.w(r - e)) / (2.0 * e);
                assert!((numeric - k.grad_factor(r) * r).abs() < 1e-5 * k.w(0.0));
            }
        }
        for dim in [2, 3] {
            check(CubicSpline::with_dimensions(0.7, dim), dim);
            check(WendlandC2::with_dimensions(0.7, dim), dim);
        }
    }
}

/// The cubic spline's constants in f32.
#[derive(Debug, Clone, Copy)]
pub(crate) struct CubicV {
    pub(crate) h: f32,
    pub(crate) inv_h: f32,
    /// σ/h².
    pub(crate) s: f32,
    pub(crate) support2: f32,
}

impl CubicV {
    pub fn of(k: &CubicSpline) -> Self {
        let (inv_h, sigma) = k.params();
        Self {
            h: (1.0 / inv_h) as f32,
            inv_h: inv_h as f32,
            s: (sigma * inv_h * inv_h) as f32,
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
    pub(crate) support2: f32,
}

impl WendlandV {
    pub fn of(k: &WendlandC2) -> Self {
        let (inv_h, sigma) = k.params();
        Self {
            inv_h: inv_h as f32,
            s: (-5.0 * sigma * inv_h * inv_h) as f32,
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
            fn support2(&self) -> f32 {
                self.support2
            }
        }
    };
}
pub(crate) use kernel_lanes;
