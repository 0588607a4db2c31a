//! The diagnostics stage end to end: the energy budget closes on a piston tank, gauges read
//! still water's level, and every run ends with valid figures and a report of its numbers.

mod common;

use runup::pipeline::{run, RunOptions};
use runup_writers::plot::png_size;
use runup_writers::{read_gauges_csv, CHART_SIZE, INUNDATION_LAYERS, MAP_SIZE};
use std::path::Path;

/// Columns of diagnostics.csv by name.
fn column(dir: &Path, name: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(dir.join("diagnostics.csv")).unwrap();
    let mut lines = text.lines();
    let at = lines
        .next()
        .unwrap()
        .split(',')
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    lines
        .map(|l| l.split(',').nth(at).unwrap().parse().unwrap())
        .collect()
}

/// The piston tank of stages/solver/tests/piston.rs (paddle 0.4 m/s for 0.4 s, 0.6 s run), with a gauge.
///
/// Energy budget, with the defaults a user gets (Fourtakas diffusion, extrapolated walls):
/// |E(0) + W − D − E(t)| stays below 5% of the paddle work at every diagnostics row, E = KE +
/// PE + Tait internal energy of the fluid (extrapolated walls hold none), D the viscous
/// dissipation plus what the diffusion and the walls take out (the solver's own test,
/// stages/solver/tests/piston.rs, measures 1.8% at every step; 11.7% before the ledger
/// counted the diffusion and the walls). The paddle work is the only source, so a budget
/// without it would miss by 100%.
///
/// Report: energy.png, wave_speed.png, energy_budget.png and gauges.png are PNGs of
/// CHART_SIZE (IHDR), the four inundation maps (over the tank floor) of MAP_SIZE, and
/// report.md quotes the run's final paddle work, dissipation and residual as measured.
#[test]
fn energy_budget_closes_and_the_report_quotes_it() {
    let text = common::tank(
        [1.0, 0.1, 0.4],
        [[0.1, 0.0, 0.0], [1.0, 0.1, 0.2]],
        0.025,
        0.6,
        "[wavemaker]\nstart = [0.05, 0.1]\nend = [0.05, 0.0]\nv_max = 0.4\nf = 2.5\n\
         stop_time = 0.4\ntop = 0.1\n\n\
         [diagnostics]\ngauges = [ { name = \"mid\", xy = [0.6, 0.05] } ]\n",
    );
    let dir = tempfile::tempdir().unwrap();
    let mut o = RunOptions::new(dir.path());
    o.threads = 2;
    let ran = run(common::scene(&text), o).unwrap();
    common::assert_losses(
        &ran.losses,
        0,
        "energy_budget_closes_and_the_report_quotes_it",
    ); // measured: 0
    let d = dir.path();
    let work = column(d, "paddle_work");
    let diss = column(d, "dissipated");
    let res = column(d, "budget_residual");
    let w_end = *work.last().unwrap();
    let worst = res.iter().copied().fold(0.0, f64::max);
    println!(
        "paddle work {w_end:.4e} J, dissipated {:.4e} J, worst residual {worst:.4e} J = {:.2}%",
        diss.last().unwrap(),
        100.0 * worst / w_end
    );
    assert!(w_end > 0.0 && *diss.last().unwrap() > 0.0);
    assert_eq!(res[0], 0.0, "the budget starts from the first row");
    assert!(worst < 0.05 * w_end, "residual {worst} J of {w_end} J");
    // The kinetic energy about each 2h cell's mean velocity is part of the kinetic energy
    // (KE = the cells' mean flow's + it), and once the paddle pushes at speed (t ≥ 0.2 s,
    // past the start's transient, where the lattice settles: up to 34%) the wave it makes
    // holds most of the energy: the particle scale's share measured 5.7–15.4% after 0.2 s, a
    // tank four particles wide.
    let t = column(d, "sim_time");
    let ke = column(d, "kinetic_energy");
    let fluct = column(d, "fluctuating_kinetic_energy");
    for (k, f) in ke.iter().zip(&fluct) {
        assert!(
            f.is_finite() && *f >= 0.0 && *f <= k * (1.0 + 1e-12),
            "{f} of {k} J"
        );
    }
    let noisy = (0..t.len())
        .filter(|&i| t[i] >= 0.2)
        .map(|i| fluct[i] / ke[i])
        .fold(0.0, f64::max);
    println!(
        "particle-scale KE after 0.2 s: at most {:.2}% of KE",
        100.0 * noisy
    );
    assert!(noisy < 0.2, "particle-scale KE {:.1}% of KE", 100.0 * noisy);
    // The gauge sees the wave: its elevation leaves still water (0.2 m) by more than dp/2.
    let g = read_gauges_csv(&d.join("gauges.csv")).unwrap();
    assert_eq!(g[0].0, "mid");
    let dev = g[0]
        .1
        .iter()
        .map(|r| (r[1] - 0.2).abs())
        .fold(0.0, f64::max);
    assert!(dev > 0.0125, "gauge departure {dev} m");

    for name in ["energy", "wave_speed", "energy_budget", "gauges"] {
        let bytes = std::fs::read(d.join(format!("{name}.png"))).unwrap();
        assert_eq!(png_size(&bytes), Some(CHART_SIZE), "{name}.png");
    }
    for (stem, _, _) in INUNDATION_LAYERS {
        let bytes = std::fs::read(d.join(format!("{stem}.png"))).unwrap();
        assert_eq!(png_size(&bytes), Some(MAP_SIZE), "{stem}.png");
        assert!(d.join(format!("{stem}.asc")).exists());
    }
    let report = std::fs::read_to_string(d.join("report.md")).unwrap();
    for needle in [
        format!("Paddle work: {w_end:.4e} J"),
        format!("extrapolated walls): {:.4e} J", diss.last().unwrap()),
        format!("{:.4e} J at the end", res.last().unwrap()),
        format!("at the end: {:.4e} J", fluct.last().unwrap()),
        "m/s of the resolved flow".to_string(),
        "| mid |".to_string(),
        "(energy.png)".to_string(),
        "(inundation_arrival.png)".to_string(),
    ] {
        assert!(
            report.contains(&needle),
            "report.md lacks {needle:?}:\n{report}"
        );
    }
}

