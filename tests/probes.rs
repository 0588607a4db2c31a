//! Point probes end to end: pressure on a tank's floor and side wall, velocity and a surface
//! line in still water, their CSVs and MCAP topics; a resumed run's probe rows are the
//! uninterrupted run's; 2D gauges and probes read still water.

mod common;

use runup::pipeline::{run, RunOptions};
use runup_writers::{read_checkpoint, read_gauges_csv, read_probe_csv};
use std::path::Path;

const RHO_G: f64 = 1000.0 * 9.81;

/// The probes of the still-water tanks below (water 0.2 m deep, tank 0.3 m long).
const PROBES: &str = r#"
[[diagnostics.probes]]
name = "floor"
quantity = "pressure"
point = [0.15, 0.05, 0.0]

[[diagnostics.probes]]
name = "wall"
quantity = "pressure"
point = [0.0, 0.05, 0.1]
interval = 0.02

[[diagnostics.probes]]
name = "vel"
quantity = "velocity"
point = [0.15, 0.05, 0.1]

[[diagnostics.probes]]
name = "line"
quantity = "surface"
start = [0.09, 0.05]
end = [0.21, 0.05]
count = 4

[[diagnostics.probes]]
name = "air"
quantity = "pressure"
point = [0.15, 0.05, 0.28]
"#;

/// Still water 0.2 m deep in a 0.3 × 0.1 × 0.3 m tank, dp = 2 cm (750 fluid particles),
/// `end` seconds, with [`PROBES`] and `extra`.
fn still_tank(end: f64, extra: &str) -> String {
    common::tank(
        [0.3, 0.1, 0.3],
        [[0.0, 0.0, 0.0], [0.3, 0.1, 0.2]],
        0.02,
        end,
        &format!("{PROBES}\n{extra}"),
    )
}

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

