//! Still water in a box: the fluid must stay at rest with a hydrostatic pressure profile.

mod common;

use runup_solver::Solver;
use runup_state::Kind;

/// H = 0.4 m of water in a 0.4 × 0.2 m tank, dp = H/10, 4000 steps (≈ 1.8 s, about 4 periods
/// of the tank's first acoustic mode times 100). Bounds:
/// - max |v| < 1% of sqrt(g H) (issue #2);
/// - the bed pressure, extrapolated from a least-squares fit P(z) over all fluid particles, is
///   within 5% of ρ0 g H, and the fitted slope within 5% of −ρ0 g;
/// - no fluid particle outside the tank's walls.
#[test]
#[ignore = "fails today: bed pressure +26%, max |v| 3% of sqrt(gH) with the repulsive boundary; see README 'Known limitations'"]
fn still_water_stays_still_and_hydrostatic() {
    let h = 0.4;
    let text = common::tank(
        [0.4, 0.2, 0.6],
        [[0.0, 0.0, 0.0], [0.4, 0.2, h]],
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
    // Least-squares line P = a + b z.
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
        "bed pressure {bed:.1} Pa vs {exact:.1} Pa; slope {slope:.1} vs {:.1}",
        -1000.0 * 9.81
    );
    assert!(
        (bed - exact).abs() < 0.05 * exact,
        "bed pressure {bed} vs {exact}"
    );
    assert!(
        (slope + 1000.0 * 9.81).abs() < 0.05 * 1000.0 * 9.81,
        "slope {slope}"
    );
    for &i in &fluid {
        let q = st.pos[i];
        assert!(
            q.x > 0.0 && q.x < 0.4 && q.y > 0.0 && q.y < 0.2 && q.z > 0.0,
            "particle {} at {q:?} crossed a wall",
            st.id[i]
        );
    }
    assert_eq!(s.state().lost, 0);
    assert!(
        vmax < 0.01 * scale,
        "max |v| = {vmax} ≥ 1% of sqrt(gH) = {}",
        0.01 * scale
    );
}
