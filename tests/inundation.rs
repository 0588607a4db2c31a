//! Inundation maps against the Ritter dam break, and across a resume.

mod common;

use runup_dem::Dem;
use runup_diagnostics::Inundation;
use runup_solver::Solver;
use runup_state::Kind;

/// A reservoir of depth h0 = 0.1 m and length 0.4 m released onto a dry flat floor 1.2 m
/// long (3D slab, 4 dp wide, dp = h0/10), the inundation grid (cells of 2 dp, all land)
/// sampled every 0.01 s.
///
/// Ritter's solution (frictionless, infinitely long reservoir — true here until the
/// rarefaction reaches the back wall at t = L/sqrt(g h0) = 0.40 s) puts the wet/dry tip at
/// x − L = 2·sqrt(g h0)·t, behind which the depth is h = (2c − x/t)²/(9g), c = sqrt(g h0). A
/// cell counts as wet once its water is `wet_depth` = dp/2 deep, so what the arrival times
/// trace is Ritter's contour h = dp/2, which moves at x/t = 2c − 3·sqrt(g·dp/2) (1.316 m/s
/// here, 0.66 of the tip's 2c = 1.981 m/s). Bounds, measured and why:
/// - the arrival time increases with distance along the plain (a front, not noise);
/// - the front speed fitted to arrival vs distance over 0.1–0.3 m beyond the dam is within
///   15% of the speed of Ritter's dp/2 contour (measured: 1.387 m/s, +5.4%; 0.70 × the tip
///   speed 2c), and below the tip speed 2c;
/// - no cell is wet before Ritter's tip could reach it (less one sample and the kernel's
///   reach 2h);
/// - cells the water never reached (beyond the farthest fluid particle plus 2h) are never
///   wet and have zero time wet; cells behind the front (by 2h) are wet.
#[test]
fn dam_break_arrival_follows_the_ritter_front_and_dry_cells_stay_dry() {
    let (h0, length, plain) = (0.1, 0.4, 1.2);
    let dp = h0 / 10.0;
    let width = 4.0 * dp;
    let text = common::tank(
        [plain, width, 2.0 * h0],
        [[0.0, 0.0, 0.0], [length, width, h0]],
        dp,
        1.0,
        "[solver.viscosity]\nalpha = 0.02\n",
    );
    let p = common::scene(&text);
    let cfg = p.scene.solver.clone();
    let mut s = Solver::new(&cfg, p.generated);
    let h = s.derived().h;
    let cell = 2.0 * dp;
    let floor = Dem::from_fn(
        (plain / cell).round() as usize,
        (width / cell).round() as usize,
        cell,
        |_, _| 0.0,
    );
    // Sea level below the floor: every cell is land.
    let mut inu = Inundation::new(&floor, -1.0, cell, h, 0.5 * dp);
    let interval = 0.01;
    let t_end = 0.3;
    let mut next = 0.0;
    while s.state().time < t_end {
        if s.state().time >= next - 1e-12 {
            inu.sample(&s.snapshot());
            next += interval;
        }
        s.step(t_end);
    }
    inu.sample(&s.snapshot());
    common::assert_losses(&s, 0, "dam break inundation"); // measured: 0
    let m = inu.maps();
    let c0 = 2.0 * (9.81 * h0).sqrt();
    let q = s.particles();
    let front = (0..q.len())
        .filter(|&i| q.kind[i] == Kind::Fluid)
        .map(|i| q.pos[i].x)
        .fold(0.0, f64::max);
    println!(
        "front at t = {t_end}: x = {front:.3} m (Ritter {:.3} m)",
        length + c0 * t_end
    );
    // Centre-line row 0: (distance beyond the dam, arrival).
    let mut pts = Vec::new();
    for c in 0..m.grid.ncols {
        let x = m.grid.x(c);
        let a = m.arrival[c];
        if x > length && a.is_finite() {
            pts.push((x - length, a));
        }
        if x < length {
            assert_eq!(a, 0.0, "the reservoir is wet from the start (x = {x})");
        }
        if x > front + 2.0 * h {
            assert!(
                a.is_nan(),
                "cell at x = {x} beyond the water is marked wet at {a}"
            );
            assert_eq!(m.time_wet[c], 0.0);
            assert!(m.max_depth[c].is_nan());
        } else if x < front - 2.0 * h {
            assert!(a.is_finite(), "cell at x = {x} behind the front is dry");
        }
        if a.is_finite() {
            let ritter = ((x - length - 2.0 * h) / c0).max(0.0);
            assert!(
                a >= ritter - interval,
                "x = {x}: wet at {a} s, before Ritter's {ritter} s"
            );
        }
    }
    for w in pts.windows(2) {
        assert!(w[1].1 >= w[0].1, "arrival decreases: {w:?}");
    }
    let fit: Vec<_> = pts.iter().filter(|p| p.0 >= 0.1 && p.0 <= 0.3).collect();
    assert!(fit.len() >= 8, "the front crossed 0.1–0.3 m: {pts:?}");
    let n = fit.len() as f64;
    let (mx, mt) = (
        fit.iter().map(|p| p.0).sum::<f64>() / n,
        fit.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxt: f64 = fit.iter().map(|p| (p.0 - mx) * (p.1 - mt)).sum();
    let sxx: f64 = fit.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let speed = sxx / sxt;
    let contour = c0 - 3.0 * (9.81 * 0.5 * dp).sqrt();
    println!(
        "front speed from arrival times {speed:.3} m/s = {:.3} × Ritter's h = dp/2 contour \
         ({contour:.3} m/s), {:.3} × Ritter's tip 2·sqrt(g h0) = {c0:.3} m/s",
        speed / contour,
        speed / c0
    );
    for p in &pts {
        println!(
            "x − L = {:.3} m: arrival {:.3} s (Ritter {:.3} s)",
            p.0,
            p.1,
            p.0 / c0
        );
    }
    assert!(
        (speed / contour - 1.0).abs() < 0.15 && speed < c0,
        "front speed {speed} m/s vs Ritter's dp/2 contour {contour} m/s (tip {c0} m/s)"
    );
}

/// A small dam break in a tank, with the inundation maps over its floor: a run stopped at
/// 0.15 s and resumed from its checkpoint writes the same maps (ESRI ASCII grids, byte for
/// byte) as the run that never stopped; the accumulators travel in the checkpoint's
/// `inundation` section. The front moves during both halves, so arrival times are set in each.
#[test]
fn resumed_run_continues_the_inundation_maps() {
    use runup::pipeline::{run, RunOptions};
    use runup_writers::{newest_checkpoint, read_checkpoint, INUNDATION_LAYERS};
    let text = common::tank(
        [0.5, 0.05, 0.2],
        [[0.0, 0.0, 0.0], [0.1, 0.05, 0.1]],
        0.0125,
        0.3,
        "[solver.viscosity]\nalpha = 0.02\n\n[diagnostics.inundation]\ninterval = 0.01\n",
    );
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let ran = run(common::scene(&text), RunOptions::new(&a)).unwrap();
    common::assert_losses(&ran.losses, 0, "resumed_run_continues_the_inundation_maps"); // measured: 0
    let mut o = RunOptions::new(&b);
    o.until = Some(0.15);
    let ran = run(common::scene(&text), o).unwrap();
    common::assert_losses(&ran.losses, 0, "resumed_run_continues_the_inundation_maps"); // measured: 0
    let ck = read_checkpoint(&newest_checkpoint(&b).unwrap()).unwrap();
    assert!(ck.sections.iter().any(|(n, _)| n == "inundation"));
    let mut o = RunOptions::new(&b);
    o.resume = Some(ck);
    let ran = run(common::scene(&text), o).unwrap();
    common::assert_losses(&ran.losses, 0, "resumed_run_continues_the_inundation_maps"); // measured: 0
    for (stem, _, _) in INUNDATION_LAYERS {
        let read = |d: &std::path::Path| std::fs::read_to_string(d.join(format!("{stem}.asc")));
        let (x, y) = (read(&a).unwrap(), read(&b).unwrap());
        assert_eq!(x, y, "{stem}.asc differs after a resume");
        if stem == "inundation_arrival" {
            let arrivals: Vec<f64> = x
                .lines()
                .skip(6)
                .flat_map(|l| l.split(' ').map(|v| v.parse::<f64>().unwrap()))
                .filter(|&v| v != -9999.0)
                .collect();
            let late = arrivals.iter().filter(|&&t| t > 0.15).count();
            let early = arrivals.iter().filter(|&&t| t > 0.0 && t <= 0.15).count();
            assert!(
                early > 0 && late > 0,
                "front moves in both halves: {arrivals:?}"
            );
            assert!(
                x.lines().skip(6).any(|l| l.contains("-9999")),
                "some cells stay dry"
            );
        }
    }
}
