//! Pressure loads on fixed solids end to end: a box held under still water in 2D and 3D
//! tanks reads its buoyancy; `loads_NAME.csv`, `loads_NAME_ref.csv` and the MCAP topic
//! `/loads/NAME`; a resumed run's loads rows are the uninterrupted run's; a scene without
//! solids writes none; a bad `diagnostics.loads_interval` is refused naming the key.

mod common;

use runup::pipeline::{run, RunOptions};
use runup_scene::{prepare, Source};
use runup_writers::{read_checkpoint, read_loads_csv, read_loads_reference};
use std::path::Path;

const RHO_G: f64 = 1000.0 * 9.81;

/// A 2D still tank 0.4 m long, water 0.2 m deep (dp = 1 cm, 800 cells), with a box solid
/// x ∈ [0.08, 0.18], z ∈ [0.06, 0.12] held clear of the floor and 0.08 m under the surface,
/// off the tank's centre so that nothing cancels F_x by symmetry (V = 0.006 m² per metre), run for `end` seconds with α = 0.1 and `extra`.
fn tank_2d(end: f64, extra: &str) -> String {
    common::tank(
        [0.4, 0.1, 0.3],
        [[0.0, 0.0, 0.0], [0.4, 0.1, 0.2]],
        0.01,
        end,
        &format!(
            "[[particles.solids]]\nname = \"box\"\nshape = \"box\"\nmin = [0.08, 0.0, 0.06]\n\
             max = [0.18, 0.1, 0.12]\n\n[solver.viscosity]\nalpha = 0.1\n\n{extra}"
        ),
    )
    .replace("setup = \"tank\"", "setup = \"tank\"\ndimensions = 2")
}

/// Channels of an MCAP file: (topic, schema name, messages).
fn mcap_topics(path: &Path) -> Vec<(String, String, usize)> {
    let bytes = std::fs::read(path).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("indexed summary");
    let counts = |topic: &str| {
        mcap::MessageStream::new(&bytes)
            .unwrap()
            .filter(|m| m.as_ref().unwrap().channel.topic == topic)
            .count()
    };
    summary
        .channels
        .values()
        .map(|c| {
            let schema = c.schema.as_ref().map_or(String::new(), |s| s.name.clone());
            (c.topic.clone(), schema, counts(&c.topic))
        })
        .collect()
}

/// Checks a still-water loads series of a box of volume `v` (m³, 2D m²/m): every value
/// finite; after `settle` seconds F_z within `tol_z` of ρ0 g V and |F_x|, |F_y| within
/// `tol_x` of F_z. Returns the worst relative errors (F_z, F_x, F_y) for printing.
fn check_buoyancy(
    what: &str,
    rows: &[[f64; 7]],
    v: f64,
    settle: f64,
    tol_z: f64,
    tol_x: f64,
) -> (f64, f64, f64) {
    let want = RHO_G * v;
    let (mut ez, mut ex, mut ey) = (0.0f64, 0.0f64, 0.0f64);
    for r in rows {
        assert!(
            r.iter().all(|x| x.is_finite()),
            "{what}: non-finite at t = {}",
            r[0]
        );
        if r[0] >= settle {
            ez = ez.max((r[3] - want).abs() / want);
            ex = ex.max(r[1].abs() / r[3]);
            ey = ey.max(r[2].abs() / r[3]);
        }
    }
    let series: Vec<String> = rows
        .iter()
        .step_by(5)
        .map(|r| format!("{:.3}:{:+.2}%", r[0], 100.0 * (r[3] - want) / want))
        .collect();
    println!("{what}: Fz − ρ0 g V over time: {}", series.join(" "));
    println!(
        "{what}: {} rows; t = 0: Fz = {:.4} (ρ0 g V = {want:.4}); after {settle} s worst \
         |Fz − ρ0 g V|/ρ0 g V = {:.3} %, |Fx|/Fz = {:.3} %, |Fy|/Fz = {:.3} %",
        rows.len(),
        rows[0][3],
        100.0 * ez,
        100.0 * ex,
        100.0 * ey
    );
    assert!(ez < tol_z, "{what}: Fz error {ez}");
    assert!(ex < tol_x && ey < tol_x, "{what}: Fx {ex}, Fy {ey}");
    (ez, ex, ey)
}

