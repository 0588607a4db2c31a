//! Forcing from a wave record (issue #27, item 5): `configs/flume_record.toml`, a piston driven
//! by a regular wave's elevation record at the paddle through the first-order piston transfer
//! (`wavemaker.motion = "elevation"`, `transfer = "linear"`), makes the recorded wave height
//! down the flume, and its damping zone absorbs the wave at the far end.

use runup_testkit as common;

use runup_diagnostics::Gauges;
use runup_solver::Solver;
use runup_state::Kind;
use std::f64::consts::PI;

/// The record (configs/records/regular_wave.csv): H = 0.02 m, T = 1 s in d = 0.2 m.
const H: f64 = 0.02;
const PERIOD: f64 = 1.0;
const D: f64 = 0.2;

/// Gauge records of one run of the flume: times and η at the scene's three gauges.
struct Run {
    t: Vec<f64>,
    eta: [Vec<f64>; 3],
    x: [f64; 3],
}

/// Runs `configs/flume_record.toml` to `t_end`, with or without its damping zone, sampling the
/// scene's three gauges every 0.02 s. Fails on any non-finite fluid particle and on any lost
/// particle (budget: none).
fn flume(damping: bool, t_end: f64) -> Run {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs");
    let mut text = std::fs::read_to_string(format!("{dir}/flume_record.toml")).unwrap();
    text = text.replace(
        "\"records/regular_wave.csv\"",
        &format!("\"{dir}/records/regular_wave.csv\""),
    );
    if !damping {
        let a = text.find("[[solver.damping]]").unwrap();
        let b = text.find("[diagnostics]").unwrap();
        text.replace_range(a..b, "");
    }
    // The paper's walls and the f64 pair passes (see the test's note on the reflection).
    text = text.replace(
        "[diagnostics]",
        "[solver.boundary]\nmodel = \"dynamic_repulsive\"\n[diagnostics]",
    );
    text = format!("{text}\n[solver]\npair_precision = \"f64\"\n");
    let p = common::scene(&text);
    assert_eq!(p.scene.solver.damping.len(), usize::from(damping));
    let dp = p.generated.fluid_spacing;
    let gcfg = &p.scene.diagnostics.gauges;
    let gauges = Gauges::new(gcfg, None, p.derived.h, dp)
        .unwrap()
        .with_dimensions(2);
    let x = [gcfg[0].xy[0], gcfg[1].xy[0], gcfg[2].xy[0]];
    let mut s = Solver::new(&p.scene.solver, p.generated);
    let fluid = s.particles().count(Kind::Fluid);
    let clock = std::time::Instant::now();
    let mut run = Run {
        t: Vec::new(),
        eta: [Vec::new(), Vec::new(), Vec::new()],
        x,
    };
    let mut next = 0.0;
    while s.state().time < t_end {
        s.step(t_end);
        let t = s.state().time;
        if t >= next {
            next += 0.02;
            let q = s.particles();
            for i in 0..q.len() {
                if q.kind[i] == Kind::Fluid {
                    assert!(
                        q.pos[i]
                            .iter()
                            .chain(q.vel[i].iter())
                            .all(|c| c.is_finite())
                            && q.rho[i].is_finite(),
                        "a non-finite particle at t = {t}"
                    );
                }
            }
            let r = gauges.sample(&s.snapshot());
            run.t.push(t);
            for g in 0..3 {
                let e = r.readings[g].eta;
                assert!(e.is_finite(), "gauge {g} dry at t = {t}");
                run.eta[g].push(e - D);
            }
        }
    }
    println!(
        "flume ({}damping zone): {fluid} fluid particles, {} steps to t = {t_end} s in {:.1} s",
        if damping { "" } else { "no " },
        s.state().step,
        clock.elapsed().as_secs_f64()
    );
    common::assert_losses(&s, 0, &format!("wave record, damping {damping}")); // measured: 0
    run
}

/// A complex number (re, im).
type C = (f64, f64);

fn mul(a: C, b: C) -> C {
    (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0)
}

