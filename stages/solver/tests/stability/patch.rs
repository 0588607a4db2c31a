//! Case 6: free-surface tension test — a rotating square patch in zero gravity
//! (Colagrossi 2005; Le Touzé et al. 2013): the pressure inside is negative from the start,
//! the condition in which the tensile instability clumps particles.

use crate::helpers;
use runup_solver::{Solver, SolverConfig, Tait};
use runup_state::{Kind, Particles, Vec3};

/// Colagrossi's series for the initial pressure of a square patch L wide rotating at ω
/// (x, z measured from a corner): p = ρ0 ω² Σ_{m,n odd} −32/(m n π² [(mπ/L)² + (nπ/L)²])
/// · sin(mπx/L) sin(nπz/L).
fn pressure(x: f64, z: f64, l: f64, omega: f64) -> f64 {
    let pi = std::f64::consts::PI;
    let mut p = 0.0;
    for m in (1..40).step_by(2) {
        for n in (1..40).step_by(2) {
            let (mf, nf) = (m as f64, n as f64);
            let k2 = (mf * pi / l).powi(2) + (nf * pi / l).powi(2);
            p += -32.0 / (mf * nf * pi * pi * k2)
                * (mf * pi * x / l).sin()
                * (nf * pi * z / l).sin();
        }
    }
    1000.0 * omega * omega * p
}

/// What one patch run measured.
pub struct Patch {
    /// Relative change of the angular momentum about the centre.
    pub angular: f64,
    /// Smallest nearest-neighbour distance / dp at the end.
    pub nn_min: f64,
    /// Fraction of particles closer than 0.5 dp to a neighbour at the end.
    pub clumped: f64,
    /// Coefficient of variation of the nearest-neighbour distance at the end.
    pub cv: f64,
    /// Kinetic energy at the end / at the start.
    pub ke_ratio: f64,
}

/// The patch, L = 1 m, ω = 1 rad/s, dp = L/`n`, run to t = `t_end` with `extra` solver keys.
pub fn run(n: usize, t_end: f64, extra: &str, offset: Vec3) -> Patch {
    let (l, omega) = (1.0, 1.0);
    let dp = l / n as f64;
    let cfg: SolverConfig = toml::from_str(&format!(
        "gravity = 0.0\ncharacteristic_velocity = 1.0\ndensity_range = [0.0, inf]\n{extra}\n\
         [viscosity]\n\
         model = \"laminar\"\nmu = 0.0\n"
    ))
    .unwrap();
    let eos = Tait::new(1000.0, cfg.gamma, 10.0);
    let mut p = Particles::default();
    let c = Vec3::new(0.5 * l, 0.0, 0.5 * l);
    for i in 0..n {
        for k in 0..n {
            let x = Vec3::new((i as f64 + 0.5) * dp, 0.0, (k as f64 + 0.5) * dp);
            let r = x - c;
            // Rotation about y in the x–z plane: v = ω ŷ × r = ω (r_z, 0, −r_x).
            let v = Vec3::new(omega * r.z, 0.0, -omega * r.x);
            let rho = eos.density(pressure(x.x, x.z, l, omega));
            p.push(Kind::Fluid, x + offset, v, rho, 1000.0 * dp * dp);
        }
    }
    assert_eq!(offset.y, 0.0, "the patch lies in the x–z plane");
    let (lo, hi) = (
        Vec3::new(-2.0, 0.0, -2.0) * l + offset,
        Vec3::new(3.0, 0.0, 3.0) * l + offset,
    );
    let gen = helpers::free_2d(p, dp, [lo.x, lo.z], [hi.x, hi.z], l);
    let mut s = Solver::new(&cfg, gen);
    let centre = c + offset;
    let ang = |q: &Particles| -> f64 {
        helpers::fluid(q)
            .iter()
            .map(|&i| {
                let r = q.pos[i] - centre;
                q.mass[i] * (r.z * q.vel[i].x - r.x * q.vel[i].z)
            })
            .sum()
    };
    let l0 = ang(s.particles());
    let k0 = helpers::mechanical(s.particles(), 0.0).0;
    helpers::run_to(&mut s, t_end, |_| {});
    let q = s.particles();
    assert!(!helpers::any_nan(q), "{extra}: NaN");
    crate::common::assert_losses(&s, 0, &format!("rotating patch {extra}")); // measured: 0
    let nn: Vec<f64> = helpers::nearest(q, 1.5 * dp)
        .iter()
        .map(|d| d / dp)
        .collect();
    let m = nn.len() as f64;
    let mean = nn.iter().sum::<f64>() / m;
    let r = Patch {
        angular: (ang(q) - l0) / l0,
        nn_min: nn.iter().copied().fold(f64::MAX, f64::min),
        clumped: nn.iter().filter(|&&d| d < 0.5).count() as f64 / m,
        cv: (nn.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / m).sqrt() / mean,
        ke_ratio: helpers::mechanical(q, 0.0).0 / k0,
    };
    println!(
        "rotating patch dp = L/{n} {extra:?} to t = {t_end}: {} steps, ΔL/L = {:+.2e}, \
         nearest neighbour min {:.3} dp, CV {:.3}, {:.2}% closer than dp/2, KE ratio {:.4}",
        s.state().step,
        r.angular,
        r.nn_min,
        r.cv,
        100.0 * r.clumped,
        r.ke_ratio
    );
    r
}