/// 0.3 s of still water in 2D around a box held clear of the floor. Bounds (the issue's):
/// - F_z within 3 % of ρ0 g V = 58.86 N/m and |F_x| within 2 % of F_z at every sample after
///   the first 0.05 s (the start's acoustic transient; the probes' 2D test settles as
///   fast), every value finite, F_y = 0 and of the moments only M_y non-zero (2D);
/// - |M_y| below 1 % of F_z × the box's length 0.1 m (the hydrostatic pressure field has no
///   moment about the faces' centroid; the dynamic part is small in still water);
/// - `loads_box.csv` has one row per multiple of loads_interval = 0.015 s (its own interval,
///   not the diagnostics' 0.006 s): 21 rows, each at the first snapshot at or after its
///   multiple (0 … 0.3 s); `loads_box_ref.csv` names the
///   faces' centroid (0.13, 0, 0.09) and their total length 0.32 m; `/loads/box` has one
///   message per row, schema `runup.Load.box`;
/// - no particle is lost (budget 0).
///
/// Measured at HEAD a9c911e: F_z 0.05 % low at t = 0, worst 0.65 % after 0.05 s;
/// |F_x|/F_z ≤ 0.085 %; |M_y| ≤ 0.014 % of F_z·L.
#[test]
fn box_under_still_water_reads_its_buoyancy_in_2d() {
    let dir = tempfile::tempdir().unwrap();
    let mut o = RunOptions::new(dir.path());
    o.threads = 2;
    let text = tank_2d(0.3, "[diagnostics]\nloads_interval = 0.015\n");
    let s = run(common::scene(&text), o).unwrap();
    common::assert_losses(
        &s.losses,
        0,
        "box_under_still_water_reads_its_buoyancy_in_2d",
    ); // measured: 0
    assert_eq!(s.particles_lost, 0, "particle-loss budget: 0");
    let d = dir.path();
    let rows = read_loads_csv(&d.join("loads_box.csv")).unwrap();
    assert_eq!(rows.len(), 21, "0, 0.015, …, 0.3 s");
    for (k, r) in rows.iter().enumerate() {
        // The first snapshot at or after each multiple: snapshots come at the first step at
        // or after each multiple of the diagnostics interval, 0.006 s (steps ≈ 0.2 ms).
        let due = 0.015 * k as f64;
        assert!(
            r[0] >= due - 1e-9 && r[0] < due + 0.007,
            "row {k} at {}",
            r[0]
        );
        assert_eq!((r[2], r[4], r[6]), (0.0, 0.0, 0.0), "2D: Fy, Mx, Mz");
    }
    check_buoyancy("2D box", &rows, 0.1 * 0.06, 0.05, 0.03, 0.02);
    let fz = rows.last().unwrap()[3];
    let my = rows
        .iter()
        .filter(|r| r[0] >= 0.05)
        .map(|r| r[5].abs())
        .fold(0.0, f64::max);
    println!(
        "2D box: worst |My| after 0.05 s = {my:.3e} N m/m ({:.3} % of Fz·L)",
        100.0 * my / (fz * 0.1)
    );
    assert!(my < 0.01 * fz * 0.1, "My {my}");
    let r = read_loads_reference(&d.join("loads_box_ref.csv")).unwrap();
    println!("2D box reference: {r:?}");
    assert!(
        (r.point[0] - 0.13).abs() < 1e-12 && r.point[1] == 0.0,
        "{r:?}"
    );
    assert!((r.point[2] - 0.09).abs() < 1e-12, "{r:?}");
    assert!((r.area - 0.32).abs() < 1e-12, "{r:?}");
    assert_eq!(r.faces, 32);
    let topics = mcap_topics(&d.join("run.mcap"));
    let t = topics
        .iter()
        .find(|t| t.0 == "/loads/box")
        .unwrap_or_else(|| panic!("/loads/box missing from {topics:?}"));
    assert_eq!((t.1.as_str(), t.2), ("runup.Load.box", rows.len()));
    let bytes = std::fs::read(d.join("run.mcap")).unwrap();
    let mut n = 0;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic == "/loads/box" {
            let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
            // serde_json parses floats to within an ulp (not bit for bit).
            let fz = v["fz"].as_f64().unwrap();
            assert!(
                (fz - rows[n][3]).abs() <= 1e-14 * fz.abs(),
                "{v} vs {:?}",
                rows[n]
            );
            let t = v["sim_time"].as_f64().unwrap();
            assert!(
                (t - rows[n][0]).abs() <= 1e-15 * t.abs(),
                "{v} vs {:?}",
                rows[n]
            );
            let schema = m.channel.schema.as_ref().unwrap();
            let schema: serde_json::Value = serde_json::from_slice(&schema.data).unwrap();
            let text = schema["description"].as_str().unwrap();
            let at = format!("({}, {}, {}) m", r.point[0], r.point[1], r.point[2]);
            assert!(
                text.contains(&at) && text.contains("loads_box_ref.csv"),
                "{text}"
            );
            n += 1;
        }
    }
    assert_eq!(n, rows.len());
}