/// Still water in a tank (dp = 2 cm, surface at 0.2 m): every sample of a gauge in the
/// middle reads the still level within dp/10 (the φ = ½ crossing of a lattice lies at its top
/// layer plus dp/2; measured 0.03 dp), and one half a spacing from a wall within dp/2
/// (measured 0.28 dp: within 2h of a wall φ lacks the wall's share above the bed, so it
/// crosses ½ early).
#[test]
fn gauges_read_still_water_level_within_a_fraction_of_dp() {
    let dp = 0.02;
    let text = common::tank(
        [0.4, 0.1, 0.3],
        [[0.0, 0.0, 0.0], [0.4, 0.1, 0.2]],
        dp,
        0.3,
        "[diagnostics]\ngauges = [ { name = \"mid\", xy = [0.2, 0.05] }, \
         { name = \"wall\", xy = [0.01, 0.05] } ]\n",
    );
    let dir = tempfile::tempdir().unwrap();
    let ran = run(common::scene(&text), RunOptions::new(dir.path())).unwrap();
    common::assert_losses(
        &ran.losses,
        0,
        "gauges_read_still_water_level_within_a_fraction_of_dp",
    ); // measured: 0
    let g = read_gauges_csv(&dir.path().join("gauges.csv")).unwrap();
    assert_eq!(g.len(), 2);
    for (name, rows) in &g {
        assert!(rows.len() >= 40, "{name}: {} samples", rows.len());
        let worst = rows.iter().map(|r| (r[1] - 0.2).abs()).fold(0.0, f64::max);
        println!(
            "{name}: worst |eta - 0.2| = {worst:.5} m = {:.3} dp",
            worst / dp
        );
        let tol = if name == "mid" { 0.1 * dp } else { 0.5 * dp };
        assert!(worst < tol, "{name}: {worst} m off");
        for r in rows {
            assert!((r[2] - r[1]).abs() < 1e-12, "depth = eta − bed (bed 0)");
        }
    }
}
