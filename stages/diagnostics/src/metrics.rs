//! Error metrics against references: pure functions of series and profiles, used by
//! `runup study` to score a run against an experiment or an exact solution.
//!
//! - [`rms_error`], [`rms_relative_error`]: a simulated time series (linearly interpolated)
//!   against reference points, e.g. a dam-break surge front against Martin & Moyce (1952);
//! - [`relative_l2`]: a profile against its exact values, e.g. a hydrostatic pressure profile;
//! - [`TaitHydrostatic`]: the exact hydrostatic pressure of a Tait fluid at rest;
//! - [`zero_crossing_period`]: the period of an oscillation from a least-squares fit of its
//!   zero crossings; [`linear_wave_period`]: ω² = g k tanh(k h) of a standing wave;
//! - [`peak`], [`celerity`], [`solitary_celerity`]: a wave's arrival, speed and height;
//! - [`convergence_order`]: the observed order p of err ≈ C·dpᵖ; [`pareto_front`]: the runs
//!   no other run beats in both cost and error.
//!
//! Every function returns `None` (or NaN where noted) instead of a number it cannot compute.

/// Linear interpolation of `series` (abscissae strictly increasing) at `t`; `None` outside
/// its span or for an empty series.
pub fn interpolate(series: &[(f64, f64)], t: f64) -> Option<f64> {
    let first = series.first()?;
    let last = series.last()?;
    if !(t >= first.0 && t <= last.0) {
        return None;
    }
    let k = series.partition_point(|&(x, _)| x <= t);
    if k == 0 {
        return Some(first.1);
    }
    if k >= series.len() {
        return Some(last.1);
    }
    let (x0, y0) = series[k - 1];
    let (x1, y1) = series[k];
    if x1 == x0 {
        return Some(y0);
    }
    Some(y0 + (y1 - y0) * (t - x0) / (x1 - x0))
}

/// Pairs (simulated, reference) at the reference points inside the simulated series' span.
fn matched(sim: &[(f64, f64)], reference: &[(f64, f64)]) -> Vec<(f64, f64)> {
    reference
        .iter()
        .filter_map(|&(t, r)| interpolate(sim, t).map(|s| (s, r)))
        .collect()
}

/// Root mean square of sim(t_k) − r_k over the reference points (t_k, r_k) inside the span of
/// `sim` (interpolated linearly); `None` if no reference point is inside it.
pub fn rms_error(sim: &[(f64, f64)], reference: &[(f64, f64)]) -> Option<f64> {
    let m = matched(sim, reference);
    if m.is_empty() {
        return None;
    }
    Some((m.iter().map(|(s, r)| (s - r).powi(2)).sum::<f64>() / m.len() as f64).sqrt())
}

/// Root mean square of (sim(t_k) − r_k)/r_k over the reference points inside the span of
/// `sim`; points with r_k = 0 are left out. `None` if none is left.
pub fn rms_relative_error(sim: &[(f64, f64)], reference: &[(f64, f64)]) -> Option<f64> {
    let m: Vec<f64> = matched(sim, reference)
        .into_iter()
        .filter(|&(_, r)| r != 0.0)
        .map(|(s, r)| (s - r) / r)
        .collect();
    if m.is_empty() {
        return None;
    }
    Some((m.iter().map(|e| e * e).sum::<f64>() / m.len() as f64).sqrt())
}

/// Relative L2 error sqrt(Σ (v − e)² / Σ e²) of (value, exact) pairs; `None` if there are no
/// pairs or every exact value is zero.
pub fn relative_l2(pairs: impl IntoIterator<Item = (f64, f64)>) -> Option<f64> {
    let (mut num, mut den, mut n) = (0.0, 0.0, 0usize);
    for (v, e) in pairs {
        num += (v - e).powi(2);
        den += e * e;
        n += 1;
    }
    if n == 0 || den == 0.0 {
        return None;
    }
    Some((num / den).sqrt())
}

