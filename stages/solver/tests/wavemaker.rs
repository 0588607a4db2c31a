//! The wave-maker motion laws end to end: a scene's paddle particles follow a series file, a
//! flap, Goring's solitary piston and an elevation record's piston exactly; bad wave-maker keys
//! are named.

use runup_testkit as common;

use runup_scene::{prepare, Source};
use runup_solver::Solver;
use runup_state::{Kind, Vec3};

const TANK: ([f64; 3], [[f64; 3]; 2], f64) =
    ([1.0, 0.1, 0.4], [[0.1, 0.0, 0.0], [1.0, 0.1, 0.2]], 0.025);

/// (slot, rest position) of every paddle particle.
fn paddle(s: &Solver) -> Vec<(usize, Vec3)> {
    let q = s.particles();
    (0..q.len())
        .filter(|&i| q.kind[i] == Kind::Piston)
        .map(|i| (i, q.pos[i]))
        .collect()
}

/// The series piston goes exactly where its file says (linear interpolation, velocity = the
/// segment's slope, held after the last row), and the file is found next to the scene.
#[test]
fn series_piston_follows_its_file() {
    let rows = [(0.0, 0.0), (0.1, 0.01), (0.25, 0.04), (0.4, 0.05)];
    let dir = tempfile::tempdir().unwrap();
    let mut file = String::from("# t [s], displacement [m]\n");
    for (t, x) in rows {
        file += &format!("{t}, {x}\n");
    }
    std::fs::write(dir.path().join("paddle.csv"), file).unwrap();
    let (size, water, dp) = TANK;
    let text = common::tank(
        size,
        water,
        dp,
        0.6,
        "[wavemaker]\nstart = [0.05, 0.1]\nend = [0.05, 0.0]\ntop = 0.1\nmotion = \"series\"\nseries = \"paddle.csv\"\n",
    );
    let scene = dir.path().join("scene.toml");
    std::fs::write(&scene, text).unwrap();
    // Run from another folder: the path was anchored at the scene's.
    let p = prepare(&Source::File(scene), &[]).unwrap();
    let stored = p.scene.wavemaker.as_ref().unwrap().series.clone().unwrap();
    assert!(
        stored.is_absolute() && stored.ends_with("paddle.csv"),
        "{stored:?}"
    );
    assert!(p.text.contains(&*stored.to_string_lossy()));
    // V of eq. (6): the series' steepest slope (0.2 m/s) is below sqrt(2 g 0.2) = 1.98 m/s.
    assert!((p.derived.velocity - (2.0f64 * 9.81 * 0.2).sqrt()).abs() < 1e-12);
    let mut s = Solver::new(&p.scene.solver, p.generated);
    let base = paddle(&s);
    assert!(!base.is_empty());
    let exact = |t: f64| -> (f64, f64) {
        for w in rows.windows(2) {
            let ((t0, x0), (t1, x1)) = (w[0], w[1]);
            if t >= t0 && t < t1 {
                let slope = (x1 - x0) / (t1 - t0);
                return (x0 + slope * (t - t0), slope);
            }
        }
        (rows[3].1, 0.0)
    };
    let (mut steps, mut after) = (0, 0);
    while s.state().time < 0.6 {
        s.step(0.6);
        let t = s.state().time;
        let (d, v) = exact(t);
        let q = s.particles();
        for &(i, b) in &base {
            let dx = q.pos[i] - b;
            assert!((dx.x - d).abs() <= 1e-14, "t={t}: {} vs {d}", dx.x);
            assert_eq!((dx.y, dx.z), (0.0, 0.0));
            assert!(
                (q.vel[i].x - v).abs() <= 1e-13,
                "t={t}: {} vs {v}",
                q.vel[i].x
            );
            assert_eq!((q.vel[i].y, q.vel[i].z), (0.0, 0.0));
        }
        let (pd, pv) = s.piston();
        assert!((pd - d).abs() <= 1e-14 && (pv - v).abs() <= 1e-13);
        steps += 1;
        if t > 0.4 {
            after += 1;
        }
    }
    assert!(
        steps > 50 && after > 10,
        "{steps} steps, {after} after the file's end"
    );
    common::assert_losses(&s, 0, "series piston"); // measured: 0
}

