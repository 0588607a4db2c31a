//! Case 7: escape — particles driven out of the domain are removed and counted; the run
//! continues.

use crate::helpers;
use runup_solver::Solver;
use runup_state::Vec3;

/// With each boundary model, in f64 and in f32 pairs (whose leapfrog checks for exclusion in
/// its kick-drift pass): a 2D tank 1 m long with 0.2 m of water (dp = 0.02 m, 500 particles) whose domain ends
/// 0.1 m above the 0.5 m walls (`particles.headroom`); the water over 0.4 < x < 0.6 is
/// launched upward at 5 m/s (it could climb 1.27 m), and one particle starts at 1.5 ρ0,
/// beyond `solver.density_range`. Bounds:
/// - the dense particle is excluded when the solver starts (lost = 1 before the first step);
/// - the jet leaves through the top: at least half of the launched particles are lost
///   (measured: see the output line; the jet's base is held back by the water around it);
/// - every particle is accounted for: fluid left + lost = initial, and the losses reported
///   step by step add up to the total;
/// - none is left outside the domain, the run reaches its end time, the water left has no
///   NaN, none of it is more than dp/2 beyond a wall's face, and once the last particle has
///   left its KE + PE never rises by more than 1% of its M g × 0.2 m.
#[test]
fn escaping_particles_are_removed_and_counted() {
    for model in helpers::BOUNDARY_MODELS {
        for precision in ["f64", "f32"] {
            run(model, precision);
        }
    }
}

fn run(model: &str, precision: &str) {
    let (lx, depth, dp) = (1.0, 0.2, 0.02);
    let mut p = helpers::tank(
        2,
        [lx, 0.1, 0.5],
        [[0.0, 0.0, 0.0], [lx, 0.1, depth]],
        dp,
        &format!(
            "[solver]\ncharacteristic_velocity = 5.0\npair_precision = \"{precision}\"\n\
             [solver.viscosity]\nalpha = 0.02\n\
             [solver.boundary]\nmodel = \"{model}\"\n"
        ),
    );
    p.scene.particles.headroom = Some(0.1);
    let g = &mut p.generated;
    g.domain.max.z = 0.6;
    let fl = helpers::fluid(&g.particles);
    let n0 = fl.len() as u64;
    let mut jet = 0;
    for &i in &fl {
        let x = g.particles.pos[i];
        if x.x > 0.4 && x.x < 0.6 {
            g.particles.vel[i] = Vec3::new(0.0, 0.0, 5.0);
            jet += 1;
        }
    }
    g.particles.rho[fl[0]] = 1500.0;
    let domain = g.domain;
    let mut s = Solver::new(&p.scene.solver, p.generated);
    assert_eq!(
        s.state().lost,
        1,
        "{model} {precision}: the particle at 1.5 ρ0 was not excluded"
    );
    let t_end = 0.6;
    let mut stepwise = 1;
    let mut last_loss = 0.0;
    let mut after: Vec<(f64, f64)> = Vec::new();
    let mut depth_out: f64 = 0.0;
    while s.state().time < t_end {
        let info = s.step(t_end);
        stepwise += info.lost;
        if info.lost > 0 {
            last_loss = info.time;
            after.clear();
        }
        let q = s.particles();
        let (k, u) = helpers::mechanical(q, 9.81);
        after.push((info.time, k + u));
        let d = helpers::outside(q, [Some(0.0), None, Some(0.0)], [Some(lx), None, None]).1;
        depth_out = depth_out.max(d / dp);
        assert!(
            helpers::fluid(q)
                .iter()
                .all(|&i| domain.contains(&q.pos[i])),
            "{model} {precision}: a fluid particle outside the domain at t = {}",
            info.time
        );
    }
    let q = s.particles();
    let left = helpers::fluid(q).len() as u64;
    let lost = s.state().lost;
    let mass: f64 = helpers::fluid(q).iter().map(|&i| q.mass[i]).sum();
    let rise = after
        .iter()
        .map(|&(_, e)| e - after[0].1)
        .fold(f64::MIN, f64::max);
    println!(
        "escape {model} {precision}: {jet} launched, {lost} lost (1 by density), last at t = {last_loss:.3} s; \
         {left} left; deepest beyond a face {depth_out:.3} dp; after the last loss max ΔE = \
         {:+.2e} M g d",
        rise / (mass * 9.81 * depth)
    );
    assert!(
        s.state().time >= t_end,
        "{model} {precision}: the run stopped early"
    );
    assert!(!helpers::any_nan(q), "{model} {precision}: NaN");
    assert_eq!(
        left + lost,
        n0,
        "{model} {precision}: particles unaccounted for"
    );
    assert_eq!(
        stepwise, lost,
        "{model} {precision}: the step-by-step losses do not add up"
    );
    assert!(
        2 * (lost - 1) >= jet,
        "{model} {precision}: only {} of {jet} launched left",
        lost - 1
    );
    assert!(
        depth_out < 0.5,
        "{model} {precision}: a particle {depth_out} dp beyond a face"
    );
    assert!(
        rise < 0.01 * mass * 9.81 * depth,
        "{model} {precision}: energy rose {rise} J/m"
    );
}
