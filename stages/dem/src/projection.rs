//! The local metric frame of geographic DEMs: a transverse Mercator projection about the DEM.
//!
//! Why transverse Mercator about the DEM's own centre rather than UTM or a local tangent plane:
//! - it is conformal, so angles (the wave-maker's direction, the shoreline normal) are kept;
//! - with scale factor 1 on the DEM's central meridian, the scale error at a distance d east or
//!   west is ≈ d²/(2R²): 1.2·10⁻⁶ at 10 km, 3·10⁻⁵ at 50 km; UTM's k0 = 0.9996 alone is a
//!   4·10⁻⁴ distance error, close to the 10⁻³ the issue allows, and zones split large DEMs;
//! - a local tangent plane (east-north-up) is not conformal and its error grows the same way.
//!
//! The series are Krüger's, to third order in the third flattening n (the form in Karney 2011,
//! "Transverse Mercator with an accuracy of a few nanometers", truncated), and the latitude is
//! recovered from the conformal latitude by iteration: errors under 1 mm within a few hundred
//! km of the central meridian.

/// WGS84 semi-major axis \[m\].
pub const WGS84_A: f64 = 6_378_137.0;
/// WGS84 flattening.
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;

/// A transverse Mercator projection on WGS84 with scale factor 1 on its central meridian.
///
/// `forward` gives easting/northing in metres relative to the projection centre
/// `(lon0, lat0)`; `inverse` undoes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TransverseMercator {
    /// Central meridian \[degrees\] (east positive; any value, e.g. 203.5 for 156.5° W).
    pub lon0: f64,
    /// Latitude of the origin \[degrees\].
    pub lat0: f64,
    /// Northing of `lat0` on the central meridian from the equator \[m\] (subtracted).
    northing0: f64,
}

/// Eccentricity e, rectifying radius A, and the α, β series coefficients.
struct Series {
    e: f64,
    a: f64,
    alpha: [f64; 3],
    beta: [f64; 3],
}

fn series() -> Series {
    let n = WGS84_F / (2.0 - WGS84_F);
    let (n2, n3) = (n * n, n * n * n);
    Series {
        e: 2.0 * n.sqrt() / (1.0 + n),
        a: WGS84_A / (1.0 + n) * (1.0 + n2 / 4.0 + n2 * n2 / 64.0),
        alpha: [
            n / 2.0 - 2.0 * n2 / 3.0 + 5.0 * n3 / 16.0,
            13.0 * n2 / 48.0 - 3.0 * n3 / 5.0,
            61.0 * n3 / 240.0,
        ],
        beta: [
            n / 2.0 - 2.0 * n2 / 3.0 + 37.0 * n3 / 96.0,
            n2 / 48.0 + n3 / 15.0,
            17.0 * n3 / 480.0,
        ],
    }
}

impl TransverseMercator {
    /// The projection centred at `(lon0, lat0)` \[degrees\].
    pub fn new(lon0: f64, lat0: f64) -> TransverseMercator {
        let mut tm = TransverseMercator {
            lon0,
            lat0,
            northing0: 0.0,
        };
        tm.northing0 = tm.forward(lon0, lat0).1;
        tm
    }

    /// `(lon, lat)` \[degrees\] → `(easting, northing)` \[m\] from the centre.
    pub fn forward(&self, lon: f64, lat: f64) -> (f64, f64) {
        let s = series();
        let phi = lat.to_radians();
        let lam = (lon - self.lon0).to_radians();
        let sin_phi = phi.sin();
        let t = (sin_phi.atanh() - s.e * (s.e * sin_phi).atanh()).sinh();
        let xi_p = (t / lam.cos()).atan();
        let eta_p = (lam.sin() / (1.0 + t * t).sqrt()).atanh();
        let (mut xi, mut eta) = (xi_p, eta_p);
        for (j, a) in s.alpha.iter().enumerate() {
            let k = 2.0 * (j + 1) as f64;
            xi += a * (k * xi_p).sin() * (k * eta_p).cosh();
            eta += a * (k * xi_p).cos() * (k * eta_p).sinh();
        }
        (s.a * eta, s.a * xi - self.northing0)
    }

    /// `(easting, northing)` \[m\] from the centre → `(lon, lat)` \[degrees\].
    pub fn inverse(&self, e: f64, n: f64) -> (f64, f64) {
        let s = series();
        let xi = (n + self.northing0) / s.a;
        let eta = e / s.a;
        let (mut xi_p, mut eta_p) = (xi, eta);
        for (j, b) in s.beta.iter().enumerate() {
            let k = 2.0 * (j + 1) as f64;
            xi_p -= b * (k * xi).sin() * (k * eta).cosh();
            eta_p -= b * (k * xi).cos() * (k * eta).sinh();
        }
        // Conformal latitude χ → latitude φ: atanh(sin φ) = atanh(sin χ) + e·atanh(e·sin φ),
        // a fixed point that contracts by e² ≈ 0.0067 per pass.
        let chi = (xi_p.sin() / eta_p.cosh()).asin();
        let q = chi.sin().atanh();
        let mut sin_phi = chi.sin();
        for _ in 0..12 {
            sin_phi = (q + s.e * (s.e * sin_phi).atanh()).tanh();
        }
        let phi = sin_phi.asin();
        let lam = (eta_p.sinh() / xi_p.cos()).atan();
        (self.lon0 + lam.to_degrees(), phi.to_degrees())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centre_maps_to_zero_and_inverse_undoes_forward() {
        let tm = TransverseMercator::new(139.42, 42.11);
        let (e, n) = tm.forward(139.42, 42.11);
        assert!(e.abs() < 1e-9 && n.abs() < 1e-9, "{e} {n}");
        for &(lon, lat) in &[(139.3, 42.0), (139.9, 42.6), (138.5, 41.2), (139.42, 43.0)] {
            let (e, n) = tm.forward(lon, lat);
            let (lo, la) = tm.inverse(e, n);
            // 1e-9 degrees is 0.1 mm.
            assert!(
                (lo - lon).abs() < 1e-9 && (la - lat).abs() < 1e-9,
                "{lo} {la}"
            );
        }
    }

    #[test]
    fn meridian_arc_and_equator_agree_with_geographiclib() {
        // Meridian distance from the equator to 45° N on WGS84: 4 984 944.378 m
        // (geographiclib 2.1, Python: Geodesic.WGS84.Inverse(0, 0, 45, 0)['s12']).
        let tm = TransverseMercator::new(0.0, 0.0);
        let (e, n) = tm.forward(0.0, 45.0);
        assert!(e.abs() < 1e-9);
        assert!((n - 4_984_944.378).abs() < 0.01, "{n}");
        // On the equator a TM easting is a conformal stretch, not a distance; at 1° from the
        // central meridian its scale is 1 + (Δλ²/2)(1 + …): within 2e-4 of the arc 111 319.49 m.
        let (e, _) = tm.forward(1.0, 0.0);
        assert!((e / 111_319.491 - 1.0).abs() < 2e-4, "{e}");
    }
}
