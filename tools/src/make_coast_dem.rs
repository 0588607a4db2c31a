//! `make-coast-dem`: writes the synthetic coast that runup's default scene and its full-size
//! reproduction of Debroux, Prakash & Cleary (2001) run on.
//!
//! Usage: `cargo run -p runup-tools --bin make-coast-dem -- [OUT.asc]`
//! (default `configs/coast_default.asc`).
//!
//! The grid is an ESRI ASCII grid with `xllcorner 0`, `yllcorner 0`, `cellsize 10`: 300 × 420
//! cells covering x (east) in [0, 3000] m and y (north) in [0, 4200] m, elevations in metres
//! rounded to 0.01 m. Sea level is z = 0. From south to north, with the wavy shoreline
//! `y_shore(x) = 2300 + 40·sin(2πx/1500)` m:
//!
//! - **Wave-maker strip**, y < 100 m: flat seabed at z = −125 m (the wave-maker starts at y = 100).
//! - **Seabed**, 100 m ≤ y < y_shore: depth falls linearly from 125 m at y = 100 to 0 at the
//!   shoreline (about 4.1·10⁸ m³ of water north of y = 100; ~137,000 fluid particles at 13 m
//!   spacing once the fluid keeps its distance r0 from the seabed).
//! - **Beach**, the next 300 m: rises linearly to +4 m.
//! - **Coastal plain**, the next 500 m: rises linearly from +4 to +15 m.
//! - **Mountains**, the rest: rise smoothly (slope continuous with the plain, then quadratic) to
//!   an irregular ridge at the north edge of about +250 m (±25 m of smooth undulation), with a few
//!   smooth hills on the slopes; cut by a main valley (centre near x = 1500 m, meandering
//!   ±25 m, about 150 m wide) whose floor starts at plain level and rises inland to about +60 m,
//!   and two narrower, shallower valleys near x = 700 m and x = 2300 m.
//!
//! Every piece meets the next at equal height, so the surface is continuous; it is finite
//! everywhere.

use std::f64::consts::{PI, TAU};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use runup_dem::{write_esri_ascii, Dem};

/// Grid spacing \[m\].
const CELL: f64 = 10.0;
/// Cells east.
const NCOLS: usize = 300;
/// Cells north.
const NROWS: usize = 420;
/// North edge of the grid \[m\].
const Y_NORTH: f64 = NROWS as f64 * CELL;
/// Seabed depth offshore \[m\].
const DEPTH: f64 = 125.0;
/// South end of the sloping seabed, where the wave-maker starts \[m\].
const Y_WAVE_MAKER: f64 = 100.0;
/// Beach width \[m\] and height at its top \[m\].
const BEACH: (f64, f64) = (300.0, 4.0);
/// Plain width \[m\] and height at its inland edge \[m\].
const PLAIN: (f64, f64) = (500.0, 15.0);
/// Mean ridge height at the north edge \[m\].
const RIDGE: f64 = 250.0;

/// A valley cut into the mountains.
struct Valley {
    /// Centre where it opens onto the plain \[m\].
    x: f64,
    /// Half-width of the cross-section \[m\]; the width at half depth is equal to this.
    half_width: f64,
    /// Fraction of the height above the floor that is cut away at the centre line.
    cut: f64,
    /// Floor rise per metre inland: linear and quadratic coefficients.
    rise: (f64, f64),
}

/// The main valley and two minor ones.
const VALLEYS: [Valley; 3] = [
    Valley {
        x: 1500.0,
        half_width: 150.0,
        cut: 1.0,
        rise: (0.02, 2.0e-5),
    },
    Valley {
        x: 700.0,
        half_width: 80.0,
        cut: 0.6,
        rise: (0.03, 4.0e-5),
    },
    Valley {
        x: 2300.0,
        half_width: 70.0,
        cut: 0.5,
        rise: (0.03, 4.0e-5),
    },
];

/// Hills on the mountain slopes: (x, y, radius, height) \[m\].
const HILLS: [(f64, f64, f64, f64); 5] = [
    (300.0, 3700.0, 220.0, 35.0),
    (1050.0, 3900.0, 260.0, 45.0),
    (1950.0, 3550.0, 200.0, 30.0),
    (2650.0, 3950.0, 240.0, 40.0),
    (2200.0, 4150.0, 180.0, 25.0),
];

fn main() -> Result<()> {
    let Some(out) = output_path()? else {
        println!("{USAGE}   (default {DEFAULT_OUT})");
        return Ok(());
    };
    let dem = Dem::from_fn(NCOLS, NROWS, CELL, |x, y| {
        (coast_height(x, y) * 100.0).round() / 100.0
    });
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let file = File::create(&out).with_context(|| format!("creating {}", out.display()))?;
    let mut writer = BufWriter::new(file);
    write_esri_ascii(&dem, &mut writer)
        .and_then(|()| writer.flush())
        .with_context(|| format!("writing {}", out.display()))?;
    let bytes = std::fs::metadata(&out)?.len();
    let (lo, hi) = dem.z_range();
    println!(
        "wrote {} ({NCOLS} × {NROWS} cells of {CELL} m, {bytes} bytes, z in [{lo}, {hi}] m)",
        out.display()
    );
    Ok(())
}

/// Command line synopsis.
const USAGE: &str = "usage: make-coast-dem [OUT.asc]";
/// Where the DEM goes when no path is given.
const DEFAULT_OUT: &str = "configs/coast_default.asc";