/// 0.3 s of still water (≈ 20 sound crossings of the depth at c = 10·sqrt(g·0.2)), with
/// artificial viscosity α = 0.1 (as stages/solver/tests/still_water.rs) to damp the start's acoustic
/// oscillation. Bounds:
/// - the floor probe (bed, mid-tank) and the wall probe (on the side wall's face, 0.1 m =
///   5 dp deep) read ρ0 g d within 4 % at every sample after the first 0.1 s. Measured with
///   the default extrapolated walls: floor 3.0 %, wall 3.4 % (with DBC walls 2.4 % and 2.2 %;
///   without α: 3.6 % and 2.8 %): the solver's own pressure oscillates about hydrostatic
///   after the start, while the interpolation itself is exact to 0.02 % on a hydrostatic
///   lattice (`probes::tests`), so the 4 % is the solver's, not the probe's;
/// - the velocity probe |v| < 0.05·sqrt(g d), d = 0.2 m;
/// - the surface line reads the still level 0.2 m within dp/10 at every point and sample (the
///   gauges' algorithm; all points are more than 2h from the walls);
/// - the probe above the water (0.08 m over it, > 2h) is dry: empty CSV fields, JSON null;
/// - every value of every other probe is finite; no particle is lost (budget 0);
/// - probe_NAME.csv per probe (the wall's every 0.02 s, the others on gauge_interval
///   = diagnostics_interval = 0.006 s), probe_line_points.csv, and one `/probes/NAME` MCAP
///   topic per probe with its schema and one message per CSV row.
#[test]
fn probes_read_hydrostatic_pressure_and_rest_in_still_water() {
    let dir = tempfile::tempdir().unwrap();
    let mut o = RunOptions::new(dir.path());
    o.threads = 2;
    let s = run(
        common::scene(&still_tank(0.3, "[solver.viscosity]\nalpha = 0.1\n")),
        o,
    )
    .unwrap();
    common::assert_losses(
        &s.losses,
        0,
        "probes_read_hydrostatic_pressure_and_rest_in_still_water",
    ); // measured: 0
    assert_eq!(s.particles_lost, 0, "particle-loss budget: 0");
    let d = dir.path();
    let read = |name: &str| read_probe_csv(&d.join(format!("probe_{name}.csv"))).unwrap();
    for (name, depth) in [("floor", 0.2), ("wall", 0.1)] {
        let (cols, rows) = read(name);
        assert_eq!(cols, ["p"]);
        let want = RHO_G * depth;
        let mut worst: f64 = 0.0;
        for r in &rows {
            assert!(
                r[1].is_finite(),
                "{name}: non-finite or dry at t = {}",
                r[0]
            );
            if r[0] >= 0.1 {
                worst = worst.max((r[1] - want).abs() / want);
            }
        }
        println!(
            "{name}: {} rows, worst |p − ρ0 g d|/ρ0 g d after 0.1 s = {:.3} %",
            rows.len(),
            100.0 * worst
        );
        assert!(worst < 0.04, "{name}: {worst}");
    }
    let (_, wall) = read("wall");
    let (_, floor) = read("floor");
    assert_eq!(wall.len(), 16, "0, 0.02, …, 0.30 s");
    assert!(floor.len() >= 50, "{} floor rows", floor.len());
    let (cols, vel) = read("vel");
    assert_eq!(cols, ["vx", "vy", "vz"]);
    let scale = 0.05 * (9.81f64 * 0.2).sqrt();
    let vmax = vel
        .iter()
        .map(|r| {
            assert!(r[1..].iter().all(|v| v.is_finite()), "vel at t = {}", r[0]);
            (r[1] * r[1] + r[2] * r[2] + r[3] * r[3]).sqrt()
        })
        .fold(0.0, f64::max);
    println!("vel: max |v| = {vmax:.3e} m/s (bound {scale:.3e})");
    assert!(vmax < scale);
    let (cols, line) = read("line");
    assert_eq!(cols, ["eta_0", "eta_1", "eta_2", "eta_3"]);
    let worst = line
        .iter()
        .flat_map(|r| r[1..].iter())
        .map(|eta| {
            assert!(eta.is_finite());
            (eta - 0.2).abs()
        })
        .fold(0.0, f64::max);
    println!("line: worst |eta − 0.2| = {:.3} dp", worst / 0.02);
    assert!(worst < 0.1 * 0.02);
    let points = std::fs::read_to_string(d.join("probe_line_points.csv")).unwrap();
    let mut lines = points.lines();
    assert_eq!(lines.next(), Some("column,x,y,bed"));
    for (k, l) in lines.enumerate() {
        let f: Vec<&str> = l.split(',').collect();
        assert_eq!(f[0], format!("eta_{k}"));
        let x: f64 = f[1].parse().unwrap();
        assert!((x - (0.09 + 0.04 * k as f64)).abs() < 1e-12, "{l}");
        assert_eq!((f[2], f[3]), ("0.05", "0"), "{l}");
    }
    let (_, air) = read("air");
    assert!(air.iter().all(|r| r[1].is_nan()), "above the water: dry");
    let text = std::fs::read_to_string(d.join("probe_air.csv")).unwrap();
    assert!(
        text.lines().nth(1).unwrap().ends_with(','),
        "dry is an empty field"
    );

    let topics = mcap_topics(&d.join("run.mcap"));
    for name in ["floor", "wall", "vel", "line", "air"] {
        let topic = format!("/probes/{name}");
        let t = topics
            .iter()
            .find(|t| t.0 == topic)
            .unwrap_or_else(|| panic!("{topic} missing from {topics:?}"));
        assert_eq!(t.1, format!("runup.Probe.{name}"));
        assert_eq!(t.2, read(name).1.len(), "{topic}: one message per CSV row");
    }
    // The messages are JSON with the CSV's columns; dry is null.
    let bytes = std::fs::read(d.join("run.mcap")).unwrap();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic == "/probes/air" || m.channel.topic == "/probes/vel" {
            let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
            if m.channel.topic == "/probes/air" {
                assert!(v["p"].is_null(), "{v}");
            } else {
                assert!(v["vx"].is_number() && v["vz"].is_number(), "{v}");
            }
        }
    }
}

