//! Bad input gives an error that names the file and line (or the key), a non-zero exit code,
//! and no panic.

mod common;

use std::path::Path;
use std::process::Command;

fn runup_check(scene: &Path) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_runup"))
        .arg("check")
        .arg(scene)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(!stderr.contains("panicked"), "panic: {stderr}");
    (out.status.code().unwrap_or(-1), stderr)
}

const COAST: &str = r#"
[run]
end_time = 1.0
[dem]
path = "terrain.asc"
[particles]
setup = "coast"
fluid_spacing = 10.0
"#;

fn with_dem(dem: &str) -> (i32, String) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("terrain.asc"), dem).unwrap();
    let scene = dir.path().join("scene.toml");
    std::fs::write(&scene, COAST).unwrap();
    runup_check(&scene)
}

const HEADER: &str =
    "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 10\nNODATA_value -9999\n";

#[test]
fn short_row() {
    let (code, err) = with_dem(&format!("{HEADER}-5 -5 -5\n-5 -5\n"));
    assert_ne!(code, 0);
    assert!(err.contains("terrain.asc") && err.contains(":8"), "{err}");
}

#[test]
fn bad_header() {
    let (code, err) =
        with_dem("ncols three\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 10\n1 2 3\n4 5 6\n");
    assert_ne!(code, 0);
    assert!(
        err.contains("terrain.asc:1") && err.contains("three"),
        "{err}"
    );
}

#[test]
fn all_nodata() {
    let (code, err) = with_dem(&format!("{HEADER}-9999 -9999 -9999\n-9999 -9999 -9999\n"));
    assert_ne!(code, 0);
    assert!(
        err.contains("terrain.asc") && err.to_lowercase().contains("no elevation data"),
        "{err}"
    );
}

#[test]
fn unknown_key_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("scene.toml");
    std::fs::write(&scene, format!("{COAST}\n[solver.viscosity]\nmuu = 3.0\n")).unwrap();
    let (code, err) = runup_check(&scene);
    assert_ne!(code, 0);
    assert!(
        err.contains("scene.toml") && err.contains("solver.viscosity") && err.contains("muu"),
        "{err}"
    );
}

#[test]
fn out_of_range_value_is_named_with_its_range() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("scene.toml");
    std::fs::write(&scene, format!("{COAST}\n[solver]\ncfl = 3.0\n")).unwrap();
    let (code, err) = runup_check(&scene);
    assert_ne!(code, 0);
    assert!(
        err.contains("solver.cfl") && err.contains("allowed range"),
        "{err}"
    );
}

#[test]
fn diagnostics_keys_and_gauges_off_the_dem_are_named() {
    let dem = format!("{HEADER}-50 -50 -50\n-50 -50 -50\n");
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("terrain.asc"), &dem).unwrap();
    let scene = dir.path().join("scene.toml");
    for (extra, want) in [
        (
            "[diagnostics.inundation]\ncel = 5.0\n",
            vec!["diagnostics.inundation", "cel"],
        ),
        (
            "[diagnostics]\ngauges = [ { name = \"far\", xy = [500.0, 5.0] } ]\n",
            vec!["diagnostics.gauges[0]", "far", "outside the DEM"],
        ),
        (
            "[diagnostics]\ngauges = [ { name = \"a b\", xy = [5.0, 5.0] } ]\n",
            vec!["diagnostics.gauges[0].name"],
        ),
        (
            "[diagnostics]\nreference = \"missing.csv\"\n",
            vec!["diagnostics.reference", "missing.csv", "No such file"],
        ),
        (
            "[diagnostics]\nreference = \"ref.csv\"\n",
            vec!["ref.csv:3", "wave_speed", "fast"],
        ),
    ] {
        std::fs::write(
            dir.path().join("ref.csv"),
            "# a reference\ntime,wave_speed\n5,fast\n",
        )
        .unwrap();
        std::fs::write(&scene, format!("{COAST}\n{extra}")).unwrap();
        let (code, err) = runup_check(&scene);
        assert_ne!(code, 0);
        for w in want {
            assert!(err.contains(w) && err.contains("scene.toml"), "{w}: {err}");
        }
    }
}

#[test]
fn bad_settling_keys_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("scene.toml");
    for (extra, want) in [
        ("[solver.settle]\ntime = 0.0\n", "solver.settle.time"),
        (
            "[solver.settle]\ntime = 1.0\nrate = -2.0\n",
            "solver.settle.rate",
        ),
        ("[solver.settle]\nrate = 2.0\n", "time"),
    ] {
        std::fs::write(&scene, format!("{COAST}\n{extra}")).unwrap();
        let (code, err) = runup_check(&scene);
        assert_ne!(code, 0, "{extra}");
        assert!(
            err.contains(want) && err.contains("scene.toml"),
            "{want}: {err}"
        );
    }
}

