//! Dam break (column of width a, height 2a) against Martin & Moyce (1952).

use runup_testkit as common;

use runup_solver::Solver;
use runup_state::Kind;

use common::MARTIN_MOYCE;

/// The column's width a \[m\] and the spacing, a/16.
const A: f64 = 0.1;
const DP: f64 = A / 16.0;

/// The surge's scene: the column a × 4 dp × 2a in a tank 6a × 4 dp × 3a, to 10 s, with
/// `extra` appended.
fn surge(extra: &str) -> String {
    common::tank(
        [6.0 * A, 4.0 * DP, 3.0 * A],
        [[0.0, 0.0, 0.0], [A, 4.0 * DP, 2.0 * A]],
        DP,
        10.0,
        extra,
    )
}

/// A 3D slab (4 dp wide between side walls), a = 0.1 m, dp = a/16, in a tank 6a long.
///
/// Bounds, and why:
/// - at every measured instant the front (the largest x of any fluid particle) is within 20%
///   of Martin & Moyce, and the RMS of the relative error is below 15% (measured: a lead of
///   8–16%, RMS 12.8%, at dp = a/16). WCSPH is known to run ahead of this experiment: the
///   column here is released at once while theirs was freed by lifting a gate, and the walls
///   here are nearly free-slip. A wrong front speed (e.g. Ritter's 2·sqrt(gH), a lead of
///   >40% by T = 4) or a stuck column fails.
/// - energy: kinetic + potential energy never exceeds its initial value by more than 1% of
///   m g a. The only store that could feed it is the column's initial elastic energy, which is
///   ~(ΔP/ρ c_s)² smaller than that scale, so no energy may be injected.
#[test]
fn surge_front_matches_martin_moyce_and_energy_does_not_rise() {
    let a = A;
    let text = surge("[solver.viscosity]\nalpha = 0.02\n");
    let p = common::scene(&text);
    let cfg = p.scene.solver.clone();
    let mut s = Solver::new(&cfg, p.generated);
    let mass: f64 = {
        let q = s.particles();
        (0..q.len())
            .filter(|&i| q.kind[i] == Kind::Fluid)
            .map(|i| q.mass[i])
            .sum()
    };
    let energy = |s: &Solver| {
        let q = s.particles();
        (0..q.len())
            .filter(|&i| q.kind[i] == Kind::Fluid)
            .map(|i| q.mass[i] * (0.5 * q.vel[i].norm_squared() + 9.81 * q.pos[i].z))
            .sum::<f64>()
    };
    let e0 = energy(&s);
    let tol = 0.01 * mass * 9.81 * a;
    let scale = (2.0 * 9.81 / a).sqrt();
    let mut sq = 0.0;
    for &(tn, xn) in &MARTIN_MOYCE {
        let t = tn / scale;
        while s.state().time < t {
            s.step(t);
            let e = energy(&s);
            assert!(
                e <= e0 + tol,
                "energy rose: {e} > {e0} + {tol} at t = {}",
                s.state().time
            );
        }
        let q = s.particles();
        let front = (0..q.len())
            .filter(|&i| q.kind[i] == Kind::Fluid)
            .map(|i| q.pos[i].x)
            .fold(0.0, f64::max);
        let rel = (front / a - xn) / xn;
        println!(
            "T = {tn:.3}: front {:.3} a, Martin & Moyce {xn:.3} a ({:+.1}%)",
            front / a,
            100.0 * rel
        );
        assert!(
            rel.abs() < 0.20,
            "front {} a vs {xn} a at T = {tn}",
            front / a
        );
        sq += rel * rel;
    }
    let rms = (sq / MARTIN_MOYCE.len() as f64).sqrt();
    println!(
        "relative RMS front error {rms:.3}; energy {:.4e} → {:.4e} J",
        e0,
        energy(&s)
    );
    assert!(rms < 0.15, "relative RMS front error {rms}");
    common::assert_losses(&s, 0, "dam break"); // measured: 0
}

/// `particles.wall_layers = 2` at h = 1.3 dp (the default preset's walls): the third layer
/// of the full-support walls lies 2.5 dp below the face, within 2h = 2.6 dp only of fluid
/// closer than 0.1 dp to the face, so two layers give the same flow with a third fewer wall
/// particles. The surge above at each of Martin & Moyce's times: fronts within 0.005 a of the
/// full walls' (measured 2026-12-25 on the full-width column: 4.5e-5 m, 0.007 dp, apart at
/// 0.3 s).
#[test]
fn two_wall_layers_give_the_full_walls_flow_at_h_1_3() {
    let (a, dp) = (A, DP);
    let text = surge("");
    let scale = (2.0 * 9.81 / a).sqrt();
    let run = |layers: &str| {
        let text = text.replace(
            &format!("fluid_spacing = {dp}\n"),
            &format!("fluid_spacing = {dp}\n{layers}"),
        );
        let p = common::scene(&text);
        let walls = p.generated.particles.count(Kind::Boundary);
        let mut s = Solver::new(&p.scene.solver, p.generated);
        let fronts: Vec<f64> = MARTIN_MOYCE
            .iter()
            .map(|&(tn, _)| {
                while s.state().time < tn / scale {
                    s.step(tn / scale);
                }
                let q = s.particles();
                (0..q.len())
                    .filter(|&i| q.kind[i] == Kind::Fluid)
                    .map(|i| q.pos[i].x)
                    .fold(0.0, f64::max)
            })
            .collect();
        common::assert_losses(&s, 0, "wall layers"); // measured: 0
        (walls, fronts)
    };
    let (full_walls, full) = run("");
    let (thin_walls, thin) = run("wall_layers = 2\n");
    println!("walls {full_walls} → {thin_walls}; fronts [m] {full:.4?} → {thin:.4?}");
    assert!(
        (thin_walls as f64) < 0.7 * full_walls as f64,
        "{thin_walls} of {full_walls}"
    );
    for (f, t) in full.iter().zip(&thin) {
        assert!(f.is_finite() && t.is_finite());
        assert!((f - t).abs() < 0.005 * a, "fronts {f} and {t} m");
    }
}
