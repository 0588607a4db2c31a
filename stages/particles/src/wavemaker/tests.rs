//! Tests of the motion laws (sinusoidal, series, solitary, flap) and of the key checks.

use super::*;
use crate::WavemakerConfig;
use runup_state::{Law, Motion, Vec3};
use std::f64::consts::PI;
use std::path::Path;

/// A local paddle line along −y at x = 0 with `motion` and none of its keys (the record
/// tests use it too).
pub(crate) fn cfg(motion: MotionKind) -> WavemakerConfig {
    WavemakerConfig {
        start: Some([0.0, 0.0]),
        end: Some([0.0, -1.0]),
        frame: crate::LineFrame::Local,
        aim: None,
        top: 0.5,
        draft: None,
        motion,
        v_max: None,
        f: None,
        stop_time: None,
        series: None,
        transfer: None,
        height: None,
        depth: None,
        hinge_depth: None,
        amplitude: None,
        period: None,
        water_behind: false,
    }
}

const PADDLE: Paddle = Paddle {
    origin: Vec3::new(0.0, 0.0, 1.0),
    normal: Vec3::new(1.0, 0.0, 0.0),
    depth: 1.0,
};

#[test]
fn paper_piston() {
    let w = WavemakerConfig {
        v_max: Some(180.0),
        f: Some(0.2),
        ..cfg(MotionKind::Sinusoidal)
    };
    let m = build_motion(&w, &PADDLE, 9.81).unwrap();
    assert_eq!(m.stop_time, 10.0);
    // Peaks at 5 s (paper: "reaches a maximum of 180 m/s 5 seconds into the simulation").
    assert!((m.velocity(5.0) - 180.0).abs() < 1e-12);
    assert!(m.velocity(10.0).abs() < 1e-10);
    assert_eq!(m.velocity(10.5), 0.0);
    assert_eq!(m.displacement(0.0), 0.0);
    // Stroke = 2 v_max / ω = 1145.9 m.
    let stroke = 2.0 * 180.0 / (0.5 * PI * 0.2);
    assert!((m.displacement(10.0) - stroke).abs() < 1e-9);
    assert_eq!(m.displacement(50.0), m.displacement(10.0));
    assert_eq!(m.peak_speed(), 180.0);
    // Displacement is the integral of velocity (Simpson, 2000 intervals).
    let n = 2000;
    let dt = 7.3 / n as f64;
    let mut s = m.velocity(0.0) + m.velocity(7.3);
    for i in 1..n {
        s += if i % 2 == 1 { 4.0 } else { 2.0 } * m.velocity(i as f64 * dt);
    }
    assert!((s * dt / 3.0 - m.displacement(7.3)).abs() < 1e-8);
    // A piston translates every particle by the same n·d with velocity n·v.
    let rest = Vec3::new(0.3, -0.2, 0.7);
    let (x, v) = m.place(2.0, PADDLE.normal, rest);
    assert_eq!(x, rest + PADDLE.normal * m.displacement(2.0));
    assert_eq!(v, PADDLE.normal * m.velocity(2.0));
}

#[test]
fn series_interpolates_and_holds() {
    let text = "# t [s], x [m]\n0 0\n0.5, 0.1 # ramp\n\n1.5\t0.3\n2.0 0.25\n";
    let s = parse_series(text, "p.txt").unwrap();
    assert_eq!(s.t, vec![0.0, 0.5, 1.5, 2.0]);
    // Knots exactly, midpoints linearly, velocity = the segment's slope.
    for (t, x) in [(0.0, 0.0), (0.5, 0.1), (1.5, 0.3), (2.0, 0.25)] {
        assert_eq!(s.displacement(t), x);
    }
    assert!((s.displacement(0.25) - 0.05).abs() < 1e-15);
    assert!((s.displacement(1.0) - 0.2).abs() < 1e-15);
    assert!((s.displacement(1.75) - 0.275).abs() < 1e-15);
    assert!((s.velocity(0.2) - 0.2).abs() < 1e-15);
    assert!(
        (s.velocity(0.5) - 0.2).abs() < 1e-15,
        "right-hand slope at a knot"
    );
    assert!((s.velocity(1.9) + 0.1).abs() < 1e-15);
    assert!((s.peak_speed() - 0.2).abs() < 1e-15);
    // Before the first and from the last time: held, at rest.
    assert_eq!((s.displacement(-1.0), s.velocity(-1.0)), (0.0, 0.0));
    assert_eq!((s.displacement(2.0), s.velocity(2.0)), (0.25, 0.0));
    assert_eq!((s.displacement(9.0), s.velocity(9.0)), (0.25, 0.0));
    // stop_time freezes it mid-segment.
    let m = Motion {
        law: Law::Series(s),
        stop_time: 1.0,
    };
    assert!((m.displacement(1.0) - 0.2).abs() < 1e-15);
    assert_eq!(m.displacement(1.7), m.displacement(1.0));
    assert_eq!(m.velocity(1.0 + 1e-12), 0.0);
    assert!((m.velocity(1.0) - 0.2).abs() < 1e-15);
}