/// A flap hinged on the tank floor: every paddle particle keeps its distance from the hinge
/// line and its position along it, and turns by exactly θ(t) = θ_max sin(2πt/T).
#[test]
fn flap_particles_turn_about_the_hinge() {
    let (size, water, dp) = TANK;
    let text = common::tank(
        size,
        water,
        dp,
        0.6,
        "[wavemaker]\nstart = [0.05, 0.1]\nend = [0.05, 0.0]\ntop = 0.1\nmotion = \"flap\"\namplitude = 0.1\nperiod = 0.5\n",
    );
    let p = common::scene(&text);
    let mut s = Solver::new(&p.scene.solver, p.generated);
    let base = paddle(&s);
    // Hinge: on the line x = 0.05 at depth 0.2 below the water's top 0.2, i.e. z = 0; axis y.
    let hinge = |q: Vec3| Vec3::new(q.x - 0.05, 0.0, q.z);
    let theta = |t: f64| 0.1 * (2.0 * std::f64::consts::PI * t / 0.5).sin();
    let mut worst: f64 = 0.0;
    let mut top_moved: f64 = 0.0;
    while s.state().time < 0.6 {
        s.step(0.6);
        let t = s.state().time;
        let q = s.particles();
        for &(i, b) in &base {
            let (r0, r) = (hinge(b), hinge(q.pos[i]));
            assert!((r.norm() - r0.norm()).abs() <= 1e-14, "t={t}: radius");
            assert_eq!(q.pos[i].y, b.y, "t={t}: along the hinge");
            if r0.norm() > 0.05 {
                // The angle turned towards +x, measured from the vertical.
                let turned = r.x.atan2(r.z) - r0.x.atan2(r0.z);
                worst = worst.max((turned - theta(t)).abs());
                // Velocity ω × r with ω = θ'·y: perpendicular to the radius.
                assert!(q.vel[i].dot(&r).abs() <= 1e-13, "t={t}");
            }
        }
        top_moved = top_moved.max(s.piston().0.abs());
    }
    assert!(worst < 1e-12, "angle error {worst:e} rad");
    // The reported displacement is the top's: arm (0.1 + 0.2 m) × sin θ_max at the peak.
    assert!(top_moved > 0.29 * 0.1f64.sin() && top_moved <= 0.3 * 0.1f64.sin() + 1e-12);
    common::assert_losses(&s, 0, "flap"); // measured: 0
}

/// Goring's piston in a tank scene: depth defaults to the water at the paddle, and the paddle
/// follows the law's trajectory.
#[test]
fn solitary_piston_in_a_scene() {
    let (size, water, dp) = TANK;
    let text = common::tank(
        size,
        water,
        dp,
        0.3,
        "[wavemaker]\nstart = [0.05, 0.1]\nend = [0.05, 0.0]\ntop = 0.1\nmotion = \"solitary\"\nheight = 0.04\n",
    );
    let p = common::scene(&text);
    let m = p.generated.wavemaker.as_ref().unwrap().motion.clone();
    let runup_state::Law::Solitary(sol) = m.law else {
        panic!("solitary law expected")
    };
    assert_eq!(sol.depth, 0.2);
    assert!((sol.c - (9.81f64 * 0.24).sqrt()).abs() < 1e-15);
    let mut s = Solver::new(&p.scene.solver, p.generated);
    let base = paddle(&s);
    while s.state().time < 0.3 {
        s.step(0.3);
        let t = s.state().time;
        let q = s.particles();
        let d = m.displacement(t);
        for &(i, b) in &base {
            assert!((q.pos[i].x - b.x - d).abs() <= 1e-14);
            assert_eq!(q.vel[i].x, m.velocity(t));
        }
    }
    assert!(m.displacement(0.3) > 0.0);
    common::assert_losses(&s, 0, "law piston"); // measured: 0
}