/// A wall-friction factor outside [0, 1] is refused naming the key and its range.
#[test]
fn wall_friction_out_of_range_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("scene.toml");
    std::fs::write(
        &scene,
        format!("{COAST}\n[solver.viscosity]\nboundary_factor = 2.0\n"),
    )
    .unwrap();
    let (code, err) = runup_check(&scene);
    assert_ne!(code, 0);
    assert!(
        err.contains("solver.viscosity.boundary_factor = 2") && err.contains("[0, 1]"),
        "{err}"
    );
}

/// `pair_precision = "f32"` with an effect whose sums run only in the f64 passes is refused,
/// naming both keys and the way out; a misspelt precision names the key.
#[test]
fn f32_pairs_with_f64_only_effects_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("scene.toml");
    for (extra, want) in [
        (
            "[solver]\npair_precision = \"f32\"\n[solver.xsph]\nepsilon = 0.5\n",
            "[solver.xsph]",
        ),
        (
            "[solver]\npair_precision = \"f32\"\n[solver.shifting]\n",
            "[solver.shifting]",
        ),
        (
            "[solver]\npair_precision = \"f32\"\n[solver.tensile_control]\n",
            "[solver.tensile_control]",
        ),
        ("[solver]\npair_precision = \"f16\"\n", "pair_precision"),
    ] {
        std::fs::write(&scene, format!("{COAST}\n{extra}")).unwrap();
        let (code, err) = runup_check(&scene);
        assert_ne!(code, 0, "{extra}");
        assert!(
            err.contains(want) && err.contains("pair_precision") && err.contains("scene.toml"),
            "{want}: {err}"
        );
    }
}

/// Every `[[diagnostics.probes]]` error names its key `diagnostics.probes[i].FIELD` and what
/// to do (`runup check` refuses them before anything is generated).
#[test]
fn bad_probe_keys_are_named() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("terrain.asc"),
        format!("{HEADER}-50 -50 -50\n-50 -50 -50\n"),
    )
    .unwrap();
    let scene = dir.path().join("scene.toml");
    let probe = |body: &str| format!("[[diagnostics.probes]]\n{body}\n");
    let p = "name = \"p\"\nquantity = \"pressure\"\n";
    let s = "name = \"s\"\nquantity = \"surface\"\nstart = [5.0, 5.0]\nend = [15.0, 5.0]\n";
    for (extra, want) in [
        (
            probe("name = \"a b\"\nquantity = \"pressure\"\npoint = [5.0, 5.0, -10.0]"),
            vec!["diagnostics.probes[0].name", "letters, digits"],
        ),
        (
            probe("name = \"p\"\nquantity = \"density\"\npoint = [5.0, 5.0, -10.0]"),
            vec!["density", "pressure", "velocity", "surface"],
        ),
        (
            probe(&format!("{p}pointt = [5.0, 5.0, -10.0]")),
            vec!["pointt"],
        ),
        (probe(p), vec!["diagnostics.probes[0].point", "missing"]),
        (
            probe(&format!("{p}point = [5.0, 5.0, -10.0]\ninterval = -1.0")),
            vec!["diagnostics.probes[0].interval", "positive"],
        ),
        (
            probe(&format!("{p}point = [5.0, 5.0, -10.0]\ncount = 4")),
            vec!["diagnostics.probes[0].count", "surface"],
        ),
        (probe(s), vec!["diagnostics.probes[0].count", "missing"]),
        (
            probe(&format!("{s}count = 1")),
            vec!["diagnostics.probes[0].count = 1", "at least 2"],
        ),
        (
            probe(&format!("{s}count = 3\npoint = [5.0, 5.0, -10.0]")),
            vec!["diagnostics.probes[0].point", "start", "end"],
        ),
        (
            probe("name = \"s\"\nquantity = \"surface\"\nend = [15.0, 5.0]\ncount = 3"),
            vec!["diagnostics.probes[0].start", "missing"],
        ),
        (
            format!(
                "{}{}",
                probe(&format!("{p}point = [5.0, 5.0, -10.0]")),
                probe(&format!("{p}point = [6.0, 5.0, -10.0]"))
            ),
            vec!["diagnostics.probes[1].name", "another probe", "unique"],
        ),
        (
            format!(
                "[diagnostics]\ngauges = [ {{ name = \"p\", xy = [5.0, 5.0] }} ]\n{}",
                probe(&format!("{p}point = [5.0, 5.0, -10.0]"))
            ),
            vec!["diagnostics.probes[0].name", "a gauge has this name"],
        ),
    ] {
        std::fs::write(&scene, format!("{COAST}\n{extra}")).unwrap();
        let (code, err) = runup_check(&scene);
        assert_ne!(code, 0, "{extra}");
        for w in want {
            assert!(err.contains(w) && err.contains("scene.toml"), "{w}: {err}");
        }
    }
    // Map coordinates without a DEM.
    let tank = "[run]\nend_time = 0.1\n[particles]\nsetup = \"tank\"\nfluid_spacing = 0.05\n\
                [particles.tank]\nsize = [0.5, 0.2, 0.3]\n\
                fluid = [ { min = [0.0, 0.0, 0.0], max = [0.5, 0.2, 0.1] } ]\n";
    std::fs::write(
        &scene,
        format!(
            "{tank}\n{}",
            probe(&format!("{p}point = [0.1, 0.1, 0.0]\nframe = \"map\""))
        ),
    )
    .unwrap();
    let (code, err) = runup_check(&scene);
    assert_ne!(code, 0);
    assert!(
        err.contains("diagnostics.probes[0].frame") && err.contains("[dem]"),
        "{err}"
    );
}