/// Bounds (L = 1 m, ω = 1 rad/s, dp = L/30, 900 particles, inviscid, c_s = 10 m/s):
/// - angular momentum about the centre conserved to 1e-12 relative to t = 3 s (ωt = 3, the
///   patch has grown four arms): every pair force is central, so only rounding changes it
///   (measured ≤ 1.7e-15); with particle shifting, which moves particles by a non-central
///   correction, within 2% (measured +1.1e-2);
/// - regularity until ωt = 0.5: the closest pair stays above 0.7 dp and the coefficient of
///   variation of the nearest-neighbour distance below 0.1 (measured 0.80 dp and 0.056; the
///   lattice starts at 1 dp and CV 0).
///
/// Every particle is kept (`density_range = [0, inf]`): clumped pairs pass 1.3 ρ0 and the
/// default range would remove 4 of them by ωt = 3, and the angular momentum is that of one
/// set of particles.
///
/// - with δ+-SPH's tensile instability control (`[tensile_control]`), whose pair force is not
///   antisymmetric where it acts, angular momentum within 2% (measured −4.8e-3).
///
/// Found by this case: from ωt ≈ 0.7 the negative pressure inside the patch clumps particles:
/// at ωt = 1, 25% of them lie closer than dp/2 to a neighbour, at ωt = 3, 71%. Skillen's
/// shifting (the `skillen` form, δv ∝ |v|, which vanishes toward the centre of the patch)
/// does not cure it (Wendland C2 75%, δ-SPH 71%, shifting 52%, Wendland + shifting 45%), nor
/// does the tensile instability control (at ωt = 3: TIC 65% with the kinetic energy
/// doubling, TIC + shifting 51%, TIC + shifting A = 10 38%, Wendland + δ-SPH + shifting +
/// TIC 47%; at ωt = 1 TIC 22% against 25% without). Monaghan's (2000) artificial stress in
/// its isotropic fluid form (ε|P|/ρ² under tension, f^4) keeps the patch regular to ωt = 1
/// (closest pair 0.56 dp) but pumps energy into the inviscid patch (kinetic energy ×2 at
/// ωt = 1.5, ×21 at ωt = 2), so it was not kept. δ+-SPH's shifting (`form = "sun"`: size set
/// by the characteristic velocity, tangential in the surface region, the anti-clumping
/// weight) keeps it regular: see the two tests below.
#[test]
fn rotating_square_patch_conserves_angular_momentum_and_starts_regular() {
    let r = run(30, 0.5, "", Vec3::zeros());
    assert!(r.nn_min > 0.7, "closest pair {} dp", r.nn_min);
    assert!(r.cv < 0.1, "nearest-neighbour CV {}", r.cv);
    let r = run(30, 3.0, "", Vec3::zeros());
    assert!(r.angular.abs() < 1e-12, "ΔL/L = {}", r.angular);
    let r = run(30, 3.0, "[shifting]\ncoefficient = 2.0", Vec3::zeros());
    assert!(r.angular.abs() < 0.02, "shifting: ΔL/L = {}", r.angular);
    let r = run(30, 3.0, "[tensile_control]", Vec3::zeros());
    assert!(
        r.angular.abs() < 0.02,
        "tensile control: ΔL/L = {}",
        r.angular
    );
}

