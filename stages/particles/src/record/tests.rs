//! Unit tests of the elevation-record piston.

use super::*;
use crate::wavemaker::tests::cfg;
use crate::{build_motion, MotionKind, Paddle, WavemakerConfig};
use runup_state::{Solitary, Vec3};

const G: f64 = 9.81;

fn rows(t: &[f64], v: &[f64]) -> Rows {
    Rows {
        t: t.to_vec(),
        v: v.to_vec(),
        line: (1..=t.len()).collect(),
    }
}

fn text(f: impl Fn(f64) -> f64, t1: f64, n: usize) -> String {
    let mut s = String::from("# t [s], eta [m]\n");
    for i in 0..=n {
        let t = t1 * i as f64 / n as f64;
        s += &format!("{t:.17e}, {:.17e}\n", f(t));
    }
    s
}

/// The record of a solitary wave's η(t) at the paddle's rest position, sampled from
/// `Solitary::elevation(0, t)` at 4000 rows over Goring's duration T, gives Goring's
/// solitary piston over [0, T]: the displacement agrees with `Solitary::displacement` within
/// 1e-6 of the stroke and the velocity within 1e-5 of the peak speed (measured 1.4e-7 and
/// 9.6e-7 at H/d = 0.2 and 0.3). After T the record's tail moves it 1.4e-4 (1.8e-4) of the
/// stroke more. Evaluated at the rest position instead of the moving paddle (no t − X/c
/// shift), the stroke would be 11.5% (16.2%) short: the shift matters.
#[test]
fn long_wave_reproduces_the_solitary_piston() {
    for (h, d) in [(0.1, 0.5), (0.045, 0.15)] {
        let sol = Solitary::new(h, d, G);
        let tt = sol.duration();
        let r = parse_elevation(
            &text(|t| sol.elevation(0.0, t), tt, 4000),
            "sol.csv",
            Transfer::LongWave,
            d,
            G,
        )
        .unwrap();
        // The sampled record's peak is within 1e-6 of H (the crest passes x = 0 between rows).
        assert!((r.celerity - sol.c).abs() < 1e-6 * sol.c);
        let (mut worst_x, mut worst_v): (f64, f64) = (0.0, 0.0);
        // Over Goring's motion [0, T]; after T his paddle stops (η = 0.1% H at it), while
        // this one follows the record's tail for S/c more.
        for i in 0..=5000 {
            let t = tt * i as f64 / 5000.0;
            worst_x = worst_x.max((r.displacement(t) - sol.displacement(t)).abs());
            worst_v = worst_v.max((r.velocity(t) - sol.velocity(t)).abs());
        }
        let stroke = sol.stroke();
        let peak = sol.c * h / (d + h);
        println!(
            "H/d = {}: displacement error {:.2e} of the stroke, velocity {:.2e} of the peak; \
             stroke {} vs {stroke}, peak speed {} vs {peak}",
            h / d,
            worst_x / stroke,
            worst_v / peak,
            r.stroke(),
            r.peak_speed()
        );
        assert!(worst_x < 1e-6 * stroke, "{worst_x:e}");
        assert!(worst_v < 1e-5 * peak, "{worst_v:e}");
        assert!((r.peak_speed() - peak).abs() < 1e-5 * peak);
        // The tail: at most 0.1% of the peak speed for S/c, i.e. 1e-3·(H/d)·S.
        let tail = r.final_displacement() - sol.displacement(tt);
        println!(
            "tail after T: {:.2e} of the stroke, ends at {:.4} T",
            tail / stroke,
            r.end_time() / tt
        );
        assert!(tail > 0.0 && tail < 1e-3 * h / d * stroke, "{tail:e}");
        // Held after the motion, at rest, and at rest before it.
        assert_eq!(r.velocity(2.0 * tt), 0.0);
        assert_eq!(r.displacement(3.0 * tt), r.final_displacement());
        assert_eq!((r.displacement(-1.0), r.velocity(-1.0)), (0.0, 0.0));
        // Without the shift to the moving paddle.
        let rr = Rows {
            t: (0..=4000).map(|i| tt * i as f64 / 4000.0).collect(),
            v: (0..=4000)
                .map(|i| sol.elevation(0.0, tt * i as f64 / 4000.0))
                .collect(),
            line: (2..=4002).collect(),
        };
        let plain = from_rows(&rr, Transfer::LongWave, d, G, false);
        let off = plain.stroke() / stroke - 1.0;
        println!(
            "H/d = {}: without the shift the stroke is {:+.2}%",
            h / d,
            100.0 * off
        );
        assert!(off.abs() > 0.05, "{off}");
    }
}

