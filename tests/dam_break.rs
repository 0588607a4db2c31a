//! Dam break (column of width a, height 2a) against Martin & Moyce (1952).

mod common;

use runup_solver::Solver;
use runup_state::Kind;

/// Martin & Moyce (1952), surge front of a column with height H = 2W: (t·sqrt(g/H), x/W).
/// 10-point digitisation by the TrixiParticles.jl authors (MIT), as in
/// `../shared/data/dam_break/martin_moyce_1952_surge_front.csv`.
const MARTIN_MOYCE: [(f64, f64); 10] = [
    (0.43012, 1.10782),
    (0.61418, 1.218),
    (0.79556, 1.43732),
    (0.97016, 1.67128),
    (1.13698, 1.89286),
    (1.29153, 2.10882),
    (1.44156, 2.33378),
    (1.62065, 2.56436),
    (1.75728, 2.78708),
    (1.92861, 3.00078),
];

/// A 3D slab (4 dp wide between side walls), a = 0.1 m, dp = a/16.
///
/// Bounds, and why:
/// - the mean front speed between the first and last measured instants is within 20% of
///   Martin & Moyce's. Their column was released by lifting a gate, which delays the start;
///   SPH releases the column at once, so its front leads by a roughly constant offset (measured
///   here: +0.15 W at T = 0.43, +0.46 W at T = 1.93) and the speed is what the physics sets.
/// - the RMS of (x_SPH − x_exp)/W over the 10 instants is below 0.5 W (measured 0.40 W at
///   dp = a/16; this catches a wrong front speed, a stuck column or a blow-up).
/// - energy: kinetic + potential energy never exceeds its initial value by more than 1% of
///   m g a. The only store that could feed it is the column's initial elastic energy, which is
///   ~(ΔP/ρ c_s)² smaller than that scale, so no energy may be injected.
#[test]
fn surge_front_matches_martin_moyce_and_energy_does_not_rise() {
    let a = 0.1;
    let dp = a / 16.0;
    let text = common::tank(
        [5.0 * a, 4.0 * dp, 3.0 * a],
        [[0.0, 0.0, 0.0], [a, 4.0 * dp, 2.0 * a]],
        dp,
        10.0,
        "[solver.viscosity]\nalpha = 0.02\n",
    );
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
    let scale = (9.81 / (2.0 * a)).sqrt();
    let mut sq = 0.0;
    let mut fronts = Vec::new();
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
        println!(
            "T = {tn:.3}: front {:.3} W, Martin & Moyce {xn:.3} W",
            front / a
        );
        sq += (front / a - xn).powi(2);
        fronts.push(front / a);
    }
    let rms = (sq / MARTIN_MOYCE.len() as f64).sqrt();
    println!(
        "RMS front error {rms:.3} W; energy {:.4e} → {:.4e} J",
        e0,
        energy(&s)
    );
    let (first, last) = (MARTIN_MOYCE[0], MARTIN_MOYCE[9]);
    let exp_speed = (last.1 - first.1) / (last.0 - first.0);
    let sph_speed = (fronts[9] - fronts[0]) / (last.0 - first.0);
    println!("front speed {sph_speed:.3} vs Martin & Moyce {exp_speed:.3} (W per unit T)");
    assert!(
        (sph_speed - exp_speed).abs() < 0.2 * exp_speed,
        "front speed {sph_speed} vs {exp_speed}"
    );
    assert!(rms < 0.5, "RMS front error {rms} W");
    assert_eq!(s.state().lost, 0);
}