/// A 2D coast (issue #27): without `[particles.transect]`, with a transect leaving the DEM, or
/// with a wave-maker or gauge in map coordinates (the flume has its own frame), `check` refuses
/// it naming the key.
#[test]
fn bad_coast_transects_are_named() {
    // 3 × 2 nodes 10 m apart: x from 5 to 25 m, y from 5 to 15 m, 50 m of water.
    let dem = format!("{HEADER}-50 -50 -50\n-50 -50 -50\n");
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("terrain.asc"), &dem).unwrap();
    let scene = dir.path().join("scene.toml");
    let two_d = "dimensions = 2\n[particles.transect]\nstart = [5.0, 10.0]\nend = [25.0, 10.0]\n";
    let map = "[wavemaker]\nmotion = \"solitary\"\nheight = 5.0\nframe = \"map\"\nstart = \
               [10.0, 1.0]\nend = [10.0, -1.0]\n";
    let gauge = "[diagnostics]\ngauges = [ { name = \"g\", xy = [10.0, 0.0], frame = \"map\" } ]\n";
    for (extra, want) in [
        (
            "dimensions = 2\n".to_string(),
            vec!["particles.dimensions = 2", "[particles.transect]"],
        ),
        (
            two_d.replace("end = [25.0, 10.0]", "end = [40.0, 10.0]"),
            vec!["particles.transect", "leaves the DEM"],
        ),
        (
            format!("{two_d}{map}"),
            vec!["wavemaker.frame", "particles.transect"],
        ),
        (
            format!("{two_d}{gauge}"),
            vec!["diagnostics.gauges[0].frame", "particles.transect"],
        ),
    ] {
        std::fs::write(&scene, format!("{COAST}{extra}")).unwrap();
        let (code, err) = runup_check(&scene);
        assert_ne!(code, 0, "{extra}");
        for w in want {
            assert!(err.contains(w) && err.contains("scene.toml"), "{w}: {err}");
        }
    }
}

/// `--until` takes a finite time ≥ 0: `nan`, `inf` and a negative time are refused before
/// anything is generated, naming the flag's value and what to give.
#[test]
fn until_must_be_a_finite_time() {
    let dir = tempfile::tempdir().unwrap();
    for bad in ["nan", "inf", "-1", "soon"] {
        let out = Command::new(env!("CARGO_BIN_EXE_runup"))
            .args(["run", "--out"])
            .arg(dir.path())
            .arg(format!("--until={bad}"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "--until {bad}: {err}");
        assert!(
            err.contains("--until") && err.contains("time"),
            "--until {bad}: {err}"
        );
        assert!(
            !dir.path().join("run.mcap").exists(),
            "--until {bad}: a run started"
        );
    }
}

/// A sampling interval shorter than a tenth of the longest possible step is refused by
/// `check` naming its key (`run.diagnostics_interval = 1e-12` used to stall a run at its
/// first steps, deaf to Ctrl-C); an interval of a few steps is accepted.
#[test]
fn intervals_shorter_than_a_step_are_refused_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let dem = format!("{HEADER}-50 -50 -50\n-50 -50 -50\n");
    std::fs::write(dir.path().join("terrain.asc"), dem).unwrap();
    let scene = dir.path().join("scene.toml");
    let coast = COAST.replace("end_time = 1.0", "end_time = 1.0\n{RUN}");
    for (run, extra, key) in [
        (
            "diagnostics_interval = 1e-12",
            "",
            "run.diagnostics_interval",
        ),
        ("frame_interval = 1e-12", "", "run.frame_interval"),
        ("", "[checkpoint]\ninterval = 1e-9\n", "checkpoint.interval"),
        (
            "",
            "[[diagnostics.probes]]\nname = \"p\"\nquantity = \"pressure\"\n\
             point = [5.0, 5.0, -10.0]\ninterval = 1e-10\n",
            "diagnostics.probes[0].interval",
        ),
    ] {
        std::fs::write(&scene, format!("{}\n{extra}", coast.replace("{RUN}", run))).unwrap();
        let (code, err) = runup_check(&scene);
        assert_ne!(code, 0, "{key}: accepted");
        assert!(
            err.contains(key) && err.contains("time step") && err.contains("at least"),
            "{key}: {err}"
        );
    }
    std::fs::write(
        &scene,
        coast.replace("{RUN}", "diagnostics_interval = 0.05"),
    )
    .unwrap();
    let (code, err) = runup_check(&scene);
    assert_eq!(code, 0, "a 0.05 s interval: {err}");
}

