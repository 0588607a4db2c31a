//! `runup sweep`: a 4-scenario grid of small dam breaks runs locally, its summary agrees with
//! each scenario's own outputs, an interrupted sweep resumes without redoing finished runs,
//! the Slurm script is valid bash naming every scene (and its task runs one), bad sweep
//! files are refused with the key named.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant, SystemTime};

const EXE: &str = env!("CARGO_BIN_EXE_runup");

/// A dam break in a thin 3D slab: a 0.2 m × 0.1 m column (dp = 0.02 m, 200 fluid particles)
/// released along an 0.8 m floor, the whole floor an inundation grid of 0.04 m cells.
const BASE: &str = r#"
[run]
end_time = 0.3
diagnostics_interval = 0.01
frame_interval = 0.0

[particles]
setup = "tank"
fluid_spacing = 0.02

[particles.tank]
size = [0.8, 0.08, 0.2]
fluid = [ { min = [0.0, 0.0, 0.0], max = [0.2, 0.08, 0.1] } ]

[solver.viscosity]
alpha = 0.02

[diagnostics.inundation]
cell = 0.04
"#;

/// 2 viscosities × 2 column heights = 4 scenarios.
const SWEEP: &str = r#"
[sweep]
base = "base.toml"
name = "tiny"

[set]
"run.end_time" = END

[grid]
"solver.viscosity.alpha" = [0.02, 0.1]
particles.tank.fluid = [ [ { min = [0.0, 0.0, 0.0], max = [0.2, 0.08, 0.1] } ],
                         [ { min = [0.0, 0.0, 0.0], max = [0.2, 0.08, 0.14] } ] ]
"#;

/// The 4 scenario folder names, in expansion order (grid keys alphabetical, last fastest).
const NAMES: [&str; 4] = [
    "fluid=hfc5bddb4_alpha=0.02",
    "fluid=hfc5bddb4_alpha=0.1",
    "fluid=ha51388b0_alpha=0.02",
    "fluid=ha51388b0_alpha=0.1",
];

fn setup(dir: &Path, end: f64) -> PathBuf {
    std::fs::write(dir.join("base.toml"), BASE).unwrap();
    let sweep = dir.join("sweep.toml");
    std::fs::write(&sweep, SWEEP.replace("END", &format!("{end:?}"))).unwrap();
    sweep
}

fn sweep(args: &[&str]) -> Output {
    let out = Command::new(EXE).arg("sweep").args(args).output().unwrap();
    eprintln!("{}", String::from_utf8_lossy(&out.stderr));
    out
}

fn status(dir: &Path, name: &str) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join(name).join("status.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn mtime(p: &Path) -> SystemTime {
    std::fs::metadata(p).unwrap().modified().unwrap()
}