/// The output path from the command line (the default if none); `None` if help was asked for.
fn output_path() -> Result<Option<PathBuf>> {
    let mut args = std::env::args_os().skip(1);
    let out = match args.next() {
        None => PathBuf::from(DEFAULT_OUT),
        Some(a) if a == "-h" || a == "--help" => return Ok(None),
        Some(a) => PathBuf::from(a),
    };
    if args.next().is_some() {
        bail!("{USAGE}: expected at most one argument");
    }
    Ok(Some(out))
}

/// Shoreline (z = 0) position north \[m\] at `x`.
fn y_shore(x: f64) -> f64 {
    2300.0 + 40.0 * (TAU * x / 1500.0).sin()
}

/// Terrain height \[m, sea level 0\] at local `(x, y)` \[m\].
fn coast_height(x: f64, y: f64) -> f64 {
    let shore = y_shore(x);
    let beach_top = shore + BEACH.0;
    let plain_top = beach_top + PLAIN.0;
    if y < Y_WAVE_MAKER {
        -DEPTH
    } else if y < shore {
        -DEPTH * (shore - y) / (shore - Y_WAVE_MAKER)
    } else if y < beach_top {
        BEACH.1 * (y - shore) / BEACH.0
    } else if y < plain_top {
        BEACH.1 + (PLAIN.1 - BEACH.1) * (y - beach_top) / PLAIN.0
    } else {
        mountain_height(x, y - plain_top, Y_NORTH - plain_top)
    }
}

/// Mountain height at `x`, `d` metres inland of the plain's edge, of a slope `span` metres deep.
fn mountain_height(x: f64, d: f64, span: f64) -> f64 {
    // Slope continuous with the plain, then quadratic up to the ridge.
    let slope = (PLAIN.1 - BEACH.1) / PLAIN.0;
    let ridge =
        RIDGE + 15.0 * (TAU * x / 1100.0 + 0.7).sin() + 10.0 * (TAU * x / 430.0 + 2.1).sin();
    let curve = (ridge - PLAIN.1 - slope * span) / (span * span);
    // Hills grow in smoothly from zero at the plain's edge.
    let fade = smoothstep(d / 400.0);
    let y = Y_NORTH - span + d;
    let hills: f64 = HILLS
        .iter()
        .map(|&(hx, hy, r, h)| h * (-((x - hx).powi(2) + (y - hy).powi(2)) / (r * r)).exp())
        .sum();
    let mut z = PLAIN.1 + slope * d + curve * d * d + fade * hills;
    for v in &VALLEYS {
        let centre = v.x + 25.0 * (TAU * d / 900.0).sin() * smoothstep(d / 300.0);
        let r = (x - centre).abs() / v.half_width;
        if r < 1.0 {
            let floor = PLAIN.1 + v.rise.0 * d + v.rise.1 * d * d;
            let profile = 0.5 * (1.0 + (PI * r).cos());
            z -= (z - floor).max(0.0) * v.cut * profile;
        }
    }
    z
}

/// 0 below 0, 1 above 1, a C¹ cubic in between.
fn smoothstep(t: f64) -> f64 {
    let t = t.clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Samples every `step` metres over the grid.
    fn samples(step: f64) -> impl Iterator<Item = (f64, f64)> {
        let nx = (NCOLS as f64 * CELL / step) as usize;
        let ny = (Y_NORTH / step) as usize;
        (0..=ny).flat_map(move |j| (0..=nx).map(move |i| (i as f64 * step, j as f64 * step)))
    }

    #[test]
    fn profile_meets_its_landmarks() {
        for x in [0.0, 375.0, 1500.0, 2999.0] {
            let s = y_shore(x);
            assert_eq!(coast_height(x, 50.0), -DEPTH);
            assert_eq!(coast_height(x, 100.0), -DEPTH);
            assert!(coast_height(x, s).abs() < 1e-9);
            assert!((coast_height(x, s + 300.0) - 4.0).abs() < 1e-9);
            assert!((coast_height(x, s + 800.0) - 15.0).abs() < 1e-9);
        }
    }

    #[test]
    fn finite_and_continuous() {
        // A 2 m walk: no jump larger than a steep (but finite) slope of 3 allows.
        let step = 2.0;
        for (x, y) in samples(step) {
            let z = coast_height(x, y);
            assert!(z.is_finite(), "({x}, {y})");
            let dx = (coast_height(x + step, y) - z).abs();
            let dy = (coast_height(x, y + step) - z).abs();
            assert!(
                dx < 3.0 * step && dy < 3.0 * step,
                "jump at ({x}, {y}): {dx} {dy}"
            );
        }
    }

    #[test]
    fn ridge_is_about_250_and_valleys_are_low() {
        let north = Y_NORTH - 5.0;
        let ridge: Vec<f64> = (0..300)
            .map(|i| coast_height(5.0 + 10.0 * i as f64, north))
            .collect();
        let mean = ridge.iter().sum::<f64>() / ridge.len() as f64;
        assert!((200.0..300.0).contains(&mean), "{mean}");
        // The main valley floor at the north edge is far below the ridge either side.
        let floor = (1350..1650)
            .map(|x| coast_height(x as f64, north))
            .fold(f64::INFINITY, f64::min);
        assert!(floor < 80.0, "{floor}");
        for xv in [700.0, 2300.0] {
            let low = ((xv - 100.0) as i32..(xv + 100.0) as i32)
                .map(|x| coast_height(x as f64, 3600.0))
                .fold(f64::INFINITY, f64::min);
            let side = coast_height(xv - 200.0, 3600.0).min(coast_height(xv + 200.0, 3600.0));
            assert!(low < side - 20.0, "valley at {xv}: {low} vs {side}");
        }
    }
}
