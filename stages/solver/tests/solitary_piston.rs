//! A 2D flume with Goring's solitary-wave piston (issue #6): the wave's height and celerity
//! match the target, and a damping zone at the far end absorbs it.

use runup_testkit as common;

use runup_solver::Solver;
use runup_state::Kind;

/// Target from `../shared/data/analytic/analytic_reference_values.txt` (first-order
/// Boussinesq solitary wave): d = 0.15 m, H = 0.045 m (H/d = 0.3), c = sqrt(g(d+H)) =
/// 1.383094 m/s.
const D: f64 = 0.15;
const H: f64 = 0.045;
const C: f64 = 1.383094;

/// Free-surface elevation at x: the highest fluid particle within dp/2 of x, plus dp/2 (a
/// particle's centre lies half a spacing below the surface it represents), minus d.
fn gauge(s: &Solver, x: f64, dp: f64) -> f64 {
    let q = s.particles();
    (0..q.len())
        .filter(|&i| q.kind[i] == Kind::Fluid && (q.pos[i].x - x).abs() < 0.5 * dp)
        .map(|i| q.pos[i].z)
        .fold(f64::MIN, f64::max)
        + 0.5 * dp
        - D
}

/// Runs the flume (4.5 m, paddle at x = 0.1 m, dp = d/15) to t = 6.5 s, recording the two
/// gauges at x = 1.0 and 2.0 m; `damping` adds a zone over the last 1.5 m (κ = 5/s: long and
/// gentle, since a short strong zone reflects the wave itself).
fn flume(damping: bool) -> (Vec<(f64, f64, f64)>, f64) {
    let dp = D / 15.0;
    let len = 4.5;
    let extra = format!(
        "[wavemaker]\nmotion = \"solitary\"\nstart = [0.1, 0.1]\nend = [0.1, 0.0]\n\
         height = {H}\ntop = 0.1\n\
         [solver.viscosity]\nalpha = 0.01\n\
         [solver.density_diffusion]\nmodel = \"fourtakas\"\n{}",
        if damping {
            format!(
                "[[solver.damping]]\nmin = [{}, -1.0, -1.0]\nmax = [{}, 1.0, 1.0]\n\
                 direction = \"+x\"\nstrength = 5.0\n",
                len - 1.5,
                len + 1.0
            )
        } else {
            String::new()
        }
    );
    let text = common::tank(
        [len, 0.1, 0.4],
        [[0.0, 0.0, 0.0], [len, 0.1, D]],
        dp,
        5.0,
        &extra,
    )
    .replace("setup = \"tank\"", "setup = \"tank\"\ndimensions = 2");
    let p = common::scene(&text);
    let mut s = Solver::new(&p.scene.solver, p.generated);
    let mut rec = Vec::new();
    let mut next = 0.0;
    while s.state().time < 6.5 {
        s.step(6.5);
        if s.state().time >= next {
            rec.push((s.state().time, gauge(&s, 1.0, dp), gauge(&s, 2.0, dp)));
            next += 0.01;
        }
    }
    common::assert_losses(&s, 0, &format!("solitary piston, damping {damping}")); // measured: 0
    (rec, dp)
}

/// Height: the peak at each gauge is within 15% of H (measured values printed; SPH at 15
/// particles per depth loses some height to numerical dissipation). Celerity: the crest's
/// travel time between the gauges (each passage midway between the half-height crossings)
/// gives c within 5% of sqrt(g(d+H)). Measured with the default walls: 100.3% and 95.5% of H
/// (DBC walls 97.8% and 90.0%); crest to crest c = 1.299 m/s (−6.1%; DBC 1.334), the
/// half-height clock of the runup gauges 1.367 (−1.2%; DBC 1.365). Damping: without a zone the wave reflects off the end
/// wall and returns to gauge 2 at 73.5% of H (it has travelled 5 m more and run up the wall;
/// DBC walls 55.5%); with the 1.5 m zone it returns at 44.7% of H (DBC 31.7%). Bounds: ≥ 45%
/// of H without, and below 0.7× that with the zone. This zone absorbs ~2/3 of the returning
/// wave's energy, not all of it:
/// a sharper or shorter zone reflected more (κ = 20/s over 0.8 m: 44% of H); tuning it is
/// open work.
#[test]
fn solitary_wave_height_celerity_and_damping() {
    let (rec, _) = flume(false);
    // First passage: the peak before t = 3 s at each gauge.
    let peak = |k: usize, t0: f64, t1: f64| {
        rec.iter()
            .filter(|r| r.0 >= t0 && r.0 < t1)
            .map(|r| (if k == 1 { r.1 } else { r.2 }, r.0))
            .fold((f64::MIN, 0.0), |a, b| if b.0 > a.0 { b } else { a })
    };
    let (h1, t1) = peak(1, 0.0, 3.0);
    let (h2, t2) = peak(2, 0.0, 3.0);
    // The crest passes midway between the two half-height crossings (linearly interpolated):
    // the arg max of a flat-topped crest sampled every 0.01 s is a poor clock.
    let passage = |k: usize, h: f64| {
        let v: Vec<(f64, f64)> = rec
            .iter()
            .filter(|r| r.0 < 3.0)
            .map(|r| (r.0, if k == 1 { r.1 } else { r.2 }))
            .collect();
        let cross = |i: usize| {
            let ((ta, ea), (tb, eb)) = (v[i - 1], v[i]);
            ta + (0.5 * h - ea) / (eb - ea) * (tb - ta)
        };
        let up = (1..v.len())
            .find(|&i| v[i].1 >= 0.5 * h)
            .expect("the wave arrives");
        let down = (up..v.len())
            .find(|&i| v[i].1 < 0.5 * h)
            .expect("and passes");
        0.5 * (cross(up) + cross(down))
    };
    let c = 1.0 / (passage(2, h2) - passage(1, h1));
    println!(
        "gauge 1: peak {h1:.4} m at {t1:.2} s; gauge 2: peak {h2:.4} m at {t2:.2} s; \
         celerity {c:.3} m/s (crest to crest {:.3}; target {C}), heights {:.1}% and {:.1}% \
         of H",
        1.0 / (t2 - t1),
        100.0 * h1 / H,
        100.0 * h2 / H
    );
    assert!((h1 - H).abs() < 0.15 * H, "gauge 1 height {h1} vs {H}");
    assert!((h2 - H).abs() < 0.15 * H, "gauge 2 height {h2} vs {H}");
    assert!((c - C).abs() < 0.05 * C, "celerity {c} vs {C}");
    // The reflection returns to gauge 2 after travelling 2 × 2.5 m: the window is ±0.4 s
    // about that instant.
    let back = t2 + 5.0 / C;
    let (r_wall, _) = peak(2, back - 0.4, back + 0.4);
    let (damped, _) = flume(true);
    let r_damped = damped
        .iter()
        .filter(|r| r.0 >= back - 0.4 && r.0 < back + 0.4)
        .map(|r| r.2)
        .fold(f64::MIN, f64::max);
    println!(
        "returning wave at gauge 2: {:.1}% of H without damping, {:.1}% with",
        100.0 * r_wall / H,
        100.0 * r_damped / H
    );
    assert!(r_wall > 0.45 * H, "the wall reflects: {r_wall}");
    assert!(
        r_damped < 0.7 * r_wall,
        "the damping zone absorbs: {r_damped} vs {r_wall}"
    );
}