/// An elevation record next to the scene: the path is anchored at the scene's folder, the depth
/// defaults to the water at the paddle (0.2 m), `transfer` to `"long_wave"`, V of eq. (6) sees
/// the law's peak speed, and the paddle particles follow the law's trajectory exactly.
#[test]
fn elevation_piston_in_a_scene() {
    let dir = tempfile::tempdir().unwrap();
    let mut file = String::from("# t [s], eta [m]\n");
    for i in 0..=40 {
        let t = 0.01 * i as f64;
        let eta = 0.01 * (std::f64::consts::PI * t / 0.4).sin().powi(2);
        file += &format!("{t:.2} {eta:.6}\n");
    }
    std::fs::write(dir.path().join("eta.csv"), file).unwrap();
    let (size, water, dp) = TANK;
    let text = common::tank(
        size,
        water,
        dp,
        0.3,
        "[wavemaker]\nstart = [0.05, 0.1]\nend = [0.05, 0.0]\ntop = 0.1\nmotion = \"elevation\"\nseries = \"eta.csv\"\n",
    );
    let scene = dir.path().join("scene.toml");
    std::fs::write(&scene, text).unwrap();
    let p = prepare(&Source::File(scene), &[]).unwrap();
    let m = p.generated.wavemaker.as_ref().unwrap().motion.clone();
    let runup_state::Law::Elevation(rec) = &m.law else {
        panic!("elevation law expected")
    };
    assert_eq!(rec.depth, 0.2);
    assert_eq!(rec.transfer, runup_state::Transfer::LongWave);
    assert_eq!(rec.rows, 41);
    // Goring's law at the crest: c η/(d + η) with c = sqrt(g(d + η_max)), η = η_max = 0.01.
    let crest = (9.81f64 * 0.21).sqrt() * 0.01 / 0.21;
    assert!(
        (rec.peak_speed() / crest - 1.0).abs() < 1e-3,
        "{}",
        rec.peak_speed()
    );
    assert!(m
        .to_string()
        .starts_with("elevation piston (long-wave transfer"));
    assert!((p.derived.velocity - (2.0f64 * 9.81 * 0.2).sqrt()).abs() < 1e-12);
    let mut s = Solver::new(&p.scene.solver, p.generated);
    let base = paddle(&s);
    while s.state().time < 0.3 {
        s.step(0.3);
        let t = s.state().time;
        let q = s.particles();
        let d = m.displacement(t);
        for &(i, b) in &base {
            assert!((q.pos[i].x - b.x - d).abs() <= 1e-14);
            assert_eq!(q.vel[i].x, m.velocity(t));
        }
    }
    assert!(m.displacement(0.3) > 0.0);
    common::assert_losses(&s, 0, "law piston"); // measured: 0
}

fn check_error(extra: &str) -> String {
    let (size, water, dp) = TANK;
    let text = common::tank(size, water, dp, 0.3, extra);
    match prepare(
        &Source::Text {
            text,
            name: "s.toml".into(),
        },
        &[],
    ) {
        Ok(_) => panic!("accepted: {extra}"),
        Err(e) => format!("{e:#}"),
    }
}