/// The same in 3D, cheaply: a 0.3 × 0.12 × 0.3 m tank, water 0.2 m deep, dp = 2 cm
/// (900 cells), a box 0.1 × 0.04 × 0.06 m (V = 2.4e-4 m³, ρ0 g V = 2.354 N) clear of the
/// floor and the walls and off the tank's centre in x and y, 0.3 s with α = 0.1. Every value
/// finite; loss budget 0; loads_interval defaults to the gauges' interval (here the
/// diagnostics interval, 0.006 s: 51 rows). At this resolution (the box is 3 particles
/// high) F_z oscillates with the tank's start-up oscillation (period ≈ 0.06 s, decaying
/// under α) about a level ≈ 2 % high, so the bounds are: the mean of F_z over the samples
/// after 0.15 s within 3 % of ρ0 g V; every sample after 0.1 s within 4 %; |F_x|, |F_y|
/// within 2 % of F_z. Measured at HEAD a9c911e: F_z 0.06 % low at t = 0, +4.4 % at 0.03 s,
/// worst 3.22 % after 0.1 s, +2.0 % at 0.3 s, mean after 0.15 s +2.25 %; |F_x|/F_z ≤ 0.074 %,
/// |F_y|/F_z ≤ 0.33 %. (The integration itself is exact to 0.07 % on a hydrostatic lattice,
/// `loads::tests`: the offset is the solver's pressure field at dp = 2 cm, not the loads'.)
#[test]
fn box_under_still_water_reads_its_buoyancy_in_3d() {
    let dir = tempfile::tempdir().unwrap();
    let mut o = RunOptions::new(dir.path());
    o.threads = 2;
    let text = common::tank(
        [0.3, 0.12, 0.3],
        [[0.0, 0.0, 0.0], [0.3, 0.12, 0.2]],
        0.02,
        0.3,
        "[[particles.solids]]\nshape = \"box\"\nmin = [0.06, 0.02, 0.06]\n\
         max = [0.16, 0.06, 0.12]\n\n[solver.viscosity]\nalpha = 0.1\n",
    );
    let s = run(common::scene(&text), o).unwrap();
    common::assert_losses(
        &s.losses,
        0,
        "box_under_still_water_reads_its_buoyancy_in_3d",
    ); // measured: 0
    assert_eq!(s.particles_lost, 0, "particle-loss budget: 0");
    // The solid is unnamed: `solid0`.
    let rows = read_loads_csv(&dir.path().join("loads_solid0.csv")).unwrap();
    assert_eq!(rows.len(), 51);
    let v = 0.1 * 0.04 * 0.06;
    check_buoyancy("3D box", &rows, v, 0.1, 0.04, 0.02);
    let late: Vec<f64> = rows.iter().filter(|r| r[0] >= 0.15).map(|r| r[3]).collect();
    let mean = late.iter().sum::<f64>() / late.len() as f64;
    let err = (mean - RHO_G * v).abs() / (RHO_G * v);
    println!(
        "3D box: mean Fz over {} samples after 0.15 s: {:.3} % from ρ0 g V",
        late.len(),
        100.0 * err
    );
    assert!(err < 0.03, "3D box: mean Fz error {err}");
}