fn sub(a: C, b: C) -> C {
    (a.0 - b.0, a.1 - b.1)
}

fn div(a: C, b: C) -> C {
    let n = b.0 * b.0 + b.1 * b.1;
    ((a.0 * b.0 + a.1 * b.1) / n, (a.1 * b.0 - a.0 * b.1) / n)
}

fn abs(a: C) -> f64 {
    a.0.hypot(a.1)
}

fn cis(p: f64) -> C {
    (p.cos(), p.sin())
}

impl Run {
    /// The complex amplitude B of gauge `g` at the record's frequency over [t0, t1) (whole
    /// periods): η ≈ Re(B e^{iωt}) + mean.
    fn amplitude(&self, g: usize, t0: f64, t1: f64) -> C {
        let w = 2.0 * PI / PERIOD;
        let sel: Vec<usize> = (0..self.t.len())
            .filter(|&i| self.t[i] >= t0 && self.t[i] < t1)
            .collect();
        let mean = sel.iter().map(|&i| self.eta[g][i]).sum::<f64>() / sel.len() as f64;
        let (mut re, mut im) = (0.0, 0.0);
        for &i in &sel {
            let e = self.eta[g][i] - mean;
            re += e * (w * self.t[i]).cos();
            im -= e * (w * self.t[i]).sin();
        }
        let n = sel.len() as f64;
        (2.0 * re / n, 2.0 * im / n)
    }

    /// Mean crest-to-trough height of gauge `g` over the whole periods in [t0, t1).
    fn height(&self, g: usize, t0: f64, t1: f64) -> f64 {
        let periods = ((t1 - t0) / PERIOD).round() as usize;
        let mut sum = 0.0;
        for p in 0..periods {
            let (a, b) = (t0 + p as f64 * PERIOD, t0 + (p + 1) as f64 * PERIOD);
            let (hi, lo) = (0..self.t.len())
                .filter(|&i| self.t[i] >= a && self.t[i] < b)
                .fold((f64::MIN, f64::MAX), |(hi, lo), i| {
                    (hi.max(self.eta[g][i]), lo.min(self.eta[g][i]))
                });
            sum += hi - lo;
        }
        sum / periods as f64
    }

    /// Goda & Suzuki (1976): the incident and reflected complex amplitudes from the gauge pair
    /// (gauges 1 and 2) over [t0, t1), with wave number `k`: B(x) = A_I e^{−ikx} + A_R e^{ikx}.
    fn goda_suzuki(&self, k: f64, t0: f64, t1: f64) -> (C, C) {
        let (b1, b2) = (self.amplitude(1, t0, t1), self.amplitude(2, t0, t1));
        let [_, x1, x2] = self.x;
        let det = (0.0, 2.0 * (k * (x2 - x1)).sin());
        let ai = div(sub(mul(b1, cis(k * x2)), mul(b2, cis(k * x1))), det);
        let ar = div(sub(mul(b2, cis(-k * x1)), mul(b1, cis(-k * x2))), det);
        (ai, ar)
    }
}

/// Linear theory's wave number of the record's wave (T = 1 s in d = 0.2 m: kd = 1.037).
fn linear_k() -> f64 {
    runup_particles::wavenumber_depth(2.0 * PI / PERIOD, D, 9.81) / D
}

