//! The integrator conserves energy: a free block of fluid in zero gravity with a smooth
//! velocity field keeps kinetic + internal (Tait) energy constant.

use runup_solver::{EffectName, Integrator, Solver, SolverConfig, Tait};
use runup_state::{Domain, Generated, Kind, Particles, Vec3};
use runup_testkit as common;

/// 12³ particles, |v| ≈ 0.1 m/s, c_s = 10 m/s, inviscid, 1500 steps (≈ 2.9 s, ~40 acoustic
/// crossings of the block). Bound: |ΔE|/E0 < 1%. The scheme is a leapfrog in (x, ρ) against
/// v, so the error stays bounded; a predictor–corrector on (ρ, v) — the scheme this replaced —
/// grew energy ×40 over the same run.
#[test]
fn free_block_conserves_energy() {
    let cfg = SolverConfig {
        gravity: 0.0,
        characteristic_velocity: Some(1.0),
        ..SolverConfig::default()
    };
    let d = run(cfg);
    assert!(d.abs() < 0.01, "leapfrog: relative energy change {d}");
}

/// The same free block with the other integrators (two evaluations per step each). Measured:
/// |ΔE|/E0 = 4.6e-3 for both after 1500 steps at CFL 0.3; bound 2%. (Predicting with the
/// previous step's midpoint rates instead of fresh ones grew the energy ×800: the second
/// evaluation is what makes these schemes stable.)
#[test]
fn free_block_energy_with_each_integrator() {
    for integrator in [Integrator::Symplectic, Integrator::PredictorCorrector] {
        let cfg = SolverConfig {
            gravity: 0.0,
            characteristic_velocity: Some(1.0),
            integrator,
            ..SolverConfig::default()
        };
        let d = run(cfg);
        println!("{}: relative energy change {d:.3e}", integrator.name());
        assert!(
            d.abs() < 0.02,
            "{}: relative energy change {d}",
            integrator.name()
        );
    }
}

/// Runs the block for 1500 steps; returns (E − E0)/E0.
fn run(mut cfg: SolverConfig) -> f64 {
    cfg.viscosity.mu = 0.0;
    let dp = 0.05;
    let mut p = Particles::default();
    for i in 0..12 {
        for j in 0..12 {
            for k in 0..12 {
                let x = Vec3::new(i as f64, j as f64, k as f64) * dp;
                let v = Vec3::new((x.y * 7.0).sin(), (x.z * 5.0).cos(), (x.x * 3.0).sin()) * 0.1;
                p.push(Kind::Fluid, x, v, 1000.0, 1000.0 * dp.powi(3));
            }
        }
    }
    let gen = Generated {
        particles: p,
        domain: Domain {
            min: Vec3::repeat(-5.0),
            max: Vec3::repeat(5.0),
        },
        fluid_spacing: dp,
        boundary_spacing: dp,
        repulsion_radius: dp,
        rho0: 1000.0,
        water_depth: 1.0,
        dimensions: 3,
        wavemaker: None,
        report: Default::default(),
    };
    let mut s = Solver::new(&cfg, gen);
    let eos = Tait::new(1000.0, 7.0, s.derived().sound_speed);
    let energy = |s: &Solver| {
        let p = s.particles();
        (0..p.len())
            .map(|i| {
                // Internal energy per unit mass: ∫ P/ρ² dρ from ρ0 (midpoint rule).
                let n = 64;
                let dr = (p.rho[i] - 1000.0) / n as f64;
                let e: f64 = (0..n)
                    .map(|m| {
                        let r = 1000.0 + (m as f64 + 0.5) * dr;
                        eos.pressure(r) / (r * r) * dr
                    })
                    .sum();
                p.mass[i] * (0.5 * p.vel[i].norm_squared() + e)
            })
            .sum::<f64>()
    };
    let e0 = energy(&s);
    for _ in 0..1500 {
        s.step(f64::INFINITY);
    }
    let e1 = energy(&s);
    common::assert_losses(&s, 0, "free block"); // measured: 0
    println!(
        "E0 = {e0:.6e} J, E = {e1:.6e} J, relative change {:.3e}",
        (e1 - e0) / e0
    );
    (e1 - e0) / e0
}