/// Exact hydrostatic pressure of a Tait fluid at rest, P = B[(ρ/ρ0)^γ − 1] with
/// dP/dz = −ρ g, given the pressure at the bed z = 0 (ρ0 g H for a column whose mass per area
/// is ρ0 H). With u = 1 + P/B, u^(1−1/γ) falls linearly with height:
/// u(z)^(1−1/γ) = u(0)^(1−1/γ) − (1 − 1/γ) ρ0 g z / B.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaitHydrostatic {
    /// Reference density ρ0 [kg/m³].
    pub rho0: f64,
    /// Gravity [m/s²].
    pub gravity: f64,
    /// Tait exponent γ.
    pub gamma: f64,
    /// B = ρ0 c²/γ \[Pa\].
    pub b: f64,
    /// Pressure at the bed z = 0 \[Pa\].
    pub bed_pressure: f64,
}

impl TaitHydrostatic {
    /// The profile of a column of depth `depth` at rest (bed pressure ρ0 g depth) for sound
    /// speed `c`.
    pub fn column(rho0: f64, gravity: f64, gamma: f64, c: f64, depth: f64) -> Self {
        Self {
            rho0,
            gravity,
            gamma,
            b: rho0 * c * c / gamma,
            bed_pressure: rho0 * gravity * depth,
        }
    }

    /// Pressure at height `z` above the bed \[Pa\]; 0 above the surface.
    pub fn pressure(&self, z: f64) -> f64 {
        let e = 1.0 - 1.0 / self.gamma;
        let u0 = 1.0 + self.bed_pressure / self.b;
        let ue = u0.powf(e) - e * self.rho0 * self.gravity * z / self.b;
        if ue <= 1.0 {
            return 0.0;
        }
        self.b * (ue.powf(1.0 / e) - 1.0)
    }
}

/// Period of an oscillation from its zero crossings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeriodFit {
    /// The fitted period \[s\]: twice the slope of crossing time against crossing number.
    pub period: f64,
    /// Crossings used.
    pub crossings: usize,
}

/// Period of the oscillation of `series` (time ascending) about `level`: the crossings of
/// `level` (located by linear interpolation between samples) are fitted by least squares
/// as t_n = t_0 + n·T/2. Needs at least 3 crossings (one full period).
pub fn zero_crossing_period(series: &[(f64, f64)], level: f64) -> Option<PeriodFit> {
    let mut cross = Vec::new();
    for w in series.windows(2) {
        let (t0, a) = (w[0].0, w[0].1 - level);
        let (t1, b) = (w[1].0, w[1].1 - level);
        if (a < 0.0 && b >= 0.0) || (a > 0.0 && b <= 0.0) {
            // A sample exactly on the level is counted once: as the end of this interval.
            if b == 0.0 {
                cross.push(t1);
            } else {
                cross.push(t0 + (t1 - t0) * a / (a - b));
            }
        }
    }
    let n = cross.len();
    if n < 3 {
        return None;
    }
    let pts: Vec<(f64, f64)> = cross
        .iter()
        .enumerate()
        .map(|(k, &t)| (k as f64, t))
        .collect();
    let (slope, _) = least_squares(&pts)?;
    Some(PeriodFit {
        period: 2.0 * slope,
        crossings: n,
    })
}

/// Least-squares line y = a·x + b through `pts`: (a, b); `None` for fewer than two distinct x.
fn least_squares(pts: &[(f64, f64)]) -> Option<(f64, f64)> {
    let n = pts.len() as f64;
    if pts.len() < 2 {
        return None;
    }
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let a = sxy / sxx;
    Some((a, my - a * mx))
}

/// Linear standing-wave period of mode `mode` in a rectangular tank of length `length` and
/// depth `depth`: ω² = g k tanh(k h), k = mode·π/L, T = 2π/ω.
pub fn linear_wave_period(length: f64, depth: f64, mode: u32, gravity: f64) -> f64 {
    let k = f64::from(mode) * std::f64::consts::PI / length;
    let omega = (gravity * k * (k * depth).tanh()).sqrt();
    2.0 * std::f64::consts::PI / omega
}