/// A run stopped at its checkpoint near t = 0.1 s and resumed (its loads CSV copied over, as
/// a run that died would leave it) writes loads rows identical, as text, to the
/// uninterrupted run's: the schedule travels in the checkpoint's `loads` section, and rows
/// after the checkpoint's time are dropped. Loss budget 0 in both; every value finite.
#[test]
fn resumed_loads_write_the_rows_of_the_uninterrupted_run() {
    let dir = tempfile::tempdir().unwrap();
    let text = tank_2d(
        0.16,
        "[diagnostics]\nloads_interval = 0.01\n\n[checkpoint]\ninterval = 0.05\nkeep = 10\n",
    );
    let straight = dir.path().join("straight");
    let mut o = RunOptions::new(&straight);
    o.threads = 1;
    let full = run(common::scene(&text), o).unwrap();
    common::assert_losses(
        &full.losses,
        0,
        "resumed_loads_write_the_rows_of_the_uninterrupted_run",
    ); // measured: 0
    assert_eq!(full.particles_lost, 0, "particle-loss budget: 0");
    let ck = std::fs::read_dir(&straight)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "runup"))
        .map(|p| read_checkpoint(&p).unwrap())
        .find(|c| c.time > 0.09 && c.time < 0.12)
        .expect("a checkpoint near 0.1 s");
    assert!(ck.sections.iter().any(|(n, _)| n == "loads"));
    let resumed = dir.path().join("resumed");
    std::fs::create_dir_all(&resumed).unwrap();
    std::fs::copy(
        straight.join("loads_box.csv"),
        resumed.join("loads_box.csv"),
    )
    .unwrap();
    let mut o = RunOptions::new(&resumed);
    o.threads = 1;
    o.resume = Some(ck);
    let s = run(common::scene(&text), o).unwrap();
    common::assert_losses(
        &s.losses,
        0,
        "resumed_loads_write_the_rows_of_the_uninterrupted_run",
    ); // measured: 0
    assert_eq!(s.particles_lost, 0);
    assert_eq!(s.final_state_hash, full.final_state_hash);
    let a = std::fs::read_to_string(straight.join("loads_box.csv")).unwrap();
    let b = std::fs::read_to_string(resumed.join("loads_box.csv")).unwrap();
    println!("resume: {} lines each", a.lines().count());
    assert_eq!(a.lines().count(), 18, "header + 0, 0.01, …, 0.16 s");
    assert_eq!(a, b);
    for r in read_loads_csv(&resumed.join("loads_box.csv")).unwrap() {
        assert!(r.iter().all(|v| v.is_finite()), "{r:?}");
    }
}

/// A scene without solids writes no loads files and no `/loads/` topic.
#[test]
fn no_solids_no_loads() {
    let dir = tempfile::tempdir().unwrap();
    let text = common::tank(
        [0.2, 0.1, 0.2],
        [[0.0, 0.0, 0.0], [0.2, 0.1, 0.1]],
        0.02,
        0.02,
        "[diagnostics]\nloads_interval = 0.005\n",
    );
    let mut o = RunOptions::new(dir.path());
    o.threads = 1;
    let s = run(common::scene(&text), o).unwrap();
    common::assert_losses(&s.losses, 0, "no_solids_no_loads"); // measured: 0
    assert_eq!(s.particles_lost, 0, "particle-loss budget: 0");
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(!names.iter().any(|n| n.starts_with("loads_")), "{names:?}");
    let topics = mcap_topics(&dir.path().join("run.mcap"));
    assert!(
        !topics.iter().any(|t| t.0.starts_with("/loads/")),
        "{topics:?}"
    );
}

/// `diagnostics.loads_interval` must be a positive, finite number: zero, negative, infinite,
/// NaN and a string are refused, naming the key.
#[test]
fn bad_loads_interval_is_refused_naming_the_key() {
    for bad in ["0.0", "-0.5", "inf", "nan", "\"often\""] {
        let text = tank_2d(0.1, &format!("[diagnostics]\nloads_interval = {bad}\n"));
        let e = prepare(
            &Source::Text {
                text,
                name: "scene.toml".into(),
            },
            &[],
        )
        .err()
        .unwrap_or_else(|| panic!("loads_interval = {bad} accepted"));
        let e = format!("{e:#}");
        assert!(e.contains("loads_interval"), "{bad}: {e}");
        if !bad.starts_with('"') {
            assert!(e.contains("positive"), "{bad}: {e}");
        }
    }
}
