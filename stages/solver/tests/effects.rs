//! Each effect a scene may name shows its physics (issue #6). 2D cases keep them cheap. Each is
//! measured against the paper's model (`solver.preset = "debroux2001"`), which adds nothing.

use runup_testkit as common;

use common::MARTIN_MOYCE;
use runup_solver::Solver;
use runup_state::Kind;

fn fluid(s: &Solver) -> Vec<usize> {
    let q = s.particles();
    (0..q.len()).filter(|&i| q.kind[i] == Kind::Fluid).collect()
}

/// The leading edge as a quantile: the x that a fraction `q` of the fluid particles lies
/// behind (1.0 is the tip). The same quantile measures a 2D flume and a 3D slab alike.
fn front(s: &Solver, q: f64) -> f64 {
    let p = s.particles();
    let mut x: Vec<f64> = fluid(s).iter().map(|&i| p.pos[i].x).collect();
    x.sort_by(f64::total_cmp);
    x[((x.len() - 1) as f64 * q).round() as usize]
}

/// Dam break (column a × 2a, a = 0.1 m) in a tank 6a long: the surge front's relative error
/// against Martin & Moyce at each measured instant. `dim` 2 (a flume in x–z) or 3 (a slab
/// `width` wide between side walls).
/// Also returns the 99th-percentile front / a at the same instants.
fn dam_break_errors(dim: u8, dp: f64, width: f64, solver: &str) -> (Vec<f64>, Vec<f64>) {
    let a = 0.1;
    let text = common::tank(
        [6.0 * a, width, 3.0 * a],
        [[0.0, 0.0, 0.0], [a, width, 2.0 * a]],
        dp,
        10.0,
        &format!("{solver}\n"),
    )
    .replace(
        "setup = \"tank\"",
        &format!("setup = \"tank\"\ndimensions = {dim}"),
    );
    let p = common::paper_scene(&text);
    let cfg = p.scene.solver.clone();
    let mut s = Solver::new(&cfg, p.generated);
    let scale = (2.0 * 9.81 / a).sqrt();
    let (mut errors, mut q99) = (Vec::new(), Vec::new());
    for &(tn, xn) in &MARTIN_MOYCE {
        let t = tn / scale;
        while s.state().time < t {
            s.step(t);
        }
        errors.push((front(&s, 1.0) / a - xn) / xn);
        q99.push(front(&s, 0.99) / a);
    }
    common::assert_losses(&s, 0, &format!("{dim}D {solver} dam break")); // measured: 0
    println!(
        "{dim}D dp = a/{:.0}, {solver:?}: front errors {:?}",
        a / dp,
        errors
            .iter()
            .map(|e| format!("{:+.1}%", 100.0 * e))
            .collect::<Vec<_>>()
    );
    println!("  99% front / a: {q99:.3?}");
    (errors, q99)
}

