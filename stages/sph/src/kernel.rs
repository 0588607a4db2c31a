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
    #[inline]
    pub fn params(&self) -> (f64, f64) {
        (self.inv_h, self.sigma)
    }

    /// Smoothing length h.
    #[inline]
    pub fn h(&self) -> f64 {
        self.h
    }

    /// Support radius 2h.
    #[inline]
    pub fn support(&self) -> f64 {
        2.0 * self.h
    }

    /// W(r).
    #[inline]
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
    #[inline]
    pub fn params(&self) -> (f64, f64) {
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
