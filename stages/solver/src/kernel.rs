//! The cubic spline kernel (Monaghan 1992) in three dimensions, support radius 2h.

/// Cubic spline kernel W(r, h) with compact support 2h, normalised in 3D (σ = 1/(π h³)).
#[derive(Debug, Clone, Copy)]
pub struct CubicSpline {
    h: f64,
    inv_h: f64,
    sigma: f64,
}

impl CubicSpline {
    /// Kernel of smoothing length `h` [m].
    pub fn new(h: f64) -> Self {
        Self {
            h,
            inv_h: 1.0 / h,
            sigma: 1.0 / (std::f64::consts::PI * h * h * h),
        }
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
}
