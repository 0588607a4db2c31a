//! Stability case 9 (docs/stability.md): extreme parameters are refused (or warned about) by
//! `runup check`, not attempted.

mod common;

use std::process::Command;

/// `runup check` on a scene text: exit code, stdout, stderr.
fn check(text: &str) -> (i32, String, String) {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("scene.toml");
    std::fs::write(&scene, text).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_runup"))
        .arg("check")
        .arg(&scene)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(!stderr.contains("panicked"), "panic: {stderr}");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).to_string(),
        stderr,
    )
}

/// A 2D tank with 0.2 m of water (free-fall speed sqrt(2 g H) = 1.98 m/s) and `extra`.
fn scene(end_time: f64, extra: &str) -> String {
    common::tank(
        [0.5, 0.1, 0.3],
        [[0.0, 0.0, 0.0], [0.2, 0.1, 0.2]],
        0.02,
        end_time,
        extra,
    )
    .replace("setup = \"tank\"", "setup = \"tank\"\ndimensions = 2")
}

/// h below the spacing: refused, naming `solver.h_over_dp` and its range.
#[test]
fn h_below_the_spacing_is_refused() {
    let (code, _, err) = check(&scene(1.0, "[solver]\nh_over_dp = 0.8\n"));
    println!("{err}");
    assert_ne!(code, 0);
    assert!(
        err.contains("solver.h_over_dp = 0.8") && err.contains("[1, 3]"),
        "{err}"
    );
}

/// c_s too low for the scene's velocities: with V = 1.32 m/s given for water whose free-fall
/// speed is 1.98 m/s, c_s = 13.2 m/s, Mach 0.15: a warning on stderr naming the keys to raise,
/// and the check succeeds; with V = 0.5 m/s (Mach 0.40 > 0.3) it is refused. The scene's
/// own default (V = 1.98 m/s, Mach 0.1) gets no warning.
#[test]
fn a_sound_speed_too_low_for_the_scene_warns_then_is_refused() {
    let (code, out, err) = check(&scene(1.0, ""));
    assert_eq!(code, 0, "{err}");
    assert!(
        !err.contains("warning") && !out.contains("warning"),
        "{err}"
    );
    let (code, out, err) = check(&scene(1.0, "[solver]\ncharacteristic_velocity = 1.32\n"));
    println!("{err}");
    assert_eq!(code, 0, "{err}");
    assert!(!out.contains("warning"), "a warning on stdout: {out}");
    assert!(
        err.contains("warning:")
            && err.contains("Mach 0.150")
            && err.contains("solver.sound_speed_factor"),
        "{err}"
    );
    let (code, _, err) = check(&scene(1.0, "[solver]\ncharacteristic_velocity = 0.5\n"));
    println!("{err}");
    assert_ne!(code, 0);
    assert!(
        err.contains("Mach 0.396") && err.contains("solver.characteristic_velocity (now 0.5 m/s)"),
        "{err}"
    );
}

/// A run needing more than 10⁹ steps: at dp = 0.02 m the step is at most
/// cfl·h/c_s = 0.3 × 0.026 / 19.8 = 3.9e-4 s, so run.end_time = 10⁶ s needs ≥ 2.5·10⁹ steps:
/// refused, naming run.end_time and the keys that shorten the run; 10⁵ s (2.5·10⁸) passes.
#[test]
fn a_run_needing_more_than_a_billion_steps_is_refused() {
    let (code, _, err) = check(&scene(1e6, ""));
    println!("{err}");
    assert_ne!(code, 0);
    assert!(
        err.contains("run.end_time = 1000000 s needs at least 2.5")
            && err.contains("particles.fluid_spacing"),
        "{err}"
    );
    let (code, out, err) = check(&scene(1e5, ""));
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("projected steps"), "{out}");
}

/// A density range that would exclude still water is refused, naming the key and the rule.
#[test]
fn a_density_range_that_excludes_still_water_is_refused() {
    let (code, _, err) = check(&scene(1.0, "[solver]\ndensity_range = [1.1, 1.3]\n"));
    println!("{err}");
    assert_ne!(code, 0);
    assert!(
        err.contains("solver.density_range = [1.1, 1.3]") && err.contains("0 ≤ min < 1 < max"),
        "{err}"
    );
}

