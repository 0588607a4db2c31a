//! `runup study`: a tiny study end to end (CSV, Markdown, PNGs, resume), and the convergence
//! of the dam-break front and the hydrostatic pressure with the particle spacing.

mod common;

use runup::study::{self, Options, Study};
use std::path::Path;
use std::process::Command;

/// A study file of the 2D still-water case (H = 0.4 m, tank 0.4 m wide) over `spacings`,
/// sampled from `from` to `to` s.
fn hydrostatic_study(spacings: &str, from: f64, to: f64) -> String {
    format!(
        r#"
name = "hydrostatic test"
[reference]
case = "hydrostatic"
from = {from}
to = {to}
samples = 3
[base.run]
end_time = 1.0
[base.particles]
setup = "tank"
dimensions = 2
fluid_spacing = 0.02
[base.particles.tank]
size = [0.4, 0.1, 0.5]
fluid = [ {{ min = [0.0, 0.0, 0.0], max = [0.4, 0.1, 0.4] }} ]
[base.solver]
preset = "debroux2001"

[base.solver.viscosity]
alpha = 0.1
[[sweep]]
name = "spacing"
vary = {{ "particles.fluid_spacing" = [{spacings}] }}
"#
    )
}

fn runup(args: &[&str]) -> (String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_runup"))
        .args(args)
        .output()
        .expect("runs");
    let (o, e) = (
        String::from_utf8_lossy(&out.stdout).to_string(),
        String::from_utf8_lossy(&out.stderr).to_string(),
    );
    assert!(out.status.success(), "runup {args:?} failed:\n{o}\n{e}");
    (o, e)
}

fn png_size(path: &Path) -> Option<(u32, u32)> {
    runup_writers::plot::png_size(&std::fs::read(path).ok()?)
}

