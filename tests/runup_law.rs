//! Solitary-wave runup on a 1:3 plane beach against Synolakis' (1987) non-breaking law, the
//! shipped study `configs/studies/runup.toml` at its coarsest spacing (d/10).

use std::process::Command;

/// The study at d/10 only (its base scene as shipped: extrapolated, free-slip walls), run by
/// the binary. R/d measured 0.333 against the law's 0.4575 (−27%; −17% at d/20 and −12% at
/// d/40, docs/accuracy.md, Laboratory validation): the band [0.30, 0.37] holds it within ±10%
/// of itself, so a change that holds the sheet back again (the default walls give 0.044) fails. The run's
/// particle-loss budget: none; every metric finite.
#[test]
fn solitary_runup_on_a_plane_beach_at_d10() {
    let root = env!("CARGO_MANIFEST_DIR");
    let text = std::fs::read_to_string(format!("{root}/configs/studies/runup.toml")).unwrap();
    let base = &text[..text.find("[[sweep]]").expect("the study has sweeps")];
    let study = format!(
        "{base}[[sweep]]\nname = \"spacing\"\nvary = {{ \"particles.fluid_spacing\" = [0.02] }}\n"
    );
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("runup.toml");
    std::fs::write(&file, study).unwrap();
    let out = dir.path().join("out");
    let run = Command::new(env!("CARGO_BIN_EXE_runup"))
        .args([
            "study",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let csv = std::fs::read_to_string(out.join("study.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 2, "{csv}");
    let head: Vec<&str> = lines[0].split(',').collect();
    let col = |name: &str| -> f64 {
        let k = head.iter().position(|h| *h == name).unwrap();
        lines[1].split(',').nth(k).unwrap().parse().unwrap()
    };
    let (rd, law, lost) = (col("runup_rd"), col("law_rd"), col("lost"));
    println!("solitary runup at d/10: R/d = {rd:.4} (law {law:.4}), lost {lost}");
    // The loss budget: 0 (measured 0); a study row's `lost` counts every loss, non-finite
    // particles included.
    assert_eq!(lost, 0.0, "particles lost");
    assert!(rd.is_finite() && col("toe_height").is_finite());
    assert!((law - 0.4575).abs() < 5e-4, "law R/d {law}");
    assert!((0.30..=0.37).contains(&rd), "R/d = {rd}: measured 0.333");
}