fn rms(e: &[f64]) -> f64 {
    (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt()
}

/// Wendland C2 and the cubic spline both pass the dam-break front check of
/// `stages/solver/tests/dam_break.rs` (each point within 20%, RMS below 15%), here in 2D at dp = a/32.
#[test]
fn wendland_and_cubic_spline_both_pass_the_dam_break() {
    for kernel in ["cubic_spline", "wendland_c2"] {
        let (e, _) = dam_break_errors(
            2,
            0.1 / 32.0,
            0.1,
            &format!("[solver]\nkernel = \"{kernel}\"\n[solver.viscosity]\nalpha = 0.02"),
        );
        assert!(e.iter().all(|x| x.abs() < 0.20), "{kernel}: {e:?}");
        assert!(rms(&e) < 0.15, "{kernel}: RMS {}", rms(&e));
    }
}

/// A 2D flume and a thin 3D slab (4 dp between side walls, dp = a/16, the same μ) give the
/// same dam-break front: the 99th-percentile front (the tip is a single particle, and a slab
/// has four rows of them) agrees within 10% at every measured instant. Measured: the slab
/// runs 4–7% ahead of the flume (1.242 vs 1.176 a at T = 0.83, 5.237 vs 5.017 a at T = 4.03).
#[test]
fn two_d_and_thin_three_d_slab_agree() {
    let dp = 0.1 / 16.0;
    // The same μ in both: alpha maps to μ = ρ0 α h c_s/(2(d+2)), so 2D takes 0.8× the α.
    let (_, f2) = dam_break_errors(2, dp, 4.0 * dp, "[solver.viscosity]\nalpha = 0.016");
    let (_, f3) = dam_break_errors(3, dp, 4.0 * dp, "[solver.viscosity]\nalpha = 0.02");
    for (a, b) in f2.iter().zip(&f3) {
        assert!((a - b).abs() < 0.10 * a, "2D {a:.3} a vs 3D {b:.3} a");
    }
}

/// A 2D tank scene from TOML pieces, `dimensions = 2`.
fn scene_2d(size: [f64; 2], water: [f64; 2], dp: f64, extra: &str) -> runup_scene::Prepared {
    let text = common::tank(
        [size[0], 0.1, size[1]],
        [[0.0, 0.0, 0.0], [water[0], 0.1, water[1]]],
        dp,
        10.0,
        extra,
    )
    .replace("setup = \"tank\"", "setup = \"tank\"\ndimensions = 2");
    common::paper_scene(&text)
}

/// A decaying shear wave in a free 2D block of fluid (no walls, no gravity):
/// u = U cos(πz/L_z) along x, zero shear stress at the free top and bottom, decays as
/// exp(−νπ²t/L_z²). The mode amplitude A(t) = Σ u_i cos(πz_i/L_z)/Σ cos² over the particles
/// in the middle half of the block in x (away from its free ends) gives the fitted ν.
/// L_z = 1 m, dp = L_z/40, ν = 0.01 m²/s, t = 1 s (A falls to ~91%). Each viscosity model's
/// fitted ν must be within 20% of the ν it is given: Cleary (ξ = 4 in 2D) and laminar with
/// μ = ρ0ν (measured −11% and −0.1%). Artificial viscosity with α = 8ν/(h c_s)
/// (ν = αhc_s/(2(d+2)) holds when every pair is damped) acts on approaching pairs only, and
/// in a shear half the pairs approach: its fitted ν must lie in [0.3, 0.6]·ν (measured 0.43ν
/// at ν = 0.01 and 0.44ν at 0.05). The 20% covers the kernel truncation at the free surfaces.
#[test]
fn viscosity_models_decay_a_shear_wave_at_their_rate() {
    use runup_state::{Domain, Generated};
    use runup_state::{Particles, Vec3};
    let (lx, lz, dp, nu, u0) = (3.0, 1.0, 1.0 / 40.0, 0.01, 0.01);
    let h = 1.3 * dp;
    let c = 1.0; // characteristic_velocity 0.1 m/s × factor 10
    let pi = std::f64::consts::PI;
    for (model, viscosity, bound) in [
        ("cleary", format!("mu = {}", 1000.0 * nu), (0.8, 1.2)),
        ("laminar", format!("mu = {}", 1000.0 * nu), (0.8, 1.2)),
        (
            "artificial",
            format!("alpha = {}", 8.0 * nu / (h * c)),
            (0.3, 0.6),
        ),
    ] {
        let cfg: runup_solver::SolverConfig = toml::from_str(&format!(
            "gravity = 0.0\ncharacteristic_velocity = 0.1\n\
             [viscosity]\nmodel = \"{model}\"\n{viscosity}\n"
        ))
        .unwrap();
        let mut p = Particles::default();
        let (nx, nz) = ((lx / dp) as usize, (lz / dp) as usize);
        for i in 0..nx {
            for k in 0..nz {
                let x = Vec3::new((i as f64 + 0.5) * dp, 0.0, (k as f64 + 0.5) * dp);
                let v = Vec3::new(u0 * (pi * x.z / lz).cos(), 0.0, 0.0);
                p.push(Kind::Fluid, x, v, 1000.0, 1000.0 * dp * dp);
            }
        }
        let gen = Generated {
            particles: p,
            domain: Domain {
                min: Vec3::new(-1.0, -0.5 * dp, -1.0),
                max: Vec3::new(lx + 1.0, 0.5 * dp, lz + 1.0),
            },
            fluid_spacing: dp,
            boundary_spacing: dp,
            repulsion_radius: dp,
            rho0: 1000.0,
            water_depth: lz,
            wavemaker: None,
            report: Default::default(),
            dimensions: 2,
        };
        let mut s = Solver::new(&cfg, gen);
        let amplitude = |s: &Solver| {
            let q = s.particles();
            let (mut num, mut den) = (0.0, 0.0);
            for i in fluid(s) {
                let x = q.pos[i];
                if x.x > 0.25 * lx && x.x < 0.75 * lx {
                    let m = (pi * x.z / lz).cos();
                    num += q.vel[i].x * m;
                    den += m * m;
                }
            }
            num / den
        };
        let a0 = amplitude(&s);
        let t_end = 1.0;
        while s.state().time < t_end {
            s.step(t_end);
        }
        let a1 = amplitude(&s);
        common::assert_losses(&s, 0, &format!("shear wave {model}")); // measured: 0
        let fitted = -(a1 / a0).ln() * lz * lz / (pi * pi * t_end);
        println!(
            "{model}: A {a0:.4e} → {a1:.4e} m/s in {t_end} s; fitted ν = {fitted:.5} m²/s \
             (given {nu}), {} steps",
            s.state().step
        );
        assert!(
            fitted > bound.0 * nu && fitted < bound.1 * nu,
            "{model}: fitted ν = {fitted} vs {nu}"
        );
    }
}

/// Still water in a 2D tank (H = 0.5 m, dp = H/25, 1 s ≈ 60 sound crossings of the depth)
/// for each boundary model and density diffusion: every model keeps the fluid inside the
/// walls and at rest (max |v| < 2% of sqrt(gH)), with a hydrostatic slope within 5%; δ-SPH
/// (Molteni) and Fourtakas cut the pressure noise — the RMS of P − P_fit(z) over the inner
/// fluid — to variances below 0.3× (Molteni) and 0.05× (Fourtakas) of no diffusion.
#[test]
fn boundary_models_hold_still_water_and_diffusion_removes_pressure_noise() {
    let (lx, hw, dp) = (1.0, 0.5, 0.02);
    let run = |extra: &str| -> (f64, f64, f64) {
        let p = scene_2d(
            [lx, 0.8],
            [lx, hw],
            dp,
            &format!("[solver.viscosity]\nalpha = 0.02\n{extra}"),
        );
        let mut s = Solver::new(&p.scene.solver, p.generated);
        while s.state().time < 1.0 {
            s.step(1.0);
        }
        let q = s.particles();
        let f = fluid(&s);
        for &i in &f {
            let x = q.pos[i];
            assert!(
                x.x > 0.0 && x.x < lx && x.z > 0.0,
                "{extra}: particle at {x:?} crossed a wall"
            );
        }
        common::assert_losses(&s, 0, &format!("still water {extra}")); // measured: 0
        let vmax = f.iter().map(|&i| q.vel[i].norm()).fold(0.0, f64::max);
        let two_h = 2.6 * dp;
        let inner: Vec<usize> = f
            .iter()
            .copied()
            .filter(|&i| {
                let x = q.pos[i];
                x.x > two_h && x.x < lx - two_h && x.z > two_h && x.z < hw - two_h
            })
            .collect();
        let n = inner.len() as f64;
        let (mz, mp) = inner.iter().fold((0.0, 0.0), |(a, b), &i| {
            (a + q.pos[i].z / n, b + q.pressure[i] / n)
        });
        let (szz, szp) = inner.iter().fold((0.0, 0.0), |(a, b), &i| {
            let dz = q.pos[i].z - mz;
            (a + dz * dz, b + dz * (q.pressure[i] - mp))
        });
        let slope = szp / szz;
        let noise = (inner
            .iter()
            .map(|&i| (q.pressure[i] - mp - slope * (q.pos[i].z - mz)).powi(2))
            .sum::<f64>()
            / n)
            .sqrt();
        println!(
            "{extra:?}: max|v| = {vmax:.3e} m/s, slope {slope:.1} Pa/m, noise {noise:.2} Pa \
             ({:.3}% of ρgH)",
            100.0 * noise / (1000.0 * 9.81 * hw)
        );
        (vmax, slope, noise)
    };
    let scale = (9.81 * hw).sqrt();
    let cases = [
        (
            "[solver.boundary]\nmodel = \"dynamic_repulsive\"",
            0.02,
            0.05,
        ),
        ("[solver.boundary]\nmodel = \"dynamic\"", 0.02, 0.05),
        // Monaghan's repulsive particles take no part in the SPH sums: the fluid next to a
        // wall misses part of its support, and the pressure field is rougher there.
        ("[solver.boundary]\nmodel = \"repulsive\"", 0.05, 0.15),
        (
            "[solver.density_diffusion]\nmodel = \"molteni\"",
            0.02,
            0.05,
        ),
        (
            "[solver.density_diffusion]\nmodel = \"fourtakas\"",
            0.02,
            0.05,
        ),
    ];
    let results: Vec<_> = cases.iter().map(|(extra, _, _)| run(extra)).collect();
    let mut noise = Vec::new();
    for ((extra, vb, sb), (vmax, slope, n)) in cases.iter().zip(results) {
        assert!(vmax < vb * scale, "{extra}: max |v| {vmax}");
        assert!(
            (slope + 9810.0).abs() < sb * 9810.0,
            "{extra}: slope {slope}"
        );
        noise.push(n);
    }
    // Measured: 17.6 Pa without diffusion, 7.9 Pa with Molteni (variance ×0.20), 2.2 Pa with
    // Fourtakas (×0.015), which also keeps the slope exact.
    let var = |k: usize| (noise[k] / noise[0]).powi(2);
    assert!(var(3) < 0.3, "Molteni: pressure variance ×{}", var(3));
    assert!(var(4) < 0.05, "Fourtakas: pressure variance ×{}", var(4));
}

/// XSPH moves particles with a smoothed velocity but conserves momentum: in a free block
/// (no gravity) with a uniform drift plus a random-looking per-particle velocity, one step
/// with ε = 0.5 moves the centre of mass exactly as one without XSPH would (to 1e-12 m),
/// while the spread of the particles' transport velocities Δx/dt about the drift falls below
/// 0.8× their velocity spread (measured 0.716: the smoothing) — and equals it without XSPH.
#[test]
fn xsph_smooths_transport_and_conserves_momentum() {
    use runup_state::{Domain, Generated};
    use runup_state::{Particles, Vec3};
    let dp = 0.02;
    let make = || {
        let mut p = Particles::default();
        for i in 0..30 {
            for k in 0..30 {
                let x = Vec3::new(i as f64 * dp, 0.0, k as f64 * dp);
                let n = ((i * 7919 + k * 104729) % 1000) as f64 / 1000.0 - 0.5;
                let m = ((i * 15485863 + k * 32452843) % 1000) as f64 / 1000.0 - 0.5;
                p.push(
                    Kind::Fluid,
                    x,
                    Vec3::new(1.0 + 0.1 * n, 0.0, 0.1 * m),
                    1000.0,
                    0.4,
                );
            }
        }
        Generated {
            particles: p,
            domain: Domain {
                min: Vec3::new(-5.0, -0.01, -5.0),
                max: Vec3::new(5.0, 0.01, 5.0),
            },
            fluid_spacing: dp,
            boundary_spacing: dp,
            repulsion_radius: dp,
            rho0: 1000.0,
            water_depth: 0.6,
            wavemaker: None,
            report: Default::default(),
            dimensions: 2,
        }
    };
    let run = |xsph: bool| {
        let text = format!(
            "gravity = 0.0\ncharacteristic_velocity = 2.0\n[viscosity]\nmu = 0.0\n{}",
            if xsph { "[xsph]\nepsilon = 0.5\n" } else { "" }
        );
        let cfg: runup_solver::SolverConfig = toml::from_str(&text).unwrap();
        let mut s = Solver::new(&cfg, make());
        let before = s.particles().clone();
        let dt = s.step(f64::INFINITY).dt;
        common::assert_losses(&s, 0, "xsph block"); // measured: 0
        let after = s.particles();
        let n = before.len() as f64;
        let com = |q: &Particles| q.pos.iter().sum::<Vec3>() / n;
        let spread = |v: &dyn Fn(usize) -> Vec3| {
            let mean = (0..before.len()).map(v).sum::<Vec3>() / n;
            ((0..before.len())
                .map(|i| (v(i) - mean).norm_squared())
                .sum::<f64>()
                / n)
                .sqrt()
        };
        let transport = spread(&|i| (after.pos[i] - before.pos[i]) / dt);
        let velocity = spread(&|i| before.vel[i]);
        (com(after) - com(&before), transport / velocity)
    };
    let (d0, r0) = run(false);
    let (d1, r1) = run(true);
    println!("COM shift {d0:?} vs {d1:?}; transport/velocity spread {r0:.3} → {r1:.3}");
    assert!((d0 - d1).norm() < 1e-12, "XSPH moved the centre of mass");
    assert!(
        (r0 - 1.0).abs() < 0.05,
        "without XSPH particles move with their velocity"
    );
    assert!(r1 < 0.8, "XSPH smoothing: spread ratio {r1}");
}

/// Particle shifting keeps the particle distribution regular through a violent flow: after
/// a 2D dam break runs to T = t·sqrt(2g/a) = 4 (the front near x = 5a), the coefficient of
/// variation of each fluid particle's nearest-neighbour distance (interior particles, ∇·r
/// not needed: those with at least 6 neighbours within 1.5 dp) is lower with shifting (A = 2)
/// than without by at least 15% (measured 0.310 → 0.232), and the closest pair stays apart:
/// above 0.1 dp and 5× the closest pair without shifting (measured 0.009 dp → 0.150 dp: the
/// cubic spline lets pairs clump in the splash; shifting prevents it).
#[test]
fn shifting_keeps_particles_regular() {
    let a = 0.1;
    let dp = a / 20.0;
    let run = |extra: &str| {
        let p = scene_2d(
            [6.0 * a, 3.0 * a],
            [a, 2.0 * a],
            dp,
            &format!("[solver.viscosity]\nalpha = 0.02\n{extra}"),
        );
        let mut s = Solver::new(&p.scene.solver, p.generated);
        let t = 4.0 / (2.0 * 9.81 / a).sqrt();
        while s.state().time < t {
            s.step(t);
        }
        common::assert_losses(&s, 0, &format!("shifting dam break {extra:?}")); // measured: 0
        let q = s.particles();
        let f = fluid(&s);
        let mut nn = Vec::new();
        for &i in &f {
            let mut best = f64::MAX;
            let mut close = 0;
            for &j in &f {
                if i != j {
                    let d = (q.pos[i] - q.pos[j]).norm();
                    best = best.min(d);
                    if d < 1.5 * dp {
                        close += 1;
                    }
                }
            }
            if close >= 6 {
                nn.push(best / dp);
            }
        }
        let n = nn.len() as f64;
        let mean = nn.iter().sum::<f64>() / n;
        let cv = (nn.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / n).sqrt() / mean;
        let min = nn.iter().copied().fold(f64::MAX, f64::min);
        println!(
            "{extra:?}: {} interior particles, nearest-neighbour CV {cv:.3}, min {min:.3} dp",
            nn.len()
        );
        (cv, min)
    };
    let (cv0, min0) = run("");
    let (cv1, min1) = run("[solver.shifting]\ncoefficient = 2.0");
    assert!(cv1 < 0.85 * cv0, "shifting: CV {cv1} vs {cv0}");
    assert!(
        min1 > 0.1 && min1 > 5.0 * min0,
        "shifting: closest pair {min1} dp vs {min0} dp"
    );
}
