//! Case 2: violent impact — a dam break against the far wall and back, through the jet.

use crate::helpers::{self, BOUNDARY_MODELS};
use runup_solver::Solver;

/// What one impact run measured.
pub struct Impact {
    /// Largest rise of KE + PE above its initial value / (M g H).
    pub energy_rise: f64,
    /// Largest |ρ/ρ0 − 1| of any fluid particle over the run.
    pub density: f64,
    /// Smallest dt / the first dt.
    pub dt_ratio: f64,
    /// Smallest dt \[s\].
    pub dt_min: f64,
    /// Most fluid particles found beyond the tank's inner faces at once.
    pub out: usize,
    /// Deepest excursion of a fluid particle beyond an inner face / dp.
    pub depth: f64,
    /// Particles lost.
    pub lost: u64,
}

/// Colagrossi & Landrini's (2003) dam break in 2D: a column 2H wide and H tall at the left
/// wall of a tank 5.366 H long, run to t·sqrt(g/H) = `tn`: the surge hits the far wall at
/// t·sqrt(g/H) ≈ 2.5, runs up it, overturns as a plunging jet (≈ 5–6) and comes back
/// (≈ 7–8). H = 0.3 m, dp = H/15 (450 fluid particles).
pub fn run(model: &str, tn: f64, extra: &str) -> Impact {
    let hh = 0.3;
    let dp = hh / 15.0;
    let lx = 5.366 * hh;
    let p = helpers::tank(
        2,
        [lx, 0.1, 3.0 * hh],
        [[0.0, 0.0, 0.0], [2.0 * hh, 0.1, hh]],
        dp,
        &format!(
            "[solver.viscosity]\nalpha = 0.02\n[solver.boundary]\nmodel = \"{model}\"\n{extra}"
        ),
    );
    let mut s = Solver::new(&p.scene.solver, p.generated);
    let dt0 = s.state().dt;
    let q = s.particles();
    let mass: f64 = helpers::fluid(q).iter().map(|&i| q.mass[i]).sum();
    let scale = mass * 9.81 * hh;
    let (k0, u0) = helpers::mechanical(q, 9.81);
    let e0 = k0 + u0;
    let (mut rise, mut dens, mut out, mut depth): (f64, f64, usize, f64) = (f64::MIN, 0.0, 0, 0.0);
    let t_end = tn / (9.81 / hh).sqrt();
    let dt_min = helpers::run_to(&mut s, t_end, |s| {
        let q = s.particles();
        let (k, u) = helpers::mechanical(q, 9.81);
        rise = rise.max(k + u - e0);
        dens = dens.max(helpers::density_dev(q, 1000.0));
        let (n, d) = helpers::outside(q, [Some(0.0), None, Some(0.0)], [Some(lx), None, None]);
        out = out.max(n);
        depth = depth.max(d / dp);
    });
    assert!(!helpers::any_nan(s.particles()), "{model}: NaN");
    let r = Impact {
        energy_rise: rise / scale,
        density: dens,
        dt_ratio: dt_min / dt0,
        dt_min,
        out,
        depth,
        lost: crate::common::assert_losses(&s, 0, &format!("impact {model} {extra:?}")), // measured: 0
    };
    println!(
        "impact {model} {extra:?} to T = {tn}: {} steps, max (E − E0)/(MgH) = {:+.2e}, max \
         |ρ/ρ0 − 1| = {:.3}, dt min {:.3e} s = {:.3} × dt0, beyond a face {} (deepest {:.3} dp), lost {}",
        s.state().step,
        r.energy_rise,
        r.density,
        r.dt_min,
        r.dt_ratio,
        r.out,
        r.depth,
        r.lost
    );
    r
}

/// Bounds, for each boundary model, to t·sqrt(g/H) = 8 (≈ 1.4 s, ≈ 4,300 steps):
/// - no fluid particle ever beyond a wall's inner face with dynamic boundary particles, none
///   lost; repulsive-only walls let the fastest particles into the half spacing in front of
///   the first layer of boundary particles (Monaghan's force acts only closer than r0), so
///   for every model no particle may pass dp/2 beyond a face (the first layer's centres);
/// - KE + PE never rises above its initial value by more than 0.5% of M g H (only the
///   column's small elastic energy, ~(ΔP/ρ0c_s²)·M g H ≈ 5e-3 of it, could feed such a rise;
///   an injection by the impact would show as a rise of order the impact's KE);
/// - max |ρ/ρ0 − 1| below 20%: the impact is a water hammer, Δρ/ρ0 ≈ U/c_s with the surge at
///   Ritter's 2·sqrt(gH) = 3.4 m/s and c_s = 10·sqrt(2gH) = 24 m/s: 0.14; a particle squeezed
///   between the jet and the wall would exceed it;
/// - dt never below 0.3× the first dt (the CFL term cannot fall below
///   c_s/(c_s + |v|max) ≈ 0.8 of it; the force term takes over in the impact).
#[test]
fn dam_break_impact_against_a_wall_each_boundary_model() {
    for model in BOUNDARY_MODELS {
        let r = run(model, 8.0, "");
        assert!(
            r.depth < 0.5,
            "{model}: a particle {} dp beyond a wall's face",
            r.depth
        );
        if model != "repulsive" {
            assert_eq!(r.out, 0, "{model}: particles beyond a wall's face");
        }
        assert!(
            r.energy_rise < 5e-3,
            "{model}: energy rose {}",
            r.energy_rise
        );
        assert!(r.density < 0.2, "{model}: density deviation {}", r.density);
        assert!(r.dt_ratio > 0.3, "{model}: dt fell to {} × dt0", r.dt_ratio);
    }
}