/// Two runs end to end through the binary: study.csv has a header and one row per run with
/// the knob, counts, times and both metrics; study.md has the table; both PNGs are PNGs of
/// the figure size with content. A second invocation redoes nothing (the rows, wall times
/// included, are byte for byte the same), and a sweep extended by one value runs only it.
#[test]
fn tiny_study_writes_its_outputs_and_resumes_without_redoing() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("tiny.toml");
    std::fs::write(&file, hydrostatic_study("0.04, 0.0285714285714", 0.05, 0.1)).unwrap();
    let out = dir.path().join("out");
    let (o, _) = runup(&[
        "study",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.contains("2 runs made, 0 found"), "{o}");
    let csv = std::fs::read_to_string(out.join("study.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 3, "{csv}");
    let head: Vec<&str> = lines[0].split(',').collect();
    for col in [
        "id",
        "particles.fluid_spacing",
        "fluid",
        "steps",
        "wall_s",
        "cpu_s",
        "pressure_l2",
        "max_speed_rel",
    ] {
        assert!(head.contains(&col), "column {col} in {head:?}");
    }
    let col = |row: &str, name: &str| -> String {
        let k = head.iter().position(|h| *h == name).unwrap();
        row.split(',').nth(k).unwrap().to_string()
    };
    // 0.4 m / 0.04 m = 10 columns × 10 rows of fluid; 14 × 14 at H/14.
    assert_eq!(col(lines[1], "fluid"), "100");
    assert_eq!(col(lines[2], "fluid"), "196");
    for row in &lines[1..] {
        let l2: f64 = col(row, "pressure_l2").parse().unwrap();
        assert!(l2 > 0.0 && l2 < 0.2, "pressure_l2 {l2}");
        let wall: f64 = col(row, "wall_s").parse().unwrap();
        assert!(wall > 0.0);
        assert!(col(row, "steps").parse::<u64>().unwrap() > 100);
    }
    let md = std::fs::read_to_string(out.join("study.md")).unwrap();
    assert!(md.contains("| sweep | particles.fluid_spacing |"), "{md}");
    assert_eq!(md.matches("| spacing | 0.0").count(), 2, "{md}");
    for png in ["error_vs_wall.png", "error_vs_dp.png"] {
        let p = out.join(png);
        assert_eq!(png_size(&p), Some(study::report::FIGURE_SIZE), "{png}");
        assert!(
            std::fs::metadata(&p).unwrap().len() > 5000,
            "{png} has content"
        );
    }
    // Again: nothing is redone.
    let (o, _) = runup(&[
        "study",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.contains("0 runs made, 2 found"), "{o}");
    assert_eq!(std::fs::read_to_string(out.join("study.csv")).unwrap(), csv);
    // One more spacing: only it runs; the first two rows are kept as they were.
    std::fs::write(
        &file,
        hydrostatic_study("0.04, 0.0285714285714, 0.02", 0.05, 0.1),
    )
    .unwrap();
    let (o, _) = runup(&[
        "study",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.contains("1 runs made, 2 found"), "{o}");
    let csv2 = std::fs::read_to_string(out.join("study.csv")).unwrap();
    assert!(csv2.starts_with(&csv), "old rows kept:\n{csv}\n{csv2}");
    assert_eq!(csv2.lines().count(), 4);
}

/// A bad knob is refused before anything runs, naming the study file and the key.
#[test]
fn a_bad_knob_is_refused_with_its_key() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("bad.toml");
    std::fs::write(
        &file,
        hydrostatic_study("0.04", 0.05, 0.1).replace("particles.fluid_spacing", "solver.cfll"),
    )
    .unwrap();
    let e = Study::load(&file).unwrap_err();
    let msg = format!("{e:#}");
    assert!(msg.contains("bad.toml") && msg.contains("cfll"), "{msg}");
}

/// The hydrostatic profile converges: over H/10, H/14, H/20, H/28 the relative L2 error of
/// the pressure against the exact Tait profile falls at every refinement, with an observed
/// order above 1.5 (measured 2026-12-13: 0.0255, 0.0195, 0.0041, 0.0030 from 0.5 to 1.0 s,
/// order 2.32, r² 0.91, over these four; 1.78 over five levels to H/40 in
/// configs/studies/hydrostatic.toml).
#[test]
fn hydrostatic_pressure_error_falls_with_resolution() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("hydro.toml");
    std::fs::write(
        &file,
        hydrostatic_study("0.04, 0.0285714285714, 0.02, 0.0142857142857", 0.5, 1.0),
    )
    .unwrap();
    let st = Study::load(&file).unwrap();
    let o = study::run(
        &st,
        &Options {
            out: dir.path().join("out"),
            progress: false,
        },
    )
    .unwrap();
    let err: Vec<f64> = o.rows.iter().map(|r| r.metrics[0]).collect();
    println!("pressure L2 by dp: {err:?}");
    for w in err.windows(2) {
        assert!(w[1] < w[0], "error falls with dp: {err:?}");
    }
    let fit = o
        .fits
        .iter()
        .find(|f| f.metric == "pressure_l2")
        .and_then(|f| f.order)
        .expect("a fit over 4 spacings");
    println!("observed order {:.2} (r² {:.2})", fit.order, fit.r2);
    assert!(fit.order > 1.5, "observed order {}", fit.order);
}

/// Runs the shipped study `configs/studies/NAME` with its sweeps replaced by one over
/// `particles.fluid_spacing` = `spacings` (a TOML list's contents), in a temporary folder.
fn shipped_study_over_spacings(name: &str, spacings: &str) -> study::Outcome {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join(name);
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("configs/studies")
            .join(name),
    )
    .unwrap();
    let cut = text.find("\n[[sweep]]\n").unwrap() + 1;
    let text = format!(
        "{}[[sweep]]\nname = \"spacing\"\nvary = {{ \"particles.fluid_spacing\" = [{spacings}] }}\n",
        &text[..cut]
    );
    std::fs::write(&file, text).unwrap();
    let st = Study::load(&file).unwrap();
    study::run(
        &st,
        &Options {
            out: dir.path().join("out"),
            progress: false,
        },
    )
    .unwrap()
}

/// The dam-break front converges with resolution, and stays near the experiments.
///
/// 2D, a = 0.1 m, dp = a/8, a/12, a/16, a/24. Against Martin & Moyce the front error does
/// *not* fall with resolution (measured 5.8%, 3.6%, 5.7%, 9.1%: the refined front runs
/// further ahead of the experiment, whose gate and bed friction slowed theirs), so the bound
/// there is the level: below 15% at every spacing. Against the finest run (a/24) the front
/// series of the coarser runs converges: its relative RMS difference falls at every
/// refinement with an observed order above 0.8 (measured 2026-12-13: 11.2%, 5.3%, 3.6%,
/// order 1.64, r² 0.99; 2.0 against a/32 over four levels in configs/studies/dam_break.toml).
/// A difference from the finest run overstates the order as the levels near it; the bound is
/// half the measured order.
#[test]
fn dam_break_front_converges_with_resolution() {
    let o = shipped_study_over_spacings(
        "dam_break.toml",
        "0.0125, 0.00833333333333, 0.00625, 0.00416666666667",
    );
    for r in &o.rows {
        println!(
            "dp = {:.5}: MM {:.4}, KO {:.4}, {:.1} s",
            r.dp, r.metrics[0], r.metrics[1], r.wall_s
        );
        assert!(
            r.metrics[0] < 0.15 && r.metrics[1] < 0.15,
            "{:?}",
            r.metrics
        );
        // The loss budget: 0 (measured 0); `lost` counts every loss, non-finite included.
        assert_eq!(r.lost, 0);
    }
    let fit = o
        .fits
        .iter()
        .find(|f| f.metric.contains("vs finest"))
        .expect("self-convergence fit");
    println!("vs finest: {:?}, order {:?}", fit.points, fit.order);
    for w in fit.points.windows(2) {
        assert!(
            w[1].1 < w[0].1,
            "difference falls with dp: {:?}",
            fit.points
        );
    }
    let order = fit.order.expect("3 coarser spacings").order;
    assert!(order > 0.8, "observed order {order}");
}

/// `runup check --calibrate 3` times 3 steps of the generated scene and prints the projection
/// with how it was made; the library's numbers are consistent: the projected steps are the
/// end time over the calibration's mean dt (which, for still water at rest, is the first dt),
/// and the projected wall time is those steps × the measured time per step.
#[test]
fn check_calibrate_projects_the_wall_time_from_timed_steps() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("still.toml");
    let text = hydrostatic_study("0.04", 0.0, 0.0);
    let base = &text[text.find("[base.run]").unwrap()..text.find("[[sweep]]").unwrap()];
    std::fs::write(&scene, base.replace("[base.", "[")).unwrap();
    let (o, _) = runup(&[
        "check",
        scene.to_str().unwrap(),
        "--calibrate",
        "3",
        "--threads",
        "1",
    ]);
    assert!(
        o.contains("projected wall time to 1 s: ≈")
            && o.contains("a projection, not a measurement: 3 timed steps"),
        "{o}"
    );
    let p = runup_scene::prepare(&runup_scene::Source::File(scene), &[]).unwrap();
    let first_dt = runup_solver::Solver::new(&p.scene.solver, p.generated.clone())
        .state()
        .dt;
    let c = study::calibrate(&p, 3, 1).unwrap();
    assert_eq!(c.steps, 3);
    assert!(
        (c.mean_dt / first_dt - 1.0).abs() < 0.01,
        "{c:?} vs {first_dt}"
    );
    assert_eq!(c.projected_steps, (1.0 / c.mean_dt).ceil());
    assert!((c.projected_wall_s - c.projected_steps * c.s_per_step).abs() < 1e-9);
    let (c_s, v) = (p.derived.sound_speed, p.derived.velocity);
    assert_eq!(
        c.projected_steps_flowing,
        (c.projected_steps * (c_s + 2.0 * v) / c_s).ceil()
    );
    assert!(o.contains("once it moves at 2 V"), "{o}");
    assert!(c.s_per_step > 0.0 && c.projected_idle_s > 0.0);
}