/// A monochromatic record η = a sin ωt (30 periods, 40 rows a period, kd = 1 and 0.3, and
/// a deep kd = 3) gives the textbook stroke S = H/T(kd), H = 2a, in the middle of the
/// record to 1e-6, and a paddle velocity in phase with η, u = (ω/T) η, to 1e-6 of its peak.
#[test]
fn linear_transfer_gives_the_textbook_stroke() {
    let d = 0.4;
    for kd in [1.0, 0.3, 3.0] {
        let omega = (G * kd / d * f64::tanh(kd)).sqrt();
        assert!((wavenumber_depth(omega, d, G) - kd).abs() < 1e-13);
        let period = 2.0 * PI / omega;
        let a = 0.01;
        let n = 30 * 40;
        let r = parse_elevation(
            &text(|t| a * (omega * t).sin(), 30.0 * period, n),
            "mono.csv",
            Transfer::Linear,
            d,
            G,
        )
        .unwrap();
        let s = 2.0 * a / piston_transfer(kd);
        let (mut hi, mut lo, mut worst_v): (f64, f64, f64) = (f64::MIN, f64::MAX, 0.0);
        for i in 0..=4000 {
            let t = period * (10.0 + 10.0 * i as f64 / 4000.0);
            hi = hi.max(r.displacement(t));
            lo = lo.min(r.displacement(t));
            if i % 100 == 0 {
                let j = (t / (period / 40.0)).round();
                let tj = j * period / 40.0;
                let u = omega / piston_transfer(kd) * a * (omega * tj).sin();
                worst_v = worst_v.max((r.velocity(tj) - u).abs());
            }
        }
        let peak = omega * s / 2.0;
        println!(
            "kd = {kd}: stroke {:.9} vs S = {s:.9} ({:.2e}), velocity {:.2e} of its peak",
            hi - lo,
            (hi - lo) / s - 1.0,
            worst_v / peak
        );
        assert!(((hi - lo) / s - 1.0).abs() < 1e-6, "kd = {kd}");
        assert!(worst_v < 1e-6 * peak, "kd = {kd}");
        // Over the whole record, tapered ends included, where the gain's rise with ω makes
        // the speed overshoot a little (measured 5.8e-6 at kd = 1, 7.1e-3 at kd = 3).
        assert!(
            (r.peak_speed() / peak - 1.0).abs() < 1e-2,
            "{} vs {peak}",
            r.peak_speed()
        );
    }
    // The transfer's limits: kd in shallow water, 2 in deep water.
    assert!((piston_transfer(1e-4) / 1e-4 - 1.0).abs() < 1e-8);
    assert!((piston_transfer(1.0) - 2.0 * (2f64.cosh() - 1.0) / (2f64.sinh() + 2.0)).abs() < 1e-15);
    assert_eq!(piston_transfer(30.0), 2.0);
    assert!((gain(0.0, d, G) - (G / d).sqrt()).abs() < 1e-15);
}

/// A long, low wave: the linear transfer and the long-wave law agree as kd and H/d go to 0
/// (kd = 0.05, H/d = 0.002: strokes within 0.5%).
#[test]
fn the_transfers_agree_for_long_low_waves() {
    let d = 0.5;
    let kd = 0.05;
    let omega = (G * kd / d * f64::tanh(kd)).sqrt();
    let period = 2.0 * PI / omega;
    // One period of a sin² hump (η ≥ 0), then still water.
    let f = |t: f64| {
        if t < period {
            0.001 * (PI * t / period).sin().powi(2)
        } else {
            0.0
        }
    };
    let rec = text(f, 2.0 * period, 800);
    let lin = parse_elevation(&rec, "r.csv", Transfer::Linear, d, G).unwrap();
    let lw = parse_elevation(&rec, "r.csv", Transfer::LongWave, d, G).unwrap();
    let (a, b) = (lin.final_displacement(), lw.final_displacement());
    println!("long low hump: linear {a:.6e} m, long wave {b:.6e} m");
    assert!((a / b - 1.0).abs() < 5e-3, "{a} vs {b}");
}

#[test]
fn hermite_grid_is_consistent() {
    // Velocity is the derivative of displacement between nodes (central differences).
    let r = from_rows(
        &rows(&[0.0, 0.3, 0.7, 1.0], &[0.0, 0.02, -0.01, 0.0]),
        Transfer::LongWave,
        0.3,
        G,
        true,
    );
    for i in 1..200 {
        let t = 1.1 * i as f64 / 200.0 + 1e-4;
        let e = 1e-6;
        let fd = (r.displacement(t + e) - r.displacement(t - e)) / (2.0 * e);
        assert!((fd - r.velocity(t)).abs() < 1e-6, "t = {t}");
    }
    assert_eq!(r.displacement(0.0), 0.0);
}

