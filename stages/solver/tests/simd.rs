//! `solver.simd` is read per solver: solvers with different settings step side by side in
//! one process, each on its own copy of the pair passes, and reach bitwise the same state.

use runup_solver::{PairPrecision, Simd, Solver, SolverConfig};
use runup_state::{Domain, Generated, Kind, Particles, Vec3};
use runup_testkit as common;

/// A block of water on a floor of boundary particles: 8 × 4 × 8 fluid over a 14 × 8 floor,
/// falling and spreading.
fn block() -> Generated {
    let dp = 0.02;
    let mut p = Particles::default();
    for i in 0..14 {
        for j in 0..8 {
            let x = Vec3::new(i as f64 - 3.0, j as f64 - 2.0, -1.0) * dp;
            p.push(
                Kind::Boundary,
                x,
                Vec3::zeros(),
                1000.0,
                1000.0 * dp.powi(3),
            );
        }
    }
    for i in 0..8 {
        for j in 0..4 {
            for k in 0..8 {
                let x = Vec3::new(i as f64, j as f64, k as f64) * dp;
                p.push(Kind::Fluid, x, Vec3::zeros(), 1000.0, 1000.0 * dp.powi(3));
            }
        }
    }
    Generated {
        particles: p,
        domain: Domain {
            min: Vec3::new(-0.2, -0.2, -0.1),
            max: Vec3::new(0.4, 0.3, 0.4),
        },
        fluid_spacing: dp,
        boundary_spacing: dp,
        repulsion_radius: dp,
        rho0: 1000.0,
        water_depth: 8.0 * dp,
        dimensions: 3,
        wavemaker: None,
        report: Default::default(),
    }
}

/// `auto`, `avx2` and `portable` solvers built together and stepped in turn give the same
/// state hash after every step, in the f64 passes and in the f32 lanes; each reports the
/// copy its setting allows on this CPU.
#[test]
fn solvers_with_different_simd_settings_step_side_by_side_to_the_same_bits() {
    for precision in [PairPrecision::F64, PairPrecision::F32] {
        let mut solvers: Vec<Solver> = [Simd::Auto, Simd::Avx2, Simd::Portable]
            .into_iter()
            .map(|simd| {
                let cfg = SolverConfig {
                    pair_precision: precision,
                    simd,
                    ..SolverConfig::default()
                };
                cfg.validate().unwrap();
                Solver::new(&cfg, block())
            })
            .collect();
        assert_eq!(solvers[2].pair_copy(), "portable (baseline)");
        assert!(
            !solvers[1].pair_copy().contains("AVX-512"),
            "{}",
            solvers[1].pair_copy()
        );
        let start = solvers[0].particles().state_hash();
        for step in 0..20 {
            for s in &mut solvers {
                s.step(f64::INFINITY);
            }
            let hashes: Vec<u64> = solvers.iter().map(|s| s.particles().state_hash()).collect();
            assert!(
                hashes.iter().all(|&h| h == hashes[0]),
                "{precision:?}, step {step}: {hashes:x?} ({:?})",
                solvers.iter().map(Solver::pair_copy).collect::<Vec<_>>()
            );
        }
        assert_ne!(
            solvers[0].particles().state_hash(),
            start,
            "the block moved"
        );
        assert!(solvers[0].state().time > 0.0);
        for s in &solvers {
            common::assert_losses(s, 0, "simd block"); // measured: 0
        }
    }
}

/// `avx512` runs the AVX-512 copy where the CPU has it and is refused by key elsewhere,
/// both by `validate` and at construction.
#[test]
fn avx512_runs_or_is_refused_by_key() {
    let cfg = SolverConfig {
        pair_precision: PairPrecision::F32,
        simd: Simd::Avx512,
        ..SolverConfig::default()
    };
    match cfg.validate() {
        Ok(()) => {
            assert_eq!(
                Solver::new(&cfg, block()).pair_copy(),
                "AVX-512 (x86-64-v4)"
            );
            assert_eq!(
                runup_solver::pair_copy(&cfg).unwrap(),
                "AVX-512 (x86-64-v4)"
            );
        }
        Err(e) => {
            assert!(e.starts_with("solver.simd = \"avx512\""), "{e}");
            let built = Solver::new_on(&cfg, block(), Box::new(runup_solver::SingleRank));
            assert_eq!(built.err(), Some(e));
        }
    }
}