/// A run stopped at its checkpoint at t ≈ 0.1 s and resumed (its probe CSVs copied over, as
/// a run that died would leave them) writes probe rows identical, as text, to the
/// uninterrupted run's: the probes' schedules travel in the checkpoint's `probes` section,
/// and rows after the checkpoint's time are dropped. Loss budget 0 in both.
#[test]
fn resumed_probes_write_the_rows_of_the_uninterrupted_run() {
    let dir = tempfile::tempdir().unwrap();
    let text = still_tank(0.16, "[checkpoint]\ninterval = 0.05\nkeep = 10\n");
    let straight = dir.path().join("straight");
    let mut o = RunOptions::new(&straight);
    o.threads = 1;
    let full = run(common::scene(&text), o).unwrap();
    common::assert_losses(
        &full.losses,
        0,
        "resumed_probes_write_the_rows_of_the_uninterrupted_run",
    ); // measured: 0
    assert_eq!(full.particles_lost, 0, "particle-loss budget: 0");
    let ck = std::fs::read_dir(&straight)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "runup"))
        .map(|p| read_checkpoint(&p).unwrap())
        .find(|c| c.time > 0.09 && c.time < 0.12)
        .expect("a checkpoint near 0.1 s");
    assert!(ck.sections.iter().any(|(n, _)| n == "probes"));
    let resumed = dir.path().join("resumed");
    std::fs::create_dir_all(&resumed).unwrap();
    let names = ["floor", "wall", "vel", "line", "air"];
    for name in names {
        let f = format!("probe_{name}.csv");
        std::fs::copy(straight.join(&f), resumed.join(&f)).unwrap();
    }
    let mut o = RunOptions::new(&resumed);
    o.threads = 1;
    o.resume = Some(ck);
    let s = run(common::scene(&text), o).unwrap();
    common::assert_losses(
        &s.losses,
        0,
        "resumed_probes_write_the_rows_of_the_uninterrupted_run",
    ); // measured: 0
    assert_eq!(s.particles_lost, 0);
    assert_eq!(s.final_state_hash, full.final_state_hash);
    for name in names {
        let f = format!("probe_{name}.csv");
        let a = std::fs::read_to_string(straight.join(&f)).unwrap();
        let b = std::fs::read_to_string(resumed.join(&f)).unwrap();
        assert!(a.lines().count() > 5, "{f}");
        assert_eq!(a, b, "{f}");
        if name != "air" {
            for r in read_probe_csv(&resumed.join(&f)).unwrap().1 {
                assert!(r.iter().all(|v| v.is_finite()), "{f}: {r:?}");
            }
        }
    }
}

/// Still water in a 2D tank (0.2 m deep, dp = 1 cm, one layer at y = 0): a gauge in the
/// middle reads the still level within dp/10 at every sample (the 2D gauge bias was
/// 0.7–0.9 dp before the gauges used the 2D kernels), and pressure probes on the floor and on
/// the side wall 0.1 m deep read ρ0 g d within 3 % after the first 0.05 s (measured: gauge
/// 0.004 dp, floor 0.43 %, wall 0.99 %). Loss budget 0; every value finite.
#[test]
fn gauges_and_probes_read_still_water_in_2d() {
    let dp = 0.01;
    let text = common::tank(
        [0.4, 0.1, 0.3],
        [[0.0, 0.0, 0.0], [0.4, 0.1, 0.2]],
        dp,
        0.3,
        "[diagnostics]\ngauges = [ { name = \"mid\", xy = [0.2, 0.05] } ]\n\n\
         [[diagnostics.probes]]\nname = \"floor\"\nquantity = \"pressure\"\npoint = [0.2, 0.05, 0.0]\n\n\
         [[diagnostics.probes]]\nname = \"wall\"\nquantity = \"pressure\"\npoint = [0.4, 0.05, 0.1]\n",
    )
    .replace("setup = \"tank\"", "setup = \"tank\"\ndimensions = 2");
    let dir = tempfile::tempdir().unwrap();
    let mut o = RunOptions::new(dir.path());
    o.threads = 2;
    let s = run(common::scene(&text), o).unwrap();
    common::assert_losses(&s.losses, 0, "gauges_and_probes_read_still_water_in_2d"); // measured: 0
    assert_eq!(s.particles_lost, 0, "particle-loss budget: 0");
    let g = read_gauges_csv(&dir.path().join("gauges.csv")).unwrap();
    let worst = g[0]
        .1
        .iter()
        .map(|r| {
            assert!(r[1].is_finite(), "gauge dry or NaN at {}", r[0]);
            (r[1] - 0.2).abs()
        })
        .fold(0.0, f64::max);
    println!(
        "2D gauge: worst |eta − 0.2| = {:.3} dp over {} samples",
        worst / dp,
        g[0].1.len()
    );
    assert!(g[0].1.len() >= 40);
    assert!(worst < 0.1 * dp, "{} dp", worst / dp);
    for (name, depth) in [("floor", 0.2), ("wall", 0.1)] {
        let (_, rows) = read_probe_csv(&dir.path().join(format!("probe_{name}.csv"))).unwrap();
        let want = RHO_G * depth;
        let worst = rows
            .iter()
            .map(|r| {
                assert!(r[1].is_finite(), "{name} at {}", r[0]);
                if r[0] >= 0.05 {
                    (r[1] - want).abs() / want
                } else {
                    0.0
                }
            })
            .fold(0.0, f64::max);
        println!(
            "2D {name}: worst pressure error after 0.05 s = {:.3} %",
            100.0 * worst
        );
        assert!(worst < 0.03, "{name}: {worst}");
    }
}