/// SIGTERM (as Ctrl-C's SIGINT) stops a study within a step: it exits 143 saying it was
/// interrupted and how to resume, well before the run would have ended (the runup study at
/// d/40 takes minutes). A second signal would end it at once.
#[test]
fn a_study_stops_on_sigterm() {
    let dir = tempfile::tempdir().unwrap();
    let study = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/studies/runup.toml");
    let child = Command::new(env!("CARGO_BIN_EXE_runup"))
        .args(["study", study, "--out"])
        .arg(dir.path())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let (took, out) = common::sigterm_after(child, std::time::Duration::from_secs(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(took.as_secs_f64() < 20.0, "took {took:?}");
    assert_eq!(out.status.code(), Some(143), "128 + SIGTERM: {err}");
    assert!(
        err.contains("interrupted") && err.contains("resumes"),
        "{err}"
    );
}

/// Solitary-wave runup on the 1:3 beach of `configs/studies/runup.toml` (H/d = 0.15, not
/// breaking) with the scene defaults, at d/10 and d/20: the runup approaches Synolakis' (1987)
/// law R/d = 2.831 √(cot β) (H/d)^{5/4} = 0.458 as dp falls and is within 10% of it at d/20
/// (measured 2026-12-24: R/d 0.354 and 0.442, −23% and −3.5%; 0.448 at d/40). Particle-loss
/// budget: none.
#[test]
fn solitary_runup_approaches_synolakis_law() {
    let o = shipped_study_over_spacings("runup.toml", "0.02, 0.01");
    for r in &o.rows {
        println!(
            "dp = {}: R/d = {:.3} (law {:.3}), error {:.3}, {:.1} s",
            r.dp, r.metrics[1], r.metrics[2], r.metrics[0], r.wall_s
        );
        assert!(r.metrics.iter().all(|m| m.is_finite()), "{:?}", r.metrics);
        // The loss budget: 0 (measured 0); `lost` counts every loss, non-finite included.
        assert_eq!(r.lost, 0, "dp = {}: particles lost", r.dp);
    }
    let err: Vec<f64> = o.rows.iter().map(|r| r.metrics[0]).collect();
    assert!(err[1] < err[0], "the error falls with dp: {err:?}");
    assert!(err[1] < 0.10, "d/20: {:.1}% from the law", 100.0 * err[1]);
}