#[test]
fn bad_wavemaker_keys_are_named() {
    let w = "[wavemaker]\nstart = [0.05, 0.1]\nend = [0.05, 0.0]\n";
    let e = check_error(&format!(
        "{w}motion = \"flap\"\namplitude = 0.1\nperiod = 1.0\nv_max = 1.0\n"
    ));
    assert!(
        e.contains("s.toml") && e.contains("wavemaker.v_max applies to motion = \"sinusoidal\""),
        "{e}"
    );
    let e = check_error(&format!("{w}f = 0.2\n"));
    assert!(e.contains("wavemaker.v_max: required"), "{e}");
    let e = check_error(&format!("{w}motion = \"wobble\"\n"));
    assert!(
        e.contains("wavemaker.motion") && e.contains("wobble"),
        "{e}"
    );
    let e = check_error(&format!(
        "{w}motion = \"series\"\nseries = \"/nonexistent/p.csv\"\n"
    ));
    assert!(
        e.contains("/nonexistent/p.csv") && e.contains("cannot read"),
        "{e}"
    );
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.txt");
    std::fs::write(&bad, "# t x\n0 0\n0.5 0.1\n0.5 0.2\n").unwrap();
    let e = check_error(&format!(
        "{w}motion = \"series\"\nseries = \"{}\"\n",
        bad.display()
    ));
    assert!(e.contains("bad.txt:4:") && e.contains("increas"), "{e}");
    let e = check_error(&format!("{w}motion = \"solitary\"\nheight = 0.5\n"));
    assert!(
        e.contains("wavemaker.height = 0.5") && e.contains("breaks"),
        "{e}"
    );
    // Elevation records: `transfer` on another motion, an unknown transfer, a missing record,
    // and η at or below the bed at the paddle (d = 0.2 m), named by file and line.
    let e = check_error(&format!("{w}v_max = 0.1\nf = 1.0\ntransfer = \"linear\"\n"));
    assert!(
        e.contains("wavemaker.transfer applies to motion = \"elevation\" only"),
        "{e}"
    );
    let e = check_error(&format!("{w}motion = \"elevation\"\n"));
    assert!(
        e.contains("wavemaker.series: required for motion = \"elevation\""),
        "{e}"
    );
    let rec = dir.path().join("eta.csv");
    std::fs::write(&rec, "0 0\n0.5 0.01\n1.0 -0.2\n1.5 0\n").unwrap();
    let e = check_error(&format!(
        "{w}motion = \"elevation\"\nseries = \"{}\"\ntransfer = \"quadratic\"\n",
        rec.display()
    ));
    assert!(
        e.contains("wavemaker.transfer") && e.contains("quadratic") && e.contains("long_wave"),
        "{e}"
    );
    let e = check_error(&format!(
        "{w}motion = \"elevation\"\nseries = \"{}\"\n",
        rec.display()
    ));
    assert!(e.contains("eta.csv:3:") && e.contains("−depth"), "{e}");
}

/// A settling run (`[solver.settle]`) holds the paddle at its pose at t = 0, at rest, then
/// starts the clock, the step count and the energy ledger at zero; the first step after it
/// moves the paddle by the law's displacement at t = dt, as in a run without settling.
#[test]
fn settling_holds_the_paddle_and_starts_the_clock_at_zero() {
    let (size, water, dp) = TANK;
    let wm =
        "[wavemaker]\nstart = [0.05, 0.1]\nend = [0.05, 0.0]\ntop = 0.1\nv_max = 0.2\nf = 2.0\n";
    let plain = common::scene(&common::tank(size, water, dp, 0.3, wm));
    let m = plain.generated.wavemaker.as_ref().unwrap().motion.clone();
    let rest = paddle(&Solver::new(&plain.scene.solver, plain.generated));
    let settled = common::scene(&common::tank(
        size,
        water,
        dp,
        0.3,
        &format!("{wm}[solver.settle]\ntime = 0.1\n"),
    ));
    let mut s = Solver::new(&settled.scene.solver, settled.generated);
    let st = s.settled().expect("settled");
    assert_eq!((st.time, st.rate), (0.1, 100.0));
    assert!(st.steps > 10, "{} steps", st.steps);
    assert!(st.final_speed < st.peak_speed, "{st:?}");
    let state = s.state();
    assert_eq!((state.time, state.step), (0.0, 0));
    assert_eq!(state.energy.paddle_work, 0.0);
    assert_eq!(state.energy.viscous_dissipation, 0.0);
    let q = s.particles();
    for (&(i, a), &(j, b)) in paddle(&s).iter().zip(&rest) {
        assert_eq!((i, a), (j, b), "the paddle moved while settling");
        assert_eq!(q.vel[i], Vec3::zeros());
    }
    let info = s.step(0.3);
    let q = s.particles();
    for &(i, b) in &rest {
        assert!((q.pos[i].x - b.x - m.displacement(info.dt)).abs() <= 1e-14);
        assert_eq!(q.vel[i].x, m.velocity(info.dt));
    }
    common::assert_losses(&s, 0, "settled paddle"); // measured: 0
}