/// Celerity c = sqrt(g (d + H)) of a solitary wave of height `height` on still water `depth`
/// (Boussinesq, first order in H/d as used by Goring 1978).
pub fn solitary_celerity(depth: f64, height: f64, gravity: f64) -> f64 {
    (gravity * (depth + height)).sqrt()
}

/// The largest value of a series and when: (t, value); `None` for an empty series or one
/// without finite values. The first of equal maxima wins.
pub fn peak(series: &[(f64, f64)]) -> Option<(f64, f64)> {
    series.iter().copied().filter(|(_, v)| v.is_finite()).fold(
        None,
        |best: Option<(f64, f64)>, p| match best {
            Some(b) if b.1 >= p.1 => Some(b),
            _ => Some(p),
        },
    )
}

/// Wave speed from arrivals (position x, arrival time t): the least-squares slope dx/dt.
pub fn celerity(arrivals: &[(f64, f64)]) -> Option<f64> {
    let pts: Vec<(f64, f64)> = arrivals.iter().map(|&(x, t)| (t, x)).collect();
    least_squares(&pts).map(|(a, _)| a)
}

/// Observed convergence: err ≈ C·dpᵖ fitted by least squares in log–log.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrderFit {
    /// The observed order p.
    pub order: f64,
    /// The constant C.
    pub constant: f64,
    /// Coefficient of determination of the log–log fit (1: a straight line).
    pub r2: f64,
    /// Points used.
    pub points: usize,
}

/// Fits err ≈ C·dpᵖ to (dp, err) points with positive finite values (at least two distinct
/// dp); the order is the log–log slope.
pub fn convergence_order(points: &[(f64, f64)]) -> Option<OrderFit> {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|(d, e)| d.is_finite() && e.is_finite() && *d > 0.0 && *e > 0.0)
        .map(|(d, e)| (d.ln(), e.ln()))
        .collect();
    let (a, b) = least_squares(&pts)?;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / pts.len() as f64;
    let ss_tot: f64 = pts.iter().map(|p| (p.1 - my).powi(2)).sum();
    let ss_res: f64 = pts.iter().map(|p| (p.1 - (a * p.0 + b)).powi(2)).sum();
    Some(OrderFit {
        order: a,
        constant: b.exp(),
        r2: if ss_tot > 0.0 {
            1.0 - ss_res / ss_tot
        } else {
            1.0
        },
        points: pts.len(),
    })
}

