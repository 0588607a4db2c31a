//! Case 8: precision at scale — the same scene ~10⁶ m from the origin gives the same result.

use crate::helpers;
use runup_solver::Solver;
use runup_state::Vec3;
use std::collections::HashMap;

/// A dam break (column H × 2H, H = 0.2 m, dp = H/12) in a tank 4H long, run to
/// t·sqrt(g/H) = `tn` at the origin and translated by `offset`: the largest difference of a
/// particle's position (relative to the offset) / dp, and the relative difference of the KE;
/// and the same two for a control: the scene at the origin with each fluid particle moved by
/// `nudge` \[m\] (± along x and z, by id), the rounding an f64 position has at the offset.
fn compare(dim: u8, offset: Vec3, tn: f64, nudge: f64) -> ((f64, f64), (f64, f64)) {
    let hh = 0.2;
    let dp = hh / 12.0;
    let run = |off: Vec3, nudge: f64| {
        let mut p = helpers::tank(
            dim,
            [4.0 * hh, 4.0 * dp, 3.0 * hh],
            [[0.0, 0.0, 0.0], [hh, 4.0 * dp, 2.0 * hh]],
            dp,
            "[solver.viscosity]\nalpha = 0.02\n",
        );
        let g = &mut p.generated;
        for i in 0..g.particles.len() {
            g.particles.pos[i] += off;
            if g.particles.kind[i] == runup_state::Kind::Fluid {
                let sx = if g.particles.id[i].is_multiple_of(2) {
                    1.0
                } else {
                    -1.0
                };
                let sz = if g.particles.id[i].is_multiple_of(3) {
                    1.0
                } else {
                    -1.0
                };
                g.particles.pos[i] += Vec3::new(sx * nudge, 0.0, sz * nudge);
            }
        }
        g.domain.min += off;
        g.domain.max += off;
        let mut s = Solver::new(&p.scene.solver, p.generated);
        helpers::run_to(&mut s, tn / (9.81 / hh).sqrt(), |_| {});
        // The loss budget: 2 in 2D to T = 6 (measured 2, at the origin, the offset and the
        // control alike: the splash of the impact over the wall), else 0 (measured 0).
        let budget = if dim == 2 && tn > 2.0 { 2 } else { 0 };
        crate::common::assert_losses(&s, budget, &format!("far from the origin, {dim}D T = {tn}"));
        let q = s.particles();
        let pos: HashMap<u32, Vec3> = helpers::fluid(q)
            .iter()
            .map(|&i| (q.id[i], q.pos[i] - off))
            .collect();
        (pos, helpers::mechanical(q, 9.81).0, s.state().step)
    };
    let (a, ka, na) = run(Vec3::zeros(), 0.0);
    let diff = |(b, kb, nb): (HashMap<u32, Vec3>, f64, u64), what: &str| {
        assert_eq!(a.len(), b.len(), "{dim}D: particle counts differ");
        let worst = a
            .iter()
            .map(|(id, x)| (b[id] - x).norm() / dp)
            .fold(0.0, f64::max);
        let dk = (kb - ka).abs() / ka;
        println!(
            "precision {dim}D {what} to T = {tn}: steps {na} vs {nb}, worst position \
             difference {worst:.3e} dp, KE difference {dk:.3e}"
        );
        (worst, dk)
    };
    let far = diff(run(offset, 0.0), &format!("offset {offset:?}"));
    let control = diff(
        run(Vec3::zeros(), nudge),
        &format!("control nudged {nudge:e} m"),
    );
    (far, control)
}

/// Bounds, 2D offset (10⁶, 0, 10⁶) m and 3D (10⁶, 10⁶, 10⁶) m (a 4-dp slab). At 10⁶ m an
/// f64 position carries 1.16e-10 m of rounding (7e-9 dp), and the flow amplifies any such
/// difference: the control (the scene at the origin, each particle nudged by 1.16e-10 m)
/// shows how much. The offset must cost no more than that resolution does:
/// - to t·sqrt(g/H) = 1.5 (the column slumping, before the surge meets the wall): every
///   particle within 1e-3 dp of its position at the origin (f32 positions, or an absolute
///   coordinate squared somewhere, would be off by dp or more), and the worst difference no
///   more than 100× the control's: the offset rounds every step's drift, the control is
///   nudged once (measured 5.5e-5 dp, 12× the control, in 2D);
/// - to T = 6 (through the impact, where neighbouring trajectories diverge and single
///   particles end up over 10 dp apart even in the control): the fluid KE within 10%
///   (measured 4.8%; the control, nudged once by one rounding, 2.2%: chaos, not precision).
#[test]
fn a_scene_far_from_the_origin_gives_the_same_result() {
    // The spacing of f64 values at 10⁶ (2¹⁹ ≤ 10⁶ < 2²⁰).
    let ulp = 2f64.powi(19 - 52);
    let (far, control) = compare(2, Vec3::new(1e6, 0.0, 1e6), 1.5, ulp);
    assert!(far.0 < 1e-3, "2D: positions differ by {} dp", far.0);
    assert!(
        far.0 < 100.0 * control.0,
        "2D: {} dp vs control {} dp",
        far.0,
        control.0
    );
    let (far, _) = compare(2, Vec3::new(1e6, 0.0, 1e6), 6.0, ulp);
    assert!(far.1 < 0.10, "2D: KE differs by {}", far.1);
    let (far, control) = compare(3, Vec3::new(1e6, 1e6, 1e6), 1.5, ulp);
    assert!(far.0 < 1e-3, "3D: positions differ by {} dp", far.0);
    assert!(
        far.0 < 100.0 * control.0,
        "3D: {} dp vs control {} dp",
        far.0,
        control.0
    );
}