#[test]
fn bad_records_name_file_and_line() {
    let msg = |t: &str| {
        parse_elevation(t, "rec.csv", Transfer::LongWave, 0.2, G)
            .unwrap_err()
            .to_string()
    };
    let e = msg("# t eta\n0 0\n0.5 -0.2\n1 0\n");
    assert!(e.starts_with("rec.csv:3:") && e.contains("−depth"), "{e}");
    let e = msg("-0.5 0\n1 0.01\n");
    assert!(e.starts_with("rec.csv:1:") && e.contains("negative"), "{e}");
    let e = msg("0 0\n");
    assert!(
        e.starts_with("rec.csv:1:") && e.contains("a record needs at least 2 (time, elevation)"),
        "{e}"
    );
    let e = msg("0 0\n1 nan\n");
    assert!(
        e.starts_with("rec.csv:2:") && e.contains("elevation `nan`"),
        "{e}"
    );
    let e = msg("0 0\n1 0.1\n1 0.2\n");
    assert!(e.starts_with("rec.csv:3:") && e.contains("increas"), "{e}");
    // A record may start at a non-zero η (unlike a displacement series).
    assert!(parse_elevation("0 0.01\n1 0\n", "r", Transfer::Linear, 0.2, G).is_ok());
}

/// The scene keys: `series` is required, `transfer` belongs to this motion only, the depth
/// defaults to the paddle's, and the law's line for `runup check`.
#[test]
fn elevation_motion_from_its_keys() {
    let e = |w: WavemakerConfig| crate::wavemaker::validate(&w).unwrap_err();
    assert!(e(cfg(MotionKind::Elevation)).starts_with("wavemaker.series: required"));
    let w = WavemakerConfig {
        v_max: Some(1.0),
        f: Some(1.0),
        transfer: Some(Transfer::Linear),
        ..cfg(MotionKind::Sinusoidal)
    };
    assert!(
        e(w).starts_with("wavemaker.transfer applies to motion = \"elevation\" only"),
        "transfer on another motion"
    );
    let w = WavemakerConfig {
        height: Some(0.1),
        series: Some("x.csv".into()),
        ..cfg(MotionKind::Solitary)
    };
    assert!(e(w).contains("applies to motion = \"series\" or \"elevation\" only"));
    let dir = std::env::temp_dir().join(format!("runup-rec-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("r.csv");
    std::fs::write(&path, "0 0\n0.5 0.01\n1.0 0\n").unwrap();
    let paddle = Paddle {
        origin: Vec3::new(0.0, 0.0, 0.3),
        normal: Vec3::new(1.0, 0.0, 0.0),
        depth: 0.3,
    };
    let w = WavemakerConfig {
        series: Some(path.clone()),
        ..cfg(MotionKind::Elevation)
    };
    let m = build_motion(&w, &paddle, G).unwrap();
    assert_eq!(m.stop_time, f64::INFINITY);
    let runup_state::Law::Elevation(r) = &m.law else {
        panic!()
    };
    assert_eq!((r.transfer, r.depth, r.rows), (Transfer::LongWave, 0.3, 3));
    assert!((r.celerity - (G * 0.31f64).sqrt()).abs() < 1e-15);
    assert!(m.peak_speed() > 0.0 && m.peak_speed() == r.peak_speed());
    assert!(m.displacement(0.6) > 0.0 && m.velocity(0.6) > 0.0);
    let line = m.to_string();
    assert!(
        line.starts_with("elevation piston (long-wave transfer, Goring 1978, c = 1.7439 m/s), 3 rows over [0, 1] s"),
        "{line}"
    );
    assert!(
        line.contains("peak η = 0.0100 m") && line.contains("in d = 0.3 m"),
        "{line}"
    );
    let w = WavemakerConfig {
        transfer: Some(Transfer::Linear),
        depth: Some(0.2),
        ..w
    };
    let m = build_motion(&w, &paddle, G).unwrap();
    assert!(m
        .to_string()
        .starts_with("elevation piston (linear piston transfer)"));
    let runup_state::Law::Elevation(r) = &m.law else {
        panic!()
    };
    assert_eq!(r.depth, 0.2);
    // η ≤ −d at the paddle's depth.
    std::fs::write(&path, "0 0\n0.5 -0.35\n1.0 0\n").unwrap();
    let w = WavemakerConfig {
        series: Some(path.clone()),
        ..cfg(MotionKind::Elevation)
    };
    let err = build_motion(&w, &paddle, G).unwrap_err().to_string();
    assert!(err.contains("r.csv:2:") && err.contains("−depth"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}
