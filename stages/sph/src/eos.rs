//! Tait equation of state, eq. (5)–(6) of the paper.

/// P = P0[(ρ/ρ0)^γ − 1] with γ·P0/ρ0 = c_s².
#[derive(Debug, Clone, Copy)]
pub struct Tait {
    /// Reference density ρ0 [kg/m³].
    pub rho0: f64,
    /// Exponent γ (7 for water).
    pub gamma: f64,
    /// Pressure scale P0 = ρ0 c_s²/γ \[Pa\].
    pub p0: f64,
    /// Speed of sound c_s [m/s].
    pub sound_speed: f64,
}

impl Tait {
    /// Equation of state for reference density `rho0`, exponent `gamma`, sound speed `c_s`.
    pub fn new(rho0: f64, gamma: f64, sound_speed: f64) -> Self {
        Self {
            rho0,
            gamma,
            p0: rho0 * sound_speed * sound_speed / gamma,
            sound_speed,
        }
    }

    /// Pressure at density ρ.
    #[inline]
    pub fn pressure(&self, rho: f64) -> f64 {
        let x = rho / self.rho0;
        // γ = 7 is the paper's value: x^7 by multiplication is exact to rounding and fast.
        let xg = if self.gamma == 7.0 {
            let x2 = x * x;
            let x3 = x2 * x;
            x3 * x3 * x
        } else {
            x.powf(self.gamma)
        };
        self.p0 * (xg - 1.0)
    }

    /// Internal (elastic) energy per unit mass stored by compression from ρ0 to ρ:
    /// e(ρ) = ∫_ρ0^ρ P/ρ'² dρ' = P0/(γ−1)·[(ρ/ρ0)^(γ−1) − 1]/ρ0 + P0·(1/ρ − 1/ρ0) [J/kg].
    /// The pressure work of the SPH momentum and continuity equations moves energy between
    /// the kinetic and this form, so an energy budget includes Σ m e(ρ).
    #[inline]
    pub fn internal_energy(&self, rho: f64) -> f64 {
        let x = rho / self.rho0;
        self.p0 / self.rho0
            * ((x.powf(self.gamma - 1.0) - 1.0) / (self.gamma - 1.0) + 1.0 / x - 1.0)
    }

    /// Density at pressure P (inverse of [`Tait::pressure`]).
    #[inline]
    pub fn density(&self, p: f64) -> f64 {
        self.rho0 * (1.0 + p / self.p0).powf(1.0 / self.gamma)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_sound_speed() {
        let eos = Tait::new(1000.0, 7.0, 40.0);
        assert_eq!(eos.pressure(1000.0), 0.0);
        let rho = eos.density(12_345.0);
        assert!((eos.pressure(rho) - 12_345.0).abs() < 1e-6);
        // dP/dρ at ρ0 equals c_s².
        let e = 1e-4;
        let dpdrho = (eos.pressure(1000.0 + e) - eos.pressure(1000.0 - e)) / (2.0 * e);
        assert!((dpdrho - 1600.0).abs() < 1e-3);
    }

    #[test]
    fn internal_energy_is_the_integral_of_p_over_rho_squared() {
        let eos = Tait::new(1000.0, 7.0, 40.0);
        assert_eq!(eos.internal_energy(1000.0), 0.0);
        for rho in [990.0, 1003.0, 1020.0] {
            // Midpoint rule with 20,000 intervals, error ~1e-9 relative.
            let n = 20_000;
            let d = (rho - 1000.0) / n as f64;
            let sum: f64 = (0..n)
                .map(|k| {
                    let r = 1000.0 + (k as f64 + 0.5) * d;
                    eos.pressure(r) / (r * r) * d
                })
                .sum();
            let e = eos.internal_energy(rho);
            assert!(
                (e - sum).abs() <= 1e-6 * sum.abs(),
                "ρ = {rho}: {e} vs {sum}"
            );
            assert!(e > 0.0, "compression or expansion from ρ0 stores energy");
        }
    }
}
