//! Case 7: escape — particles driven out of the domain are removed and counted by reason; the
//! run continues.

use crate::helpers;
use runup_solver::Solver;
use runup_state::{LossReason, Vec3};

/// The losses each case may have (model, precision, lost), the dense particle included: a
/// few above the measured (2026-12-24: 87 with the dynamic models, f64 and f32 alike: 86 of
/// the 100 launched and the dense one; 101 with repulsive-only walls, all of them, the most
/// there can be).
const BUDGET: [(&str, &str, u64); 6] = [
    ("dynamic_repulsive", "f64", 90),
    ("dynamic_repulsive", "f32", 90),
    ("dynamic", "f64", 90),
    ("dynamic", "f32", 90),
    ("repulsive", "f64", 101),
    ("repulsive", "f32", 101),
];

/// With each boundary model, in f64 and in f32 pairs (whose leapfrog checks for exclusion in
/// its kick-drift pass): a 2D tank 1 m long with 0.2 m of water (dp = 0.02 m, 500 particles) whose domain ends
/// 0.1 m above the 0.5 m walls (`particles.headroom`); the water over 0.4 < x < 0.6 is
/// launched upward at 5 m/s (it could climb 1.27 m), and one particle starts at 1.5 ρ0,
/// beyond `solver.density_range`. Bounds:
/// - the dense particle is excluded when the solver starts, counted as out of the density
///   range and recorded first (step 0), before the first step;
/// - the jet leaves through the top: at least half of the launched particles are lost, and at
///   most the budget below, for each model and precision (measured: see the output line and
///   `BUDGET`; the jet's base is held back by the water around it); every loss but the dense
///   particle's is one that left the domain, none is non-finite;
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
    let dense = g.particles.id[fl[0]];
    let mut s = Solver::new(&p.scene.solver, p.generated);
    let l = s.losses();
    assert_eq!(
        (l.total(), l.density, l.first.len()),
        (1, 1, 1),
        "{model} {precision}: the particle at 1.5 ρ0 was not excluded"
    );
    let f = l.first[0];
    assert_eq!(
        (f.id, f.reason, f.step, f.density),
        (dense, LossReason::Density, 0, 1500.0)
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
    let lost = s.losses().total();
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
    // The budget: the measured losses of each case.
    let budget = BUDGET
        .iter()
        .find(|b| (b.0, b.1) == (model, precision))
        .expect("a budget for each case")
        .2;
    crate::common::assert_losses(&s, budget, &format!("escape {model} {precision}"));
    let l = s.losses();
    assert_eq!(
        (l.density, l.left_domain),
        (1, lost - 1),
        "{model} {precision}: by reason"
    );
    assert!(
        l.first[1..]
            .iter()
            .all(|f| f.reason == LossReason::LeftDomain
                && f.step > 0
                && f.position[2] > domain.max.z),
        "{model} {precision}: the first lost after the start: {:?}",
        l.first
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

/// A blow-up mid-run: NaN velocities put into every 10th fluid particle of a still 2D tank
/// after 20 steps (through a restart, as a step that blew up leaves them). The next step
/// removes them, counted as non-finite (their positions turn NaN in the drift), none as having
/// left the domain or the density range, the first eight recorded by id with that step; and
/// the tests' loss budget fails on them whatever the budget.
#[test]
fn a_blow_up_is_counted_as_non_finite() {
    let p = helpers::tank(
        2,
        [0.5, 0.1, 0.3],
        [[0.0, 0.0, 0.0], [0.5, 0.1, 0.1]],
        0.02,
        "[solver.viscosity]\nalpha = 0.02\n",
    );
    let gen = p.generated.clone();
    let mut s = Solver::new(&p.scene.solver, p.generated);
    for _ in 0..20 {
        s.step(f64::INFINITY);
    }
    crate::common::assert_losses(&s, 0, "still tank, 20 steps"); // measured: 0
    let (mut q, rates) = s.gather().unwrap();
    let poisoned: Vec<u32> = helpers::fluid(&q)
        .into_iter()
        .step_by(10)
        .map(|i| {
            q.vel[i].z = f64::NAN;
            q.id[i]
        })
        .collect();
    assert!(poisoned.len() > 8, "{} poisoned", poisoned.len());
    let state = s.state().clone();
    let mut s = Solver::restore(&p.scene.solver, gen, q, rates, state).unwrap();
    let info = s.step(f64::INFINITY);
    let n = poisoned.len() as u64;
    assert_eq!(info.lost, n);
    let l = s.losses();
    assert_eq!((l.non_finite, l.left_domain, l.density), (n, 0, 0));
    assert_eq!(l.first.len(), 8);
    for (f, &id) in l.first.iter().zip(&poisoned) {
        assert_eq!((f.id, f.reason, f.step), (id, LossReason::NonFinite, 21));
        assert!(f.velocity[2].is_nan() && f.position[2].is_nan(), "{f}");
        assert!(f.position[0].is_finite() && f.density.is_finite(), "{f}");
    }
    let s = std::panic::AssertUnwindSafe(&s);
    let caught = std::panic::catch_unwind(|| crate::common::assert_losses(*s, 1000, "blow-up"));
    assert!(caught.is_err(), "the budget check let a blow-up through");
}