/// The record's wave down the flume, and the far end's reflection with and without the damping
/// zone.
///
/// (a) The mean crest-to-trough height 0.2 m in front of the paddle (gauge `paddle`, 4–8 s:
/// incident waves only) is within 20% of the record's H = 0.02 m: measured 0.01789 m (89.5%;
/// first harmonic 0.01782 m). At this resolution (d/10, H = 1 dp) SPH damps the wave as it
/// travels, about half a wavelength: at `one_wavelength` (1.5 m, 1.2 L from the paddle)
/// measured 46.7% of H, at 1.8 m 39.7%; the bound there (> 35% of H) guards that decay from
/// getting worse. Not the viscosity: α = 0.005, no density diffusion or the paper's model
/// decay alike (helper notes); it takes finer particles. The wave number between the pair is
/// 4.61/m (linear theory 5.18/m; 5.09–5.14/m within 1 m of the paddle). The runs with and
/// without the zone make the same incident wave (within 2%; measured 0.2%).
///
/// (b) The reflection coefficient R = |A_R|/|A_I| from the gauge pair at 1.5 and 1.8 m (a
/// quarter wavelength apart; Goda & Suzuki 1976, with the wave number measured between them
/// from the incident waves) over 9–12 s, the reflected waves established, the flume's own
/// losses on the way to the end and back included: measured 0.180 off the bare wall, 0.083
/// with the 1.2 m zone (κ = 10/s). Bounds: R > 0.14 without, < 0.12 and < 0.65 × the bare
/// wall's with the zone, so a zone that stopped absorbing fails. Run with the paper's walls
/// (`dynamic_repulsive`): with the scene's default extrapolated walls the incident waves are
/// the same (89.4% of H, 46.5% at 1.5 m) but the pair reads R = 0.100 off the bare wall and
/// 0.096 with the zone: at d/10 the wave that returns from the far end (5.7 m further) is lost
/// in the flume's own decay, and the pair no longer sees the zone's work. So do the f32 pair
/// passes (the default preset's, 2026-12-25): incident 89.7% of H and 45.9% at 1.5 m as
/// here, but R = 0.097 off the bare wall and 0.104 with the zone; the run asks for f64.
///
/// Cost (2 cores shared with other builds, load ≈ 11): 147 s and 171 s for the two runs of
/// 30,596 steps each.
#[test]
fn record_makes_its_wave_and_the_zone_absorbs_it() {
    let wall = flume(false, 12.0);
    let zone = flume(true, 12.0);
    let mut r = [0.0; 2];
    let mut h_near = [0.0; 2];
    for (n, run) in [&wall, &zone].into_iter().enumerate() {
        let h0 = run.height(0, 4.0, 8.0);
        let a0 = 2.0 * abs(run.amplitude(0, 4.0, 8.0));
        let h1 = run.height(1, 4.0, 7.0);
        let h2 = run.height(2, 4.0, 7.0);
        // The wave number between the pair, from the incident waves' phase lag.
        let lag = div(run.amplitude(2, 4.0, 7.0), run.amplitude(1, 4.0, 7.0));
        let k = (-lag.1.atan2(lag.0)).rem_euclid(2.0 * PI) / (run.x[2] - run.x[1]);
        let (ai, ar) = run.goda_suzuki(k, 9.0, 12.0);
        r[n] = abs(ar) / abs(ai);
        h_near[n] = h0;
        println!(
            "{}: height at {} m {h0:.5} m ({:.1}% of H; first harmonic {a0:.5} m), at {} m \
             {h1:.5} m ({:.1}%), at {} m {h2:.5} m ({:.1}%); k = {k:.3}/m (linear {:.3}); \
             9–12 s: H_I = {:.5} m, H_R = {:.5} m, R = {:.3}",
            if n == 0 { "bare wall" } else { "damping zone" },
            run.x[0],
            100.0 * h0 / H,
            run.x[1],
            100.0 * h1 / H,
            run.x[2],
            100.0 * h2 / H,
            linear_k(),
            2.0 * abs(ai),
            2.0 * abs(ar),
            r[n]
        );
        assert!((h0 / H - 1.0).abs() < 0.2, "height {h0} vs H = {H}");
        assert!(h1 > 0.35 * H, "height at {} m: {h1}", run.x[1]);
    }
    assert!(
        (h_near[0] / h_near[1] - 1.0).abs() < 0.02,
        "incident waves differ: {h_near:?}"
    );
    assert!(r[0] > 0.14, "the bare wall reflects: R = {}", r[0]);
    assert!(
        r[1] < 0.12 && r[1] < 0.65 * r[0],
        "the zone absorbs: R = {} vs {} without it",
        r[1],
        r[0]
    );
}