/// Repulsive-only walls on a DEM coast (the built-in default scene: fluid 20 m, boundary
/// 15.4 m) are warned about, naming each of the three settings the thin runup needs and the
/// default model; with all three set (boundary 10 m, r0 30 m, a settling run) there is no
/// warning, nor with the default boundary model.
#[test]
fn repulsive_only_walls_on_a_coast_are_warned_about() {
    let run = |set: &[&str]| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_runup"));
        c.arg("check");
        for s in set {
            c.args(["--set", s]);
        }
        let out = c.output().unwrap();
        assert!(out.status.success(), "{out:?}");
        // Warnings go to stderr.
        String::from_utf8_lossy(&out.stderr).to_string()
    };
    let warned = "repulsive\" on a DEM coast";
    let out = run(&["solver.boundary.model=\"repulsive\""]);
    println!("{out}");
    assert!(
        out.contains("warning: solver.boundary.model = \"repulsive\" on a DEM coast")
            && out.contains("particles.boundary_spacing = 15.4")
            && out.contains("particles.repulsion_radius = 15")
            && out.contains("no [solver.settle]")
            && out.contains("dynamic_repulsive"),
        "{out}"
    );
    let set_up = [
        "solver.boundary.model=\"repulsive\"",
        "particles.boundary_spacing=10.0",
        "particles.repulsion_radius=30.0",
        "solver.settle.time=20.0",
    ];
    let out = run(&set_up);
    assert!(!out.contains(warned), "{out}");
    let out = run(&set_up[..3]);
    assert!(
        out.contains(warned) && out.contains("no [solver.settle]"),
        "{out}"
    );
    assert!(!run(&[]).contains(warned));
}

/// `runup` on the built-in default scene with `args`: exit code and stderr.
fn default_scene(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_runup"))
        .args(args)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(!stderr.contains("panicked"), "panic: {stderr}");
    (out.status.code().unwrap_or(-1), stderr)
}

/// Scenes that would not fit in memory are refused before anything is generated, with the
/// estimate and the keys that change it (they aborted with exit 134 once): a coast at 1/64 of
/// its fluid spacing (3.6e9 fluid particles, ~4,500 GiB), a micrometre inundation grid
/// (1.3e13 cells), and the default scene (34.7 MiB estimated) under `--max-memory 20M`.
#[test]
fn scenes_too_large_for_memory_are_refused_before_generation() {
    let fine = default_scene(&[
        "check",
        "--set",
        "particles.fluid_spacing=0.5",
        "--set",
        "particles.boundary_spacing=0.5",
        "--max-memory",
        "64G",
    ]);
    assert_eq!(fine.0, 1, "{}", fine.1);
    assert!(fine.1.contains("needs about"), "{}", fine.1);
    assert!(fine.1.contains("3.600e9 fluid"), "{}", fine.1);
    assert!(fine.1.contains("`particles.fluid_spacing`"), "{}", fine.1);
    assert!(fine.1.contains("(--max-memory)"), "{}", fine.1);
    let cells = default_scene(&["check", "--set", "diagnostics.inundation.cell=1e-3"]);
    assert_eq!(cells.0, 1, "{}", cells.1);
    assert!(cells.1.contains("1.260e13 inundation cells"), "{}", cells.1);
    let small = default_scene(&[
        "run",
        "--out",
        "target/refused-max-memory",
        "--max-memory",
        "20M",
    ]);
    assert_eq!(small.0, 1, "{}", small.1);
    assert!(
        small.1.contains("more than 20.0 MiB (--max-memory)"),
        "{}",
        small.1
    );
    assert!(!std::path::Path::new("target/refused-max-memory/run.mcap").exists());
}

/// `runup check` states the estimate, and it is within a factor of 2 of the solver's arrays
/// measured after the first evaluation on the f64 path (mostly fluid: 1,339 B/particle
/// measured), and within 1–3× of them on the f32 path (the default preset's), whose estimate
/// is of the resident memory: 360 B against 166 B of arrays per particle measured.
#[test]
fn the_memory_estimate_is_within_a_factor_of_two_of_the_arrays() {
    for (precision, bounds) in [("f64", 0.5..=2.0), ("f32", 1.0..=3.0)] {
        let (code, out, err) = check(&common::tank(
            [1.0, 0.5, 0.6],
            [[0.0, 0.0, 0.0], [1.0, 0.5, 0.5]],
            0.025,
            0.1,
            &format!("[solver]\npair_precision = \"{precision}\""),
        ));
        assert_eq!(code, 0, "{err}");
        let mib = |prefix: &str| -> f64 {
            let line = out.lines().find(|l| l.starts_with(prefix)).unwrap();
            let v = line.split(": ").nth(1).unwrap().split_whitespace().next();
            v.unwrap().parse().unwrap()
        };
        let (estimate, arrays) = (mib("memory estimate"), mib("solver arrays"));
        let ratio = estimate / arrays;
        assert!(
            bounds.contains(&ratio),
            "{precision}: estimate {estimate} MiB, arrays {arrays} MiB"
        );
    }
}
