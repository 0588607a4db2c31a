//! The calibrated paper scene, coarse: the built-in default scene (`configs/default.toml`,
//! which is `configs/debroux2001.toml` at a coarser spacing) over its first 12 s, against the
//! values Debroux, Prakash & Cleary (2001) state for Fig. 4 and 5 (their text, section
//! "Results and Discussion"): the kinetic energy peaks at ≈ 3.2·10¹³ J at ≈ 5 s, the potential
//! energy at ≈ 4·10¹³ J at ≈ 10 s, the average wave speed sqrt(2 KE / M) peaks at ≈ 15 m/s
//! at 5 s. How the paddle was calibrated: docs/paper.md ("The paddle, calibrated").

mod common;

use runup::pipeline::{run, RunOptions};
use runup_scene::{prepare, Source};
use std::path::Path;

/// (time, value) of a diagnostics.csv column.
fn series(dir: &Path, name: &str) -> Vec<(f64, f64)> {
    let text = std::fs::read_to_string(dir.join("diagnostics.csv")).unwrap();
    let mut lines = text.lines();
    let names: Vec<&str> = lines.next().unwrap().split(',').collect();
    let at = |n: &str| names.iter().position(|c| *c == n).unwrap();
    let (t, v) = (at("sim_time"), at(name));
    lines
        .map(|l| {
            let c: Vec<f64> = l
                .split(',')
                .map(|x| x.parse().unwrap_or(f64::NAN))
                .collect();
            (c[t], c[v])
        })
        .collect()
}

/// The largest value and its time.
fn peak(s: &[(f64, f64)]) -> (f64, f64) {
    s.iter()
        .copied()
        .fold((f64::NAN, f64::MIN), |a, b| if b.1 > a.1 { b } else { a })
}

/// Bounds, the paper's values as targets, each as tight as the coarse scene allows (measured
/// 2026-12-24 beside them; never wider than ±40%): the KE peak of the stroke (t ≤ 10 s)
/// 3.98·10¹³ J (+24%, bound ±30%) at 6.5 s (bound 5 ± 2 s), the PE peak 3.39·10¹³ J (−15%,
/// bound ±25%) at 9.5 s (bound 10 ± 1.5 s), the wave speed at 5 s 15.2 m/s (+1%, bound ±10%).
/// The report tabulates the reference and summary.json carries its RMS difference. Loss
/// budget 0 (measured 0 to 12 s; the first particle is lost at 58.7 s).
#[test]
fn the_default_scene_follows_the_papers_first_12_s() {
    let scene = prepare(&Source::Builtin, &["run.frame_interval=0".to_string()]).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut o = RunOptions::new(dir.path());
    o.threads = 2;
    o.until = Some(12.0);
    let ran = run(scene, o).unwrap();
    common::assert_losses(
        &ran.losses,
        0,
        "the_default_scene_follows_the_papers_first_12_s",
    );
    let d = dir.path();
    for c in ["kinetic_energy", "potential_energy", "wave_speed"] {
        assert!(series(d, c).iter().all(|(_, v)| v.is_finite()), "{c}");
    }
    let stroke: Vec<(f64, f64)> = series(d, "kinetic_energy")
        .into_iter()
        .filter(|(t, _)| *t <= 10.0)
        .collect();
    let (t_ke, ke) = peak(&stroke);
    let (t_pe, pe) = peak(&series(d, "potential_energy"));
    let ws = series(d, "wave_speed");
    let ws5 = ws.iter().find(|(t, _)| *t >= 5.0).unwrap().1;
    println!(
        "KE {ke:.3e} J at {t_ke} s, PE {pe:.3e} J at {t_pe} s, wave speed at 5 s {ws5:.2} m/s"
    );
    let within = |v: f64, target: f64, tol: f64| (v / target - 1.0).abs() <= tol;
    assert!(
        within(ke, 3.2e13, 0.30),
        "KE peak {ke:.3e} J, paper 3.2e13 J"
    );
    assert!((t_ke - 5.0).abs() <= 2.0, "KE peak at {t_ke} s, paper 5 s");
    assert!(within(pe, 4.0e13, 0.25), "PE peak {pe:.3e} J, paper 4e13 J");
    assert!(
        (t_pe - 10.0).abs() <= 1.5,
        "PE peak at {t_pe} s, paper 10 s"
    );
    assert!(
        within(ws5, 15.0, 0.10),
        "wave speed at 5 s {ws5:.2} m/s, paper 15 m/s"
    );
    let report = std::fs::read_to_string(d.join("report.md")).unwrap();
    assert!(report.contains("## Against the reference"), "{report}");
    assert!(
        report.contains("| kinetic_energy | 5 | 3.200e13 |"),
        "{report}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
    let rms = summary["reference_rms_relative"].as_f64().unwrap();
    assert!(rms > 0.0 && rms < 0.25, "reference_rms_relative {rms}");
}
