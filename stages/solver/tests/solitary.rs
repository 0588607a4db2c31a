//! A solitary wave along a flume, read by wave gauges, against its analytic amplitude and
//! speed.

use runup_testkit as common;

use runup_diagnostics::{Frame, GaugeConfig, Gauges};
use runup_solver::Solver;
use runup_state::{Kind, Vec3};

/// Boussinesq solitary wave of amplitude A = 0.3·h on still water h = 0.1 m:
/// η = A sech²(k(x − x₀)), k = sqrt(3A/(4h³)), speed c = sqrt(g(h + A)), depth-averaged
/// velocity u = c·η/(h + η). The initial state is built column by column (each column of
/// water h + η(x) filled with n = round((h + η)/dp) particles of mass ρ0·dp²·(h + η)/n, at
/// hydrostatic density, moving at u), in a 3D slab 3 dp wide, dp = h/8. The crest starts at
/// x₀ = 0.5 m; gauges at x₀ (t = 0) and 0.4 m downstream.
///
/// Bounds, and why:
/// - at t = 0 the gauge at the crest reads h + A within dp/4 (the column construction has
///   no lattice steps; measured 0.1298 m for 0.1300 m);
/// - the downstream gauge's peak is within 20% of A (measured 0.87 A). WCSPH at 8 particles per depth loses
///   amplitude to its viscosity (α = 0.02) and to the numerical dispersion of a wave resolved
///   by ~1 particle per amplitude; a gauge that read the spray-free surface wrong, or a wave
///   that broke up, misses by more;
/// - the peak arrives 0.4 m/c after the start within 10% (the speed of a solitary wave
///   depends on its amplitude, so this checks the wave, not only the gauge; measured 5%
///   early).
#[test]
fn solitary_wave_gauge_peak_matches_the_analytic_amplitude() {
    let (h, a_rel): (f64, f64) = (0.1, 0.3);
    let amp = a_rel * h;
    let dp = h / 8.0;
    let (length, width) = (1.6, 3.0 * dp);
    let x0 = 0.5;
    let g: f64 = 9.81;
    let k = (3.0 * amp / (4.0 * h * h * h)).sqrt();
    let c = (g * (h + amp)).sqrt();
    let eta = |x: f64| amp / (k * (x - x0)).cosh().powi(2);
    let text = common::tank(
        [length, width, 2.5 * h],
        [[0.0, 0.0, 0.0], [length, width, h]],
        dp,
        1.0,
        // V = the wave's speed, so the sound speed is 10 V as in the paper.
        &format!("[solver]\ncharacteristic_velocity = {c}\n\n[solver.viscosity]\nalpha = 0.02\n"),
    );
    let mut prep = common::scene(&text);
    let cfg = prep.scene.solver.clone();
    let cs = prep.derived.sound_speed;
    let gen = &mut prep.generated;
    let rho0 = gen.rho0;
    let kinds = gen.particles.kind.clone();
    gen.particles.retain(|i| kinds[i] != Kind::Fluid);
    let nx = (length / dp).round() as usize;
    let ny = (width / dp).round() as usize;
    for i in 0..nx {
        let x = (i as f64 + 0.5) * dp;
        let depth = h + eta(x);
        let n = (depth / dp).round() as usize;
        let dz = depth / n as f64;
        let u = c * eta(x) / depth;
        for j in 0..ny {
            let y = (j as f64 + 0.5) * dp;
            for l in 0..n {
                let z = (l as f64 + 0.5) * dz;
                let rho = runup_solver::hydrostatic_density(&cfg, rho0, cs, depth - z);
                let q = Vec3::new(x, y, z);
                gen.particles.push(
                    Kind::Fluid,
                    q,
                    Vec3::new(u, 0.0, 0.0),
                    rho,
                    rho0 * dp * dp * dz,
                );
            }
        }
    }
    let gauges = Gauges::new(
        &[
            GaugeConfig {
                name: "crest".into(),
                xy: [x0, 0.5 * width],
                frame: Frame::Local,
            },
            GaugeConfig {
                name: "downstream".into(),
                xy: [x0 + 0.4, 0.5 * width],
                frame: Frame::Local,
            },
        ],
        None,
        prep.derived.h,
        dp,
    )
    .unwrap();
    let mut s = Solver::new(&cfg, prep.generated);
    let first = gauges.sample(&s.snapshot());
    let start = first.readings[0].eta;
    println!("t = 0: crest gauge {start:.4} m (h + A = {:.4} m)", h + amp);
    assert!((start - (h + amp)).abs() < 0.25 * dp, "crest reads {start}");
    let t_end = 1.4 * 0.4 / c;
    let (mut peak, mut t_peak) = (f64::NEG_INFINITY, 0.0);
    let mut next = 0.0;
    while s.state().time < t_end {
        s.step(t_end);
        if s.state().time >= next {
            next += 0.005;
            let r = gauges.sample(&s.snapshot());
            let e = r.readings[1].eta;
            if e > peak {
                (peak, t_peak) = (e, s.state().time);
            }
        }
    }
    let a_meas = peak - h;
    println!(
        "downstream peak: η = {a_meas:.4} m = {:.3} A at t = {t_peak:.3} s (0.4/c = {:.3} s)",
        a_meas / amp,
        0.4 / c
    );
    assert!(
        (a_meas / amp - 1.0).abs() < 0.2,
        "peak {a_meas} vs A = {amp}"
    );
    assert!((t_peak / (0.4 / c) - 1.0).abs() < 0.1, "peak at {t_peak} s");
    common::assert_losses(&s, 0, "solitary wave"); // measured: 0
}