/// A wave-maker with no water near it (here in the dry end of a tank, pushing back towards the
/// water 1.5 m away) is refused by `check`, naming the keys to move; the same paddle in the
/// water is accepted.
#[test]
fn a_paddle_off_the_water_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("scene.toml");
    let paddle = |x: f64| {
        format!(
            "[run]\nend_time = 1.0\n[particles]\nsetup = \"tank\"\ndimensions = 2\n\
             fluid_spacing = 0.02\n[particles.tank]\nsize = [3.0, 0.1, 0.5]\n\
             fluid = [ {{ min = [0.0, 0.0, 0.0], max = [1.0, 0.1, 0.2] }} ]\n\
             [wavemaker]\nstart = [{x}, 0.0]\nend = [{x}, 0.1]\nv_max = 0.1\nf = 0.5\n\
             top = 0.1\n"
        )
    };
    std::fs::write(&scene, paddle(2.5)).unwrap();
    let (code, err) = runup_check(&scene);
    assert_ne!(code, 0, "a paddle 1.5 m past the water was accepted");
    assert!(
        err.contains("no water") && err.contains("wavemaker.start") && err.contains("scene.toml"),
        "{err}"
    );
    std::fs::write(&scene, paddle(0.9)).unwrap();
    let (code, err) = runup_check(&scene);
    assert_eq!(code, 0, "a paddle in the water: {err}");
}

/// Two runs into one folder: the second is refused while the first runs, naming the first's
/// PID, and writes nothing there (before, both exited 0 with their logs spliced).
#[test]
fn a_second_run_into_a_busy_folder_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/flume_beach.toml");
    let mut first = Command::new(env!("CARGO_BIN_EXE_runup"))
        .args(["run", scene, "--threads", "1", "--out"])
        .arg(dir.path())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let lock = dir.path().join(runup::lock::LOCK_FILE);
    let t0 = std::time::Instant::now();
    while std::fs::read_to_string(&lock).map_or(true, |s| s.trim().is_empty()) {
        assert!(t0.elapsed().as_secs() < 60, "the first run took no lock");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let second = Command::new(env!("CARGO_BIN_EXE_runup"))
        .args(["run", scene, "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    let _ = first.kill();
    let _ = first.wait();
    let err = String::from_utf8_lossy(&second.stderr);
    assert!(!second.status.success(), "{err}");
    assert!(
        err.contains("another runup") && err.contains(&format!("PID {}", first.id())),
        "{err}"
    );
}

/// `resume` into a folder that holds another scene's run is refused, naming both hashes
/// (before, the two diagnostics.csv were spliced together); into its own folder it runs.
#[test]
fn resume_into_another_scenes_folder_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let cfg = concat!(env!("CARGO_MANIFEST_DIR"), "/configs");
    let run = |scene: &str, out: &Path| {
        let o = Command::new(env!("CARGO_BIN_EXE_runup"))
            .args(["run", &format!("{cfg}/{scene}"), "--until", "0.01", "--out"])
            .arg(out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        common::assert_losses(&common::summary_losses(out), 0, scene); // measured: 0
    };
    run("flume_beach.toml", &a);
    run("dam_break_wall.toml", &b);
    let ck = std::fs::read_dir(&a)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|x| x == "runup"))
        .expect("a checkpoint at the end");
    let resume = |out: &Path| {
        Command::new(env!("CARGO_BIN_EXE_runup"))
            .arg("resume")
            .arg(&ck)
            .args(["--until", "0.02", "--out"])
            .arg(out)
            .output()
            .unwrap()
    };
    let o = resume(&b);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(
        err.contains("another scene") && err.contains("--out"),
        "{err}"
    );
    let o = resume(&a);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}