#[test]
fn series_errors_name_file_and_line() {
    let msg = |t: &str| parse_series(t, "paddle.csv").unwrap_err().to_string();
    let e = msg("0 0\n1 abc\n");
    assert!(e.starts_with("paddle.csv:2:") && e.contains("`abc`"), "{e}");
    let e = msg("# head\n0 0\n1 0.1\n1 0.2\n");
    assert!(
        e.starts_with("paddle.csv:4:") && e.contains("increas"),
        "{e}"
    );
    let e = msg("0 0\n1 0.1\n0.5 0.2\n");
    assert!(e.starts_with("paddle.csv:3:"), "{e}");
    let e = msg("# only one\n0 0\n");
    assert!(
        e.starts_with("paddle.csv:2:") && e.contains("at least 2"),
        "{e}"
    );
    let e = msg("0 0 1\n");
    assert!(
        e.starts_with("paddle.csv:1:") && e.contains("2 columns"),
        "{e}"
    );
    let e = msg("0 0.3\n1 0.4\n");
    assert!(
        e.starts_with("paddle.csv:1:") && e.contains("start at 0"),
        "{e}"
    );
    let e = msg("0 0\n1 inf\n");
    assert!(e.starts_with("paddle.csv:2:"), "{e}");
    let e = read_series(Path::new("/nonexistent/paddle.csv"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("/nonexistent/paddle.csv") && e.contains("wavemaker.series"));
}

/// Goring's trajectory: an independent RK4 integration of dX/dt = cη(X,t)/(d + η(X,t)),
/// with η from its closed form, reproduces the Newton solution; the stroke is the
/// analytic sqrt(16Hd/3)·tanh s_a; the motion starts with η = 0.1% H at the paddle.
#[test]
fn solitary_follows_goring() {
    let (h, d, g) = (0.1, 0.5, 9.81);
    let w = WavemakerConfig {
        height: Some(h),
        ..cfg(MotionKind::Solitary)
    };
    let paddle = Paddle { depth: d, ..PADDLE };
    let m = build_motion(&w, &paddle, g).unwrap();
    let Law::Solitary(s) = m.law else { panic!() };
    assert_eq!(m.stop_time, f64::INFINITY);
    let k = (3.0 * h / (4.0 * d * d * d)).sqrt();
    let c = (g * (d + h)).sqrt();
    assert!((s.k - k).abs() < 1e-15 && (s.c - c).abs() < 1e-15);
    // Starts at its place with 0.1% of H at the paddle, and (nearly) at rest.
    assert_eq!(m.displacement(0.0), 0.0);
    assert!((s.elevation(0.0, 0.0) / h - 1e-3).abs() < 1e-12);
    assert!(m.velocity(0.0) < 1.01e-3 * c * h / d);
    assert_eq!(m.velocity(-1.0), 0.0);
    // The stroke.
    let stroke = (16.0 * h * d / 3.0).sqrt() * s.s_a.tanh();
    let tt = s.duration();
    assert!((m.displacement(tt) - stroke).abs() <= 1e-6 * stroke);
    assert!((m.displacement(10.0 * tt) - stroke).abs() <= 1e-6 * stroke);
    assert_eq!(m.velocity(1.001 * tt), 0.0);
    assert!((s.stroke() - stroke).abs() <= 1e-12 * stroke);
    // Symmetric about the crest, where the paddle moves fastest: cH/(d + H).
    let tc = s.crest_time();
    assert!((m.displacement(tc) - 0.5 * stroke).abs() < 1e-12 * stroke);
    assert!((m.velocity(tc) - c * h / (d + h)).abs() < 1e-12);
    assert!((m.peak_speed() - c * h / (d + h)).abs() < 1e-15);
    let line = m.to_string();
    assert!(line.starts_with("solitary piston (Goring 1978), H = 0.1 m in d = 0.5 m"));
    assert!(!line.contains("stops at"), "{line}");
    // The target wave: its crest (η = H) is at the paddle at the crest time and moves at c.
    let sol = m.solitary().unwrap();
    assert!((sol.elevation(sol.crest_position(tc), tc) - h).abs() < 1e-15);
    assert!((sol.crest_position(tc) - m.displacement(tc)).abs() < 1e-12);
    assert!((sol.crest_position(tc + 2.0) - sol.crest_position(tc) - 2.0 * c).abs() < 1e-12);
    assert!(
        (sol.elevation(sol.crest_position(3.0) + 1.0 / k, 3.0) / h - 1.0 / 1f64.cosh().powi(2))
            .abs()
            < 1e-12
    );
    // Goring's duration estimate 2(3.8 + H/d)/(kc) is a little shorter (3.8 < s_a).
    assert!(tt > 2.0 * (3.8 + h / d) / (k * c) && s.s_a > 4.14 && s.s_a < 4.15);
    // RK4 on the ODE, η from the closed-form elevation at the paddle's position.
    let rhs = |t: f64, x: f64| {
        let eta = s.elevation(x, t);
        c * eta / (d + eta)
    };
    let n = 20_000;
    let dt = tt / n as f64;
    let (mut x, mut worst) = (0.0f64, 0.0f64);
    for i in 0..n {
        let t = i as f64 * dt;
        let k1 = rhs(t, x);
        let k2 = rhs(t + 0.5 * dt, x + 0.5 * dt * k1);
        let k3 = rhs(t + 0.5 * dt, x + 0.5 * dt * k2);
        let k4 = rhs(t + dt, x + dt * k3);
        x += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        let t1 = t + dt;
        worst = worst.max((x - m.displacement(t1)).abs());
        // The law's velocity is the ODE's right-hand side along its own trajectory.
        if i % 97 == 0 {
            let v = rhs(t1, m.displacement(t1));
            assert!((m.velocity(t1) - v).abs() < 1e-12 * c, "t={t1}");
        }
    }
    assert!(worst < 1e-10 * stroke, "RK4 vs Newton: {worst:e} m");
}

#[test]
fn flap_rotates_about_its_hinge() {
    let w = WavemakerConfig {
        amplitude: Some(0.2),
        period: Some(2.0),
        stop_time: Some(2.5),
        ..cfg(MotionKind::Flap)
    };
    let m = build_motion(&w, &PADDLE, 9.81).unwrap();
    let Law::Flap(f) = m.law else { panic!() };
    // Hinged on the bed (depth 1 below the level z = 1): hinge z = 0, axis z × x = y.
    assert_eq!(f.hinge, Vec3::new(0.0, 0.0, 0.0));
    assert_eq!(f.axis, Vec3::new(0.0, 1.0, 0.0));
    assert_eq!(f.arm, 1.5);
    let omega = PI;
    for t in [0.0, 0.3, 0.5, 1.1, 2.0, 2.5] {
        let th = 0.2 * (omega * t).sin();
        let rate = 0.2 * omega * (omega * t).cos();
        // A particle 0.8 m above the hinge and 0.05 m behind the face, 0.3 m along it.
        let rest = Vec3::new(-0.05, -0.3, 0.8);
        let (x, v) = m.place(t, PADDLE.normal, rest);
        let exact = Vec3::new(-0.05 * th.cos() + 0.8 * th.sin(), -0.3, 0.8 * th.cos())
            + Vec3::new(0.0, 0.0, 0.05 * th.sin());
        assert!((x - exact).norm() < 1e-15, "t={t}: {x} vs {exact}");
        let r = x - f.hinge;
        let vexact = Vec3::new(r.z, 0.0, -r.x) * rate;
        assert!((v - vexact).norm() < 1e-14, "t={t}");
        assert!((m.displacement(t) - 1.5 * th.sin()).abs() < 1e-15);
        assert!((m.velocity(t) - 1.5 * rate * th.cos()).abs() < 1e-14);
    }
    // Starts at rest position, frozen after stop_time.
    let rest = Vec3::new(0.0, 0.0, 0.8);
    assert_eq!(m.place(0.0, PADDLE.normal, rest).0, rest);
    let (x_stop, _) = m.place(2.5, PADDLE.normal, rest);
    let (x_late, v_late) = m.place(7.0, PADDLE.normal, rest);
    assert_eq!((x_late, v_late), (x_stop, Vec3::zeros()));
    assert_eq!(m.velocity(2.6), 0.0);
    assert!((m.peak_speed() - 1.5 * 0.2 * PI).abs() < 1e-15);
}

/// Every law starts at its rest position and is continuous across its stop time, after
/// which it is at rest.
#[test]
fn every_law_starts_at_rest_place_and_stops_continuously() {
    let series = "0 0\n0.4 0.02\n1.0 0.05\n2.0 0.06\n";
    let dir = std::env::temp_dir().join(format!("runup-wm-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("p.txt");
    std::fs::write(&path, series).unwrap();
    let stop = Some(0.7);
    let laws = [
        WavemakerConfig {
            v_max: Some(0.3),
            f: Some(0.9),
            stop_time: stop,
            ..cfg(MotionKind::Sinusoidal)
        },
        WavemakerConfig {
            series: Some(path.clone()),
            stop_time: stop,
            ..cfg(MotionKind::Series)
        },
        WavemakerConfig {
            height: Some(0.2),
            stop_time: stop,
            ..cfg(MotionKind::Solitary)
        },
        WavemakerConfig {
            amplitude: Some(0.1),
            period: Some(1.3),
            stop_time: stop,
            ..cfg(MotionKind::Flap)
        },
    ];
    let rest = Vec3::new(-0.02, -0.4, 0.6);
    for w in &laws {
        let m = build_motion(w, &PADDLE, 9.81).unwrap();
        let n = PADDLE.normal;
        assert_eq!(m.displacement(0.0), 0.0, "{:?}", w.motion);
        assert!(
            (m.place(0.0, n, rest).0 - rest).norm() < 1e-15,
            "{:?}",
            w.motion
        );
        let (before, after) = (m.place(0.7 - 1e-9, n, rest), m.place(0.7 + 1e-9, n, rest));
        assert!((before.0 - after.0).norm() < 1e-8, "{:?}", w.motion);
        assert_eq!(after.1, Vec3::zeros());
        assert_eq!(m.place(5.0, n, rest), after);
        assert!((m.displacement(0.7 - 1e-9) - m.displacement(5.0)).abs() < 1e-8);
        assert_eq!(m.velocity(0.7 + 1e-9), 0.0);
        assert!(m.velocity(0.35).abs() > 0.0, "{:?} moves", w.motion);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn keys_are_checked_per_motion() {
    let e = |w: WavemakerConfig| validate(&w).unwrap_err();
    assert!(e(cfg(MotionKind::Sinusoidal)).starts_with("wavemaker.v_max: required"));
    let s = WavemakerConfig {
        v_max: Some(1.0),
        ..cfg(MotionKind::Sinusoidal)
    };
    assert!(e(s.clone()).starts_with("wavemaker.f: required"));
    let s = WavemakerConfig {
        f: Some(0.2),
        height: Some(1.0),
        ..s
    };
    assert!(e(s).contains("wavemaker.height applies to motion = \"solitary\" only"));
    assert!(e(cfg(MotionKind::Series)).starts_with("wavemaker.series: required"));
    assert!(e(cfg(MotionKind::Solitary)).starts_with("wavemaker.height: required"));
    let fl = WavemakerConfig {
        amplitude: Some(2.0),
        period: Some(1.0),
        ..cfg(MotionKind::Flap)
    };
    assert!(e(fl.clone()).contains("π/2"));
    let fl = WavemakerConfig {
        amplitude: Some(0.1),
        period: Some(-1.0),
        ..fl
    };
    assert!(e(fl).starts_with("wavemaker.period = -1"));
    // A draft is a piston's: refused for a flap, and must be positive.
    let flap = WavemakerConfig {
        amplitude: Some(0.1),
        period: Some(1.0),
        draft: Some(0.1),
        ..cfg(MotionKind::Flap)
    };
    let err = flap.validate().unwrap_err();
    assert!(err.contains("wavemaker.draft applies to a piston") && err.contains("hinge_depth"));
    let piston = WavemakerConfig {
        v_max: Some(1.0),
        f: Some(1.0),
        draft: Some(-1.0),
        ..cfg(MotionKind::Sinusoidal)
    };
    assert!(piston.validate().unwrap_err().contains("wavemaker.draft"));
    // Too high for the depth at the paddle.
    let sol = WavemakerConfig {
        height: Some(0.9),
        ..cfg(MotionKind::Solitary)
    };
    let err = build_motion(&sol, &PADDLE, 9.81).unwrap_err().to_string();
    assert!(err.starts_with("wavemaker.height = 0.9"), "{err}");
}