/// `summary.csv` as header → value maps, one per row.
fn table(dir: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let text = std::fs::read_to_string(dir.join("summary.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    lines
        .map(|l| {
            // The settings column (last) is quoted and holds commas: split the rest.
            let cells: Vec<&str> = l.splitn(header.len(), ',').collect();
            header
                .iter()
                .cloned()
                .zip(cells.iter().map(|c| c.to_string()))
                .collect()
        })
        .collect()
}

/// An ESRI ASCII grid's cell size and its data values (NODATA dropped).
fn asc(path: &Path) -> (f64, Vec<f64>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut cell = f64::NAN;
    let mut nodata = f64::NAN;
    let mut values = Vec::new();
    for line in text.lines() {
        let mut it = line.split_whitespace();
        match it.next() {
            Some(k) if k.eq_ignore_ascii_case("cellsize") => {
                cell = it.next().unwrap().parse().unwrap()
            }
            Some(k) if k.eq_ignore_ascii_case("nodata_value") => {
                nodata = it.next().unwrap().parse().unwrap()
            }
            Some(k) if k.chars().next().unwrap().is_ascii_alphabetic() => {}
            _ => values.extend(
                line.split_whitespace()
                    .map(|v| v.parse::<f64>().unwrap())
                    .filter(|&v| v != nodata),
            ),
        }
    }
    (cell, values)
}

/// The last value of a `diagnostics.csv` column.
fn last_diag(out: &Path, col: &str) -> f64 {
    let text = std::fs::read_to_string(out.join("diagnostics.csv")).unwrap();
    let mut lines = text.lines();
    let i = lines
        .next()
        .unwrap()
        .split(',')
        .position(|c| c == col)
        .unwrap();
    let last = lines.last().unwrap();
    last.split(',').nth(i).unwrap().parse().unwrap()
}

/// The sweep runs 4 scenarios 2 at a time; every row of `summary.csv` agrees with what the
/// scenario's own outputs say, read independently: the inundation area and first arrival
/// from `inundation_arrival.asc` (cells × cell², min; the grid is written to 0.001), the
/// max runup from `report.md`, the particles lost and simulated time from `diagnostics.csv`.
/// A second sweep runs nothing (every summary.json keeps its mtime); deleting one scenario's
/// results reruns that one only.
#[test]
fn a_sweep_of_four_runs_and_its_table_agrees_with_each_run() {
    let tmp = tempfile::tempdir().unwrap();
    let file = setup(tmp.path(), 0.3);
    let dir = tmp.path().join("out");
    let d = dir.to_str().unwrap();
    let f = file.to_str().unwrap();
    let o = sweep(&[f, "--jobs", "2", "--threads", "2", "--out", d]);
    assert!(o.status.success());
    let rows = table(&dir);
    assert_eq!(rows.len(), 4);
    for (row, name) in rows.iter().zip(NAMES) {
        assert_eq!(row["scenario"], name);
        assert_eq!(row["status"], "done", "{name}");
        assert_eq!(row["exit_code"], "0");
        assert_eq!(row["exit_reason"], "completed");
        assert_eq!(row["runs"], "1");
        let out = dir.join(name).join("out");
        let (cell, arrival) = asc(&out.join("inundation_arrival.asc"));
        assert!(!arrival.is_empty(), "{name}: no wet cell");
        let area: f64 = row["inundated_area_m2"].parse().unwrap();
        assert!(
            (area - arrival.len() as f64 * cell * cell).abs() < 1e-12,
            "{name}: area {area} vs {} cells of {cell} m",
            arrival.len()
        );
        assert_eq!(row["wet_cells"], arrival.len().to_string());
        let first: f64 = row["first_arrival_s"].parse().unwrap();
        let min = arrival.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(
            (first - min).abs() <= 5e-4,
            "{name}: arrival {first} vs {min}"
        );
        let report = std::fs::read_to_string(out.join("report.md")).unwrap();
        let runup: f64 = report
            .split("**Max runup: ")
            .nth(1)
            .unwrap()
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        let r: f64 = row["max_runup_m"].parse().unwrap();
        assert!((r - runup).abs() <= 5e-5, "{name}: runup {r} vs {runup}");
        let lost: f64 = row["particles_lost"].parse().unwrap();
        assert_eq!(lost, last_diag(&out, "lost_particles"), "{name}");
        let t: f64 = row["sim_time_s"].parse().unwrap();
        assert!(t >= 0.3 && (t - last_diag(&out, "sim_time")).abs() < 1e-9);
        let wall: f64 = row["wall_s"].parse().unwrap();
        assert!(wall > 0.0);
    }
    // The taller column floods more of the floor than the lower one (same viscosity).
    let area = |i: usize| rows[i]["inundated_area_m2"].parse::<f64>().unwrap();
    assert!(area(2) > area(0), "{} vs {}", area(2), area(0));
    let md = std::fs::read_to_string(dir.join("summary.md")).unwrap();
    for name in NAMES {
        assert!(md.contains(name));
    }

    // Nothing to redo.
    let summaries: Vec<PathBuf> = NAMES
        .iter()
        .map(|n| dir.join(n).join("out/summary.json"))
        .collect();
    let before: Vec<SystemTime> = summaries.iter().map(|p| mtime(p)).collect();
    std::thread::sleep(Duration::from_millis(20));
    assert!(sweep(&[f, "--jobs", "2", "--threads", "2", "--out", d])
        .status
        .success());
    let after: Vec<SystemTime> = summaries.iter().map(|p| mtime(p)).collect();
    assert_eq!(before, after);
    // A deleted result is redone, the others are not.
    std::fs::remove_dir_all(dir.join(NAMES[1]).join("out")).unwrap();
    assert!(sweep(&[f, "--jobs", "2", "--threads", "2", "--out", d])
        .status
        .success());
    for (i, name) in NAMES.iter().enumerate() {
        let runs = status(&dir, name)["runs"].as_u64().unwrap();
        assert_eq!(runs, if i == 1 { 2 } else { 1 }, "{name}");
        if i != 1 {
            assert_eq!(mtime(&summaries[i]), before[i], "{name} was redone");
        }
    }
}

/// SIGTERM to a sweep (1 job) once its first scenario is done: the running scenario stops
/// with a checkpoint ("interrupted"), the sweep exits non-zero. Run again, the finished
/// scenario is not redone (one run, same summary.json mtime), the interrupted one resumes
/// from its checkpoint and ends bit for bit where a straight run of its scene ends, and the
/// rest run.
#[test]
fn an_interrupted_sweep_resumes_without_redoing_finished_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let file = setup(tmp.path(), 0.6);
    let dir = tmp.path().join("out");
    let d = dir.to_str().unwrap();
    let f = file.to_str().unwrap();
    let mut child = Command::new(EXE)
        .args(["sweep", f, "--jobs", "1", "--threads", "1", "--out", d])
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let first = dir.join(NAMES[0]);
    let t0 = Instant::now();
    loop {
        let done = std::fs::read_to_string(first.join("status.json"))
            .is_ok_and(|s| s.contains("\"done\""));
        if done {
            break;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "first scenario never finished"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    // Let the second scenario get going (stepping: its diagnostics.csv, flushed a row at a
    // time, has a row past t = 0), then stop the sweep at once as Slurm or Ctrl-C would. (A
    // fixed sleep signalled it while it was still preparing, or after it had finished, as the
    // machine's load varied: its whole run takes about a second.)
    let second = dir.join(NAMES[1]).join("out/diagnostics.csv");
    while std::fs::read_to_string(&second).map_or(0, |t| t.lines().count()) < 3 {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "second scenario never started stepping"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    // SAFETY: signalling our own child.
    unsafe {
        libc::kill(child.id() as libc::pid_t, libc::SIGTERM);
    }
    let code = child.wait().unwrap();
    assert_eq!(
        code.code(),
        Some(143),
        "an interrupted sweep exits 128 + SIGTERM"
    );
    assert_eq!(status(&dir, NAMES[0])["state"], "done");
    assert_eq!(status(&dir, NAMES[1])["state"], "interrupted");
    assert!(runup_writers::newest_checkpoint(&dir.join(NAMES[1]).join("out")).is_some());
    for name in &NAMES[2..] {
        assert!(!dir.join(name).join("status.json").exists(), "{name} ran");
    }
    let first_summary = first.join("out/summary.json");
    let before = mtime(&first_summary);

    assert!(sweep(&[f, "--jobs", "1", "--threads", "1", "--out", d])
        .status
        .success());
    let s0 = status(&dir, NAMES[0]);
    assert_eq!(s0["runs"], 1);
    assert_eq!(
        mtime(&first_summary),
        before,
        "the finished scenario was redone"
    );
    let s1 = status(&dir, NAMES[1]);
    assert_eq!(
        (s1["runs"].as_u64(), s1["resumes"].as_u64()),
        (Some(2), Some(1))
    );
    for name in NAMES {
        assert_eq!(status(&dir, name)["state"], "done", "{name}");
    }
    // The resumed scenario ends where a straight run of its scene does.
    let straight = tmp.path().join("straight");
    let scene = dir.join(NAMES[1]).join("scene.toml");
    let o = Command::new(EXE)
        .arg("run")
        .arg(&scene)
        .args(["--threads", "1", "--out"])
        .arg(&straight)
        .output()
        .unwrap();
    assert!(o.status.success());
    let hash = |p: &Path| -> String {
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(p.join("summary.json")).unwrap())
                .unwrap();
        v["final_state_hash"].as_str().unwrap().to_string()
    };
    assert_eq!(hash(&dir.join(NAMES[1]).join("out")), hash(&straight));
}

/// `--slurm`: the script passes `bash -n`, has one array task per scenario and names every
/// scene file; its task 1, run here with bash as Slurm would, runs that scenario through
/// `runup run` (the runup that wrote the script), and `--gather` then reports it done and the
/// others pending.
#[test]
fn the_slurm_script_is_valid_names_every_scene_and_runs_a_task() {
    let tmp = tempfile::tempdir().unwrap();
    let file = setup(tmp.path(), 0.1);
    let dir = tmp.path().join("out");
    let script = tmp.path().join("sweep.sbatch");
    let (d, f) = (dir.to_str().unwrap(), file.to_str().unwrap());
    let o = sweep(&[
        f,
        "--out",
        d,
        "--threads",
        "1",
        "--slurm",
        script.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let text = std::fs::read_to_string(&script).unwrap();
    let n = Command::new("bash")
        .arg("-n")
        .arg(&script)
        .status()
        .unwrap();
    assert!(n.success(), "bash -n refused:\n{text}");
    assert!(text.contains("#SBATCH --array=0-3\n"), "{text}");
    assert!(text.contains("#SBATCH --cpus-per-task=1\n"));
    assert!(text.contains("--gather"));
    let dir = std::fs::canonicalize(&dir).unwrap();
    for name in NAMES {
        let scene = dir.join(name).join("scene.toml");
        assert!(scene.exists());
        assert!(
            text.contains(&format!("'{}'", scene.display())),
            "{name} missing:\n{text}"
        );
    }
    // No scenario ran.
    assert!(!dir.join(NAMES[0]).join("out").exists());
    let o = Command::new("bash")
        .arg(&script)
        .env("SLURM_ARRAY_TASK_ID", "1")
        .env("SLURM_CPUS_PER_TASK", "1")
        .env_remove("RUNUP")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(sweep(&[f, "--out", d, "--gather"]).status.success());
    let rows = table(&dir);
    let states: Vec<&str> = rows.iter().map(|r| r["status"].as_str()).collect();
    assert_eq!(states, ["pending", "done", "pending", "pending"]);
    assert_eq!(rows[1]["exit_reason"], "completed");
    assert!(!rows[1]["inundated_area_m2"].is_empty());
}

/// The Slurm task's resume path, under a fake Slurm environment (`SLURM_*` variables and an
/// `scontrol` on PATH that records its arguments): SIGUSR1 to the task's shell, as
/// `--signal=B:USR1@120` sends before the time limit, makes the run checkpoint and the task
/// exit 143 and requeue itself; run again, as Slurm runs a requeued task, it resumes from that
/// checkpoint and ends bit for bit where a straight run of its scene ends.
#[test]
fn a_slurm_task_warned_of_its_time_limit_checkpoints_requeues_and_resumes() {
    use std::os::unix::fs::PermissionsExt;
    let tmp = tempfile::tempdir().unwrap();
    let file = setup(tmp.path(), 3.0);
    let dir = tmp.path().join("out");
    let script = tmp.path().join("sweep.sbatch");
    let (d, f) = (dir.to_str().unwrap(), file.to_str().unwrap());
    let sc = script.to_str().unwrap();
    let o = sweep(&[
        f,
        "--out",
        d,
        "--threads",
        "1",
        "--time",
        "1:00:00",
        "--slurm",
        sc,
    ]);
    assert!(o.status.success());
    let text = std::fs::read_to_string(&script).unwrap();
    for line in [
        "#SBATCH --time=1:00:00\n",
        "#SBATCH --signal=B:USR1@120\n",
        "#SBATCH --requeue\n",
        "#SBATCH --open-mode=append\n",
    ] {
        assert!(text.contains(line), "{line} missing:\n{text}");
    }
    let bin = tmp.path().join("bin");
    std::fs::create_dir(&bin).unwrap();
    let fake = bin.join("scontrol");
    let calls = tmp.path().join("scontrol.log");
    std::fs::write(
        &fake,
        format!("#!/bin/sh\necho \"$@\" >> '{}'\n", calls.display()),
    )
    .unwrap();
    std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).unwrap();
    let path = format!("{}:{}", bin.display(), std::env::var("PATH").unwrap());
    let task = || {
        let mut c = Command::new("bash");
        c.arg(&script)
            .env("PATH", &path)
            .env("SLURM_ARRAY_TASK_ID", "0")
            .env("SLURM_ARRAY_JOB_ID", "77")
            .env("SLURM_JOB_ID", "78")
            .env("SLURM_CPUS_PER_TASK", "1")
            .env_remove("RUNUP");
        c
    };
    let out = std::fs::canonicalize(&dir)
        .unwrap()
        .join(NAMES[0])
        .join("out");
    let child = task()
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while !out.join("run.mcap").exists() {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "the task never started"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(300));
    // SAFETY: signalling our own child (the task's shell), as Slurm's B: signal does.
    unsafe {
        libc::kill(child.id() as libc::pid_t, libc::SIGUSR1);
    }
    let first = child.wait_with_output().unwrap();
    let said = String::from_utf8_lossy(&first.stdout);
    assert_eq!(first.status.code(), Some(143), "{said}");
    assert!(said.contains("requeued"), "{said}");
    assert_eq!(
        std::fs::read_to_string(&calls).unwrap(),
        "requeue 77_0\n",
        "scontrol was not asked to requeue the task"
    );
    let summary = |dir: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
    };
    assert_eq!(summary(&out)["exit_reason"], "interrupted");
    let ck = runup_writers::newest_checkpoint(&out).expect("no checkpoint at the signal");
    let second = task().output().unwrap();
    let said = String::from_utf8_lossy(&second.stdout);
    assert!(
        second.status.success(),
        "{said}{}",
        String::from_utf8_lossy(&second.stderr)
    );
    assert!(
        said.contains(&format!("resuming {}", ck.display())),
        "{said}"
    );
    assert_eq!(std::fs::read_to_string(&calls).unwrap(), "requeue 77_0\n");
    let straight = tmp.path().join("straight");
    let scene = out.parent().unwrap().join("scene.toml");
    let o = Command::new(EXE)
        .args(["run", scene.to_str().unwrap(), "--threads", "1", "--out"])
        .arg(&straight)
        .output()
        .unwrap();
    assert!(o.status.success());
    assert_eq!(summary(&out)["exit_reason"], "completed");
    assert_eq!(
        summary(&out)["final_state_hash"],
        summary(&straight)["final_state_hash"]
    );
    assert_eq!(summary(&out)["particles_lost"], 0);
}

/// Bad sweep files: a grid value that is not a list, and a scene key that does not exist,
/// are refused naming the file, the scenario and the key.
#[test]
fn bad_sweep_files_name_the_key() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("base.toml"), BASE).unwrap();
    let f = tmp.path().join("bad.toml");
    let d = tmp.path().join("out");
    std::fs::write(
        &f,
        "[sweep]\nbase = \"base.toml\"\n[grid]\n\"solver.cfl\" = 0.2\n",
    )
    .unwrap();
    let o = sweep(&[f.to_str().unwrap(), "--out", d.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("bad.toml") && err.contains("[grid] key `solver.cfl`"),
        "{err}"
    );
    std::fs::write(
        &f,
        "[sweep]\nbase = \"base.toml\"\n[grid]\n\"solver.viscosity.muu\" = [1, 2]\n",
    )
    .unwrap();
    let o = sweep(&[f.to_str().unwrap(), "--out", d.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("scenario muu=1") && err.contains("solver.viscosity.muu"),
        "{err}"
    );
}

/// The documented example (`configs/sweeps/example.toml`) expands into its 8 scenarios —
/// 2 named directions × 2 sea levels × 2 paddle speeds — named from their settings, each a
/// valid scene carrying its settings.
#[test]
fn the_example_sweep_expands_into_its_eight_scenarios() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("ex");
    let script = tmp.path().join("ex.sbatch");
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/sweeps/example.toml");
    let o = sweep(&[
        file,
        "--out",
        dir.to_str().unwrap(),
        "--slurm",
        script.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap())
        .filter(|e| e.path().is_dir())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names.len(), 8, "{names:?}");
    assert!(
        names.contains(&"onshore_sea_level=5_v_max=60".to_string()),
        "{names:?}"
    );
    let turned = names.iter().find(|n| n.starts_with("turned-20_")).unwrap();
    let text = std::fs::read_to_string(dir.join(turned).join("scene.toml")).unwrap();
    let scene: toml::Table = toml::from_str(&text).unwrap();
    let w = scene["wavemaker"].as_table().unwrap();
    assert_eq!(w["start"].as_array().unwrap()[0].as_float(), Some(795.2));
    assert_eq!(scene["run"]["end_time"].as_float(), Some(60.0));
    assert!(std::fs::read_to_string(&script)
        .unwrap()
        .contains("#SBATCH --array=0-7\n"));
}