/// Indices of the Pareto front of (cost, error) points, by increasing cost: a point is on it
/// when no other point has both cost ≤ and error ≤ with one of them strictly less. Points with
/// a non-finite cost or error are never on it.
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..points.len())
        .filter(|&i| points[i].0.is_finite() && points[i].1.is_finite())
        .collect();
    idx.sort_by(|&a, &b| {
        points[a]
            .0
            .total_cmp(&points[b].0)
            .then(points[a].1.total_cmp(&points[b].1))
    });
    let mut front = Vec::new();
    let mut best = f64::INFINITY;
    for i in idx {
        if points[i].1 < best {
            best = points[i].1;
            front.push(i);
        }
    }
    front
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rms_of_a_known_offset_and_relative_error() {
        // Simulated x(t) = 2t sampled every 0.1; reference 2t + 0.3 at t = 0.25, 0.5, 0.75:
        // every error is −0.3, so RMS 0.3; a point outside the span is not used.
        let sim: Vec<(f64, f64)> = (0..=10).map(|k| (0.1 * k as f64, 0.2 * k as f64)).collect();
        let reference = [(0.25, 0.8), (0.5, 1.3), (0.75, 1.8), (2.0, 99.0)];
        assert!((rms_error(&sim, &reference).unwrap() - 0.3).abs() < 1e-12);
        // Relative: sim = 1.1 × reference at every point → 10%.
        let reference: Vec<(f64, f64)> = [0.2, 0.45, 0.9]
            .iter()
            .map(|&t| (t, 2.0 * t / 1.1))
            .collect();
        assert!((rms_relative_error(&sim, &reference).unwrap() - 0.1).abs() < 1e-12);
        // Errors +10% and −20%: RMS sqrt((0.01 + 0.04)/2).
        let reference = [(0.5, 1.0 / 1.1), (1.0, 2.0 / 0.8)];
        let want = (0.05f64 / 2.0).sqrt();
        assert!((rms_relative_error(&sim, &reference).unwrap() - want).abs() < 1e-12);
        assert_eq!(rms_error(&sim, &[(5.0, 1.0)]), None);
        assert!((interpolate(&sim, 0.55).unwrap() - 1.1).abs() < 1e-12);
        assert_eq!(interpolate(&sim, -0.1), None);
    }

    #[test]
    fn relative_l2_of_a_profile_with_a_known_error() {
        // v = 1.05·e everywhere → 5%.
        let pairs = (1..=20).map(|k| {
            let e = k as f64;
            (1.05 * e, e)
        });
        assert!((relative_l2(pairs).unwrap() - 0.05).abs() < 1e-12);
        // One value off by 3 among exact values 4, 0, 0: sqrt(9/16).
        assert!((relative_l2([(7.0, 4.0), (0.0, 0.0), (0.0, 0.0)]).unwrap() - 0.75).abs() < 1e-15);
        assert_eq!(relative_l2(std::iter::empty()), None);
    }

    #[test]
    fn tait_hydrostatic_profile_balances_the_weight_above() {
        // dP/dz = −ρ(P) g with ρ = ρ0 (1 + P/B)^(1/γ): check by finite differences, the bed
        // value, and the incompressible limit (huge c) ρ0 g (H − z).
        let (rho0, g, gamma, c, depth) = (1000.0, 9.81, 7.0, 20.0, 0.4);
        let p = TaitHydrostatic::column(rho0, g, gamma, c, depth);
        assert!((p.pressure(0.0) - rho0 * g * depth).abs() < 1e-9);
        let b = rho0 * c * c / gamma;
        for z in [0.05, 0.2, 0.35] {
            let dz = 1e-5;
            let dpdz = (p.pressure(z + dz) - p.pressure(z - dz)) / (2.0 * dz);
            let rho = rho0 * (1.0 + p.pressure(z) / b).powf(1.0 / gamma);
            assert!((dpdz + rho * g).abs() < 1e-4 * rho * g, "z = {z}");
        }
        // Compressed fluid is denser, so the column is shorter: pressure reaches 0 below H.
        assert_eq!(p.pressure(depth), 0.0);
        let stiff = TaitHydrostatic::column(rho0, g, gamma, 1e4, depth);
        for z in [0.0, 0.1, 0.3] {
            let exact = rho0 * g * (depth - z);
            assert!((stiff.pressure(z) - exact).abs() < 1e-5 * rho0 * g * depth);
        }
    }

    #[test]
    fn zero_crossing_period_of_a_sine_and_a_damped_sine() {
        let period = 1.1816;
        let sine: Vec<(f64, f64)> = (0..4000)
            .map(|k| {
                let t = k as f64 * 1e-3;
                let w = 2.0 * std::f64::consts::PI / period;
                (t, 0.3 + 0.01 * (w * t + 0.4).sin() * (-0.2 * t).exp())
            })
            .collect();
        let fit = zero_crossing_period(&sine, 0.3).unwrap();
        assert!((fit.period - period).abs() < 1e-4, "{fit:?}");
        // Crossings where ωt + 0.4 = nπ inside 4 s: n = 1..6.
        assert_eq!(fit.crossings, 6);
        // A 5% longer period is found 5% longer.
        let slow: Vec<(f64, f64)> = sine.iter().map(|&(t, v)| (1.05 * t, v)).collect();
        let f2 = zero_crossing_period(&slow, 0.3).unwrap();
        assert!((f2.period / fit.period - 1.05).abs() < 1e-9);
        assert_eq!(zero_crossing_period(&sine[..700], 0.3), None);
    }

    #[test]
    fn linear_wave_period_matches_tabulated_values() {
        // analytic_reference_values.txt (ω² = g k tanh(kh)): L = 1, h = 0.5, n = 1: T =
        // 1.181816 s; L = 0.9, h = 0.093: T = 1.917090 s; L = 1.61, h = 0.3, n = 2: 1.118323 s.
        assert!((linear_wave_period(1.0, 0.5, 1, 9.81) - 1.181816).abs() < 1e-6);
        assert!((linear_wave_period(0.9, 0.093, 1, 9.81) - 1.917090).abs() < 1e-6);
        assert!((linear_wave_period(1.61, 0.3, 2, 9.81) - 1.118323).abs() < 1e-6);
        // Tabulated: d = 0.15, H = 0.045: c = 1.383094 m/s.
        assert!((solitary_celerity(0.15, 0.045, 9.81) - 1.383094).abs() < 1e-6);
    }

    #[test]
    fn celerity_and_peak_of_a_travelling_pulse() {
        // A sech² pulse moving at 1.4 m/s, read at three gauges: the arrivals give 1.4.
        let c = 1.4;
        let arrivals: Vec<(f64, f64)> = [1.0, 1.5, 2.2]
            .iter()
            .map(|&x| {
                let series: Vec<(f64, f64)> = (0..5000)
                    .map(|k| {
                        let t = k as f64 * 1e-3;
                        (t, 0.03 / (3.0 * (x - 0.2 - c * t)).cosh().powi(2))
                    })
                    .collect();
                let (t, a) = peak(&series).unwrap();
                assert!((a - 0.03).abs() < 1e-5);
                (x, t)
            })
            .collect();
        assert!((celerity(&arrivals).unwrap() - c).abs() < 2e-3);
        assert_eq!(peak(&[]), None);
    }

    #[test]
    fn convergence_order_of_a_power_law() {
        // err = 3·dp² exactly → order 2, C = 3, r² = 1.
        let pts: Vec<(f64, f64)> = [0.02, 0.01, 0.005, 0.0025]
            .iter()
            .map(|&d| (d, 3.0 * d * d))
            .collect();
        let f = convergence_order(&pts).unwrap();
        assert!((f.order - 2.0).abs() < 1e-12 && (f.constant - 3.0).abs() < 1e-9);
        assert!((f.r2 - 1.0).abs() < 1e-12 && f.points == 4);
        // First order with ±10% noise on alternate points: order within 0.2 of 1, r² < 1.
        let noisy: Vec<(f64, f64)> = [0.04, 0.02, 0.01, 0.005]
            .iter()
            .enumerate()
            .map(|(k, &d)| (d, d * if k % 2 == 0 { 1.1 } else { 0.9 }))
            .collect();
        let f = convergence_order(&noisy).unwrap();
        assert!((f.order - 1.0).abs() < 0.2 && f.r2 < 1.0, "{f:?}");
        assert_eq!(convergence_order(&[(0.01, 1.0)]), None);
    }

    #[test]
    fn pareto_front_keeps_the_undominated_points() {
        // (cost, error): 0 and 2 and 4 are the front; 1 is beaten by 0, 3 by 2.
        let pts = [
            (1.0, 0.5),
            (2.0, 0.6),
            (3.0, 0.2),
            (4.0, 0.2),
            (10.0, 0.1),
            (f64::NAN, 0.0),
        ];
        assert_eq!(pareto_front(&pts), vec![0, 2, 4]);
    }
}