/// The regularity bound to ωt = 3 with the δ+-SPH set (Wendland C2, δ-SPH, the tensile
/// instability control and δ+-SPH's shifting, `form = "sun"` at its defaults). Bounds: no
/// more than 1% of the particles closer than dp/2 to a neighbour and the closest pair above
/// 0.3 dp (the lattice starts at 1 dp; without a cure 71% clump and the closest pair falls to
/// 0.01 dp), the nearest-neighbour CV below 0.25, the kinetic energy within 10% of its
/// start (the patch is inviscid, but the shifting and δ-SPH dissipate a little) and the
/// angular momentum within 10% (the control and the shifting are not central). Measured:
/// 0% closer than dp/2, closest pair 0.665 dp, CV 0.143, KE ratio 0.970, ΔL/L = −5.0e-2.
/// (With the Skillen form in the same set: 47%, 0.013 dp.) About 2500 steps, ~3 s.
/// `PATCH_EXTRA="T;KEYS|T;KEYS"` (`\n` for a newline) runs and prints more combinations
/// first.
#[test]
fn rotating_square_patch_stays_regular_to_omega_t_3() {
    if let Ok(list) = std::env::var("PATCH_EXTRA") {
        for e in list.split('|') {
            let (t, extra) = e.split_once(';').unwrap();
            run(
                30,
                t.parse().unwrap(),
                &extra.replace("\\n", "\n"),
                Vec3::zeros(),
            );
        }
    }
    let r = run(
        30,
        3.0,
        "kernel = \"wendland_c2\"\n[tensile_control]\n[density_diffusion]\nmodel = \"molteni\"\n\
         [shifting]\nform = \"sun\"",
        Vec3::zeros(),
    );
    assert!(r.clumped < 0.01, "{}% closer than dp/2", 100.0 * r.clumped);
    assert!(r.nn_min > 0.3, "closest pair {} dp", r.nn_min);
    assert!(r.cv < 0.25, "nearest-neighbour CV {}", r.cv);
    assert!((r.ke_ratio - 1.0).abs() < 0.1, "KE ratio {}", r.ke_ratio);
    assert!(r.angular.abs() < 0.1, "ΔL/L = {}", r.angular);
}

/// δ+-SPH's shifting alone against Skillen's: the Skillen form scales the shift with the
/// particle's own speed, which vanishes at the centre of the rotating patch where the tension
/// is; the `sun` form's is set by the characteristic velocity. Bounds at ωt = 1.5: Skillen
/// (A = 2) leaves more than 20% of the particles closer than dp/2 (measured 35%, closest
/// pair 0.081 dp), the `sun` form under 1% with the closest pair above 0.5 dp (measured 0%,
/// 0.716 dp, CV 0.098); at ωt = 3 the `sun` form alone under 1% and above 0.3 dp (measured
/// 0%, 0.556 dp, CV 0.196, ΔL/L = −4.5e-2).
#[test]
fn sun_shifting_keeps_the_rotating_patch_regular_where_skillen_clumps() {
    let skillen = run(30, 1.5, "[shifting]\ncoefficient = 2.0", Vec3::zeros());
    assert!(
        skillen.clumped > 0.2,
        "skillen: {}% closer than dp/2",
        100.0 * skillen.clumped
    );
    let sun = run(30, 1.5, "[shifting]\nform = \"sun\"", Vec3::zeros());
    assert!(
        sun.clumped < 0.01,
        "sun: {}% closer than dp/2",
        100.0 * sun.clumped
    );
    assert!(sun.nn_min > 0.5, "sun: closest pair {} dp", sun.nn_min);
    let sun = run(30, 3.0, "[shifting]\nform = \"sun\"", Vec3::zeros());
    assert!(
        sun.clumped < 0.01,
        "sun, ωt = 3: {}% closer than dp/2",
        100.0 * sun.clumped
    );
    assert!(
        sun.nn_min > 0.3,
        "sun, ωt = 3: closest pair {} dp",
        sun.nn_min
    );
}
