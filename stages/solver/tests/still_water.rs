//! Still water in a box: the fluid must stay at rest with a hydrostatic pressure profile.

use runup_testkit as common;

use runup_solver::Solver;
use runup_state::Kind;

/// H = 0.4 m of water in a 0.6 × 0.6 m tank, dp = H/10, 4000 steps (≈ 2.2 s, ~30 crossings of
/// the tank by sound). Bounds:
/// - max |v| < 1% of sqrt(g H) (issue #2);
/// - the bed pressure is within 5% of ρ0 g H. It is measured as the mean pressure of the
///   top layer of bed particles (the wall's own pressure under dynamic boundary particles,
///   compared at its depth H + dp/2) away from the side walls, and again by extrapolating a least-squares fit P(z) over the
///   fluid particles more than 2h from every wall; the fit's slope must be within 5% of −ρ0 g;
/// - no fluid particle outside the tank's walls, none lost.
#[test]

fn still_water_stays_still_and_hydrostatic() {
    let h = 0.4;
    let text = common::tank(
        [0.6, 0.6, 0.6],
        [[0.0, 0.0, 0.0], [0.6, 0.6, h]],
        h / 10.0,
        10.0,
        "[solver.viscosity]\nalpha = 0.1\n",
    );
    let p = common::scene(&text);
    let cfg = p.scene.solver.clone();
    let mut s = Solver::new(&cfg, p.generated);
    for _ in 0..4000 {
        s.step(f64::INFINITY);
    }
    let st = s.particles();
    let fluid: Vec<usize> = (0..st.len())
        .filter(|&i| st.kind[i] == Kind::Fluid)
        .collect();
    let vmax = fluid.iter().map(|&i| st.vel[i].norm()).fold(0.0, f64::max);
    let scale = (9.81 * h).sqrt();
    println!(
        "t = {:.3} s, max |v| = {vmax:.4e} m/s = {:.3}% of sqrt(gH)",
        s.state().time,
        100.0 * vmax / scale
    );
    let two_h = 2.0 * 1.3 * h / 10.0;
    let away = |q: &runup_state::Vec3| {
        q.x > two_h && q.x < 0.6 - two_h && q.y > two_h && q.y < 0.6 - two_h
    };
    let bed_layer: Vec<f64> = (0..st.len())
        .filter(|&i| {
            st.kind[i] == Kind::Boundary
                && (st.pos[i].z + 0.5 * h / 10.0).abs() < 1e-9
                && away(&st.pos[i])
        })
        .map(|i| st.pressure[i])
        .collect();
    let wall = bed_layer.iter().sum::<f64>() / bed_layer.len() as f64;
    let inner: Vec<usize> = fluid
        .iter()
        .copied()
        .filter(|&i| away(&st.pos[i]) && st.pos[i].z > two_h && st.pos[i].z < h - two_h)
        .collect();
    // Least-squares line P = a + b z over the inner fluid.
    let fluid_all = fluid.clone();
    let fluid = inner;
    let n = fluid.len() as f64;
    let (sz, sp) = fluid.iter().fold((0.0, 0.0), |(a, b), &i| {
        (a + st.pos[i].z, b + st.pressure[i])
    });
    let (mz, mp) = (sz / n, sp / n);
    let (szz, szp) = fluid.iter().fold((0.0, 0.0), |(a, b), &i| {
        let dz = st.pos[i].z - mz;
        (a + dz * dz, b + dz * (st.pressure[i] - mp))
    });
    let slope = szp / szz;
    let bed = mp - slope * mz;
    let exact = 1000.0 * 9.81 * h;
    println!(
        "bed pressure: wall particles {wall:.1} Pa, fluid fit {bed:.1} Pa, exact {exact:.1} Pa; \
         slope {slope:.1} vs {:.1}",
        -1000.0 * 9.81
    );
    // The top layer of bed particles lies dp/2 below the bed.
    let at_wall = 1000.0 * 9.81 * (h + 0.5 * h / 10.0);
    assert!(
        (wall - at_wall).abs() < 0.05 * at_wall,
        "wall pressure {wall} vs {at_wall}"
    );
    assert!(
        (bed - exact).abs() < 0.05 * exact,
        "bed pressure {bed} vs {exact}"
    );
    assert!(
        (slope + 1000.0 * 9.81).abs() < 0.05 * 1000.0 * 9.81,
        "slope {slope}"
    );
    for &i in &fluid_all {
        let q = st.pos[i];
        assert!(
            q.x > 0.0 && q.x < 0.6 && q.y > 0.0 && q.y < 0.6 && q.z > 0.0,
            "particle {} at {q:?} crossed a wall",
            st.id[i]
        );
    }
    common::assert_losses(&s, 0, "still water"); // measured: 0
    assert!(
        vmax < 0.01 * scale,
        "max |v| = {vmax} ≥ 1% of sqrt(gH) = {}",
        0.01 * scale
    );
}
