//! A dam break against an obstacle, with pressure probes on its face, against the measurements
//! of Lobovsky et al. (2014): `configs/dam_break_wall.toml` (issue #27, item 6), with the scene
//! defaults. Reads `$RUNUP_REFERENCE_DATA/dam_break/lobovsky_2014/` (TNL-Project/TNL-SPH, MIT):
//! ignored unless RUNUP_REFERENCE_DATA was set when the tests were built (`.ci/run` sets it).

mod common;

use runup::pipeline::{run, RunOptions};
use runup_diagnostics::metrics;
use runup_writers::{read_loads_csv, read_probe_csv};
use std::path::PathBuf;

const H: f64 = 0.3;
const G: f64 = 9.81;
const RHO_G_H: f64 = 1000.0 * G * H;

/// The record of sensor `n` (the file whose header names it): (t·sqrt(g/H), p/(ρ0 g H)).
fn sensor(n: usize) -> Vec<(f64, f64)> {
    let dir = PathBuf::from(std::env::var_os("RUNUP_REFERENCE_DATA").expect("reference data"))
        .join("dam_break/lobovsky_2014");
    for k in 1..=5 {
        let text = std::fs::read_to_string(dir.join(format!("Fig18_peak_event_5_sensors_{k}.dat")))
            .unwrap();
        if text.lines().next().map(str::trim) == Some(&format!("# sensor {n}")) {
            return text
                .lines()
                .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
                .map(|l| {
                    let mut v = l.split_whitespace().map(|x| x.parse::<f64>().unwrap());
                    (v.next().unwrap(), v.next().unwrap())
                })
                .collect();
        }
    }
    panic!("no Fig18 file has the header \"# sensor {n}\"");
}

/// What a pressure series shows, in (T = t·sqrt(g/H), p/(ρ0 g H)).
#[derive(Debug)]
struct Impact {
    /// First T at which p/(ρ0 g H) exceeds 0.3: the flood's arrival.
    arrival: f64,
    /// Mean p/(ρ0 g H) over T ∈ [3.5, 5.5], after the impact, before the plunging wave
    /// returns.
    plateau: f64,
    /// Largest p/(ρ0 g H).
    peak: f64,
}

fn impact(s: &[(f64, f64)]) -> Impact {
    let arrival = s.iter().find(|p| p.1 > 0.3).map_or(f64::NAN, |p| p.0);
    let window: Vec<f64> = s
        .iter()
        .filter(|p| p.0 >= 3.5 && p.0 <= 5.5)
        .map(|p| p.1)
        .collect();
    Impact {
        arrival,
        plateau: window.iter().sum::<f64>() / window.len() as f64,
        peak: s.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max),
    }
}

/// The flood reaches the block, and the probes on its face (x = 1.61 m) read the experiment's
/// pressures, with the scene defaults (extrapolated free-slip walls). For sensors 1–3 (z = 3,
/// 15, 30 mm; sensor 4 at 80 mm is wetted mostly by the returning wave):
/// - the arrival T = t·sqrt(g/H) (p first above 0.3 ρ0 g H) within 0.1 of the measured
///   (measured at dp = H/30: 2.465, 2.471, 2.508 against 2.444, 2.461, 2.524; the paper's
///   walls, which keep the fluid h off the face and drag the flood on the floor, 2.545–2.548);
/// - the post-impact plateau (mean over T ∈ [3.5, 5.5]) within 55% of the measured (measured
///   +48%, +38%, +42%: 0.991, 0.913, 0.834 ρ0 g H against 0.671, 0.662, 0.589; walls as
///   viscous as the fluid read 4–8% low but let the flood arrive 0.28 late; the paper's walls,
///   probes h off the face, 16–22% low);
/// - the RMS of p/(ρ0 g H) over the record to T = 7 below 0.9 (the paper's walls 0.82–0.93,
///   its model 1.49–1.86 at sensor 1 on the tank wall, docs/accuracy.md, the studies).
///
/// The impact peak is reported, not bounded: the first contact rings at 5–12 ρ0 g H for a
/// few steps (the measured peaks are 3.0, 2.0, 1.5, sampled at 20 kHz), the acoustic spike of
/// weakly compressible SPH. The loads on the block must be finite at every row. Particle-loss
/// budget: 0.5% of the fluid (measured 0); nothing non-finite (a NaN particle is removed and
/// counted as lost).
#[test]
#[cfg_attr(
    not(runup_reference_data),
    ignore = "reads ../shared/data: build and run with RUNUP_REFERENCE_DATA set"
)]
fn probes_on_the_block_read_the_measured_pressures() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/dam_break_wall.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut o = RunOptions::new(dir.path());
    o.threads = 2;
    let t0 = std::time::Instant::now();
    let p = common::scene(&text);
    let fluid = p.generated.particles.count(runup_state::Kind::Fluid);
    let s = run(p, o).unwrap();
    common::assert_losses(
        &s.losses,
        0,
        "probes_on_the_block_read_the_measured_pressures",
    ); // measured: 0
    println!(
        "dam_break_wall: {fluid} fluid, {} steps in {:.1} s wall, lost {}",
        s.steps,
        t0.elapsed().as_secs_f64(),
        s.particles_lost
    );
    assert!(
        (s.particles_lost as f64) <= 0.005 * fluid as f64,
        "particle-loss budget 0.5%: lost {}",
        s.particles_lost
    );
    let scale = (G / H).sqrt();
    let mut failures = Vec::new();
    for n in 1..=3 {
        let (_, rows) = read_probe_csv(&dir.path().join(format!("probe_S{n}.csv"))).unwrap();
        let sim: Vec<(f64, f64)> = rows
            .iter()
            .map(|r| {
                // An empty field (NaN) is a dry probe: atmospheric pressure, 0.
                assert!(
                    !r[1].is_infinite(),
                    "S{n}: infinite pressure at t = {}",
                    r[0]
                );
                (
                    r[0] * scale,
                    if r[1].is_nan() { 0.0 } else { r[1] / RHO_G_H },
                )
            })
            .collect();
        let reference: Vec<(f64, f64)> = sensor(n).into_iter().filter(|p| p.0 <= 7.0).collect();
        let rms = metrics::rms_error(&sim, &reference).unwrap();
        let (a, b) = (impact(&sim), impact(&reference));
        println!(
            "S{n}: arrival T {:.3} (measured {:.3}), plateau {:.3} (measured {:.3}, {:+.1}%), \
             peak {:.3} (measured {:.3}), RMS {rms:.3}",
            a.arrival,
            b.arrival,
            a.plateau,
            b.plateau,
            100.0 * (a.plateau / b.plateau - 1.0),
            a.peak,
            b.peak
        );
        if (a.arrival - b.arrival).abs() >= 0.1 {
            failures.push(format!("S{n}: arrival {a:?} vs {b:?}"));
        }
        if (a.plateau / b.plateau - 1.0).abs() >= 0.55 {
            failures.push(format!("S{n}: plateau {a:?} vs {b:?}"));
        }
        if rms >= 0.9 {
            failures.push(format!("S{n}: RMS {rms}"));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
    let loads = read_loads_csv(&dir.path().join("loads_block.csv")).unwrap();
    let fx = loads.iter().map(|r| r[1]).fold(f64::NEG_INFINITY, f64::max);
    for r in &loads {
        assert!(r.iter().all(|v| v.is_finite()), "loads row {r:?}");
    }
    println!("block: largest F_x {fx:.1} N/m");
}
