//! `runup render LOG|DIR --at T,… --view V,… --out DIR`: PNG snapshots of the fluid over the
//! shaded terrain from a run's log alone (its resumed parts read as one), like the paper's
//! Fig. 2 (front) and 3 (back); see [`runup_writers::render`]. When the output folder holds
//! the run's `report.md`, a strip of the snapshots is added to it.

use anyhow::{bail, Context, Result};
use clap::Args;
use runup_writers::render::{render, Snapshot, Surface, View};
use runup_writers::{PointFrame, ReadError, TOPIC_BOUNDARY, TOPIC_PARTICLES, TOPIC_TERRAIN};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// `runup render`'s arguments.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// MCAP log (`run.mcap`), or a run's output folder.
    pub file: PathBuf,
    /// Simulated times in seconds, comma-separated; each takes the frame nearest to it.
    #[arg(long, value_delimiter = ',', required = true)]
    pub at: Vec<f64>,
    /// Views, comma-separated: front (from the sea, looking north), back (looking south), top,
    /// or AZIMUTH:ELEVATION in degrees (azimuth clockwise from north, elevation below the
    /// horizon in (0, 90]).
    #[arg(long, value_delimiter = ',', default_value = "front")]
    pub view: Vec<String>,
    /// Output folder (default: the log's folder).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Image size, WIDTHxHEIGHT pixels.
    #[arg(long, default_value = "1200x800")]
    pub size: String,
    /// Speed at the top of the colour scale in m/s (default: the 99th percentile over the
    /// frames drawn).
    #[arg(long)]
    pub speed_max: Option<f64>,
}

/// The median distance to the nearest other point over a sample: the fluid spacing.
fn spacing(points: &[[f32; 3]]) -> f64 {
    let step = (points.len() / 256).max(1);
    let mut d: Vec<f64> = points
        .iter()
        .step_by(step)
        .filter_map(|a| {
            points
                .iter()
                .map(|b| {
                    let q = [0, 1, 2].map(|k| f64::from(a[k] - b[k]));
                    q[0] * q[0] + q[1] * q[1] + q[2] * q[2]
                })
                .filter(|&r| r > 0.0)
                .fold(None, |m: Option<f64>, r| Some(m.map_or(r, |m| m.min(r))))
        })
        .map(f64::sqrt)
        .collect();
    d.sort_by(f64::total_cmp);
    d.get(d.len() / 2).copied().unwrap_or(1.0)
}

/// One frame to draw: time, fluid positions, their speeds, and the grey (paddle, stand-in
/// boundary) positions.
type Part = (f64, Vec<[f32; 3]>, Vec<f32>, Vec<[f32; 3]>);

/// Runs `runup render`.
pub fn main(a: RenderArgs) -> Result<()> {
    let views: Vec<View> = a
        .view
        .iter()
        .map(|v| View::parse(&v.replace(':', ",")).map_err(anyhow::Error::msg))
        .collect::<Result<_>>()?;
    let size = a
        .size
        .split_once('x')
        .and_then(|(w, h)| Some((w.parse::<u32>().ok()?, h.parse::<u32>().ok()?)))
        .filter(|&(w, h)| (200..=8000).contains(&w) && (150..=8000).contains(&h))
        .with_context(|| {
            format!(
                "--size {:?}: give WIDTHxHEIGHT in pixels, 200x150 to 8000x8000",
                a.size
            )
        })?;
    if a.at.iter().any(|t| !t.is_finite() || *t < 0.0) {
        bail!("--at: give simulated times ≥ 0 in seconds, comma-separated");
    }
    let parts = runup_writers::run_log_parts(&a.file)?;
    let (mut surface, mut boundary) = (None::<Surface>, None::<PointFrame>);
    let mut best: Vec<Option<PointFrame>> = vec![None; a.at.len()];
    let err = |what: String| ReadError {
        path: a.file.clone(),
        what,
    };
    runup_writers::read_run_log(&parts, |m| {
        match m.topic {
            TOPIC_TERRAIN if surface.is_none() => {
                surface = Some(Surface::from_scene_update(m.data).map_err(err)?)
            }
            TOPIC_BOUNDARY if boundary.is_none() => boundary = Some(m.point_frame().map_err(err)?),
            TOPIC_PARTICLES => {
                let f = m.point_frame().map_err(err)?;
                for (k, t) in a.at.iter().enumerate() {
                    let closer = best[k]
                        .as_ref()
                        .is_none_or(|b| (f.time - t).abs() < (b.time - t).abs());
                    if closer {
                        best[k] = Some(f.clone());
                    }
                }
            }
            _ => {}
        }
        Ok(())
    })?;
    let frames: Vec<PointFrame> = best.into_iter().flatten().collect();
    if frames.is_empty() {
        bail!(
            "{}: the log has no particle frames (run.frame_interval = 0?); nothing to render",
            a.file.display()
        );
    }
    // Without a terrain mesh (a tank), the boundary particles stand in for it, in grey.
    let surface = surface.unwrap_or_default();
    let stand_in: Vec<[f32; 3]> = if surface.indices.is_empty() {
        boundary.map(|b| b.points).unwrap_or_default()
    } else {
        Vec::new()
    };
    // The frames carry the piston too (`kind` 2): it is drawn with the boundary, in grey.
    let split = |f: &PointFrame| -> (Vec<[f32; 3]>, Vec<f32>, Vec<[f32; 3]>) {
        let kind = f.column("kind");
        let speed = f.column("speed");
        let (mut fluid, mut v, mut piston) = (Vec::new(), Vec::new(), Vec::new());
        for (i, p) in f.points.iter().enumerate() {
            if kind.is_some_and(|k| k.get(i) != 0.0) {
                piston.push(*p);
            } else {
                fluid.push(*p);
                v.push(speed.map_or(0.0, |c| c.get(i) as f32));
            }
        }
        (fluid, v, piston)
    };
    // Each frame split once: (time, fluid, speeds, paddle and stand-in boundary).
    let parts: Vec<Part> = frames
        .iter()
        .map(|f| {
            let (fluid, v, mut grey) = split(f);
            grey.extend_from_slice(&stand_in);
            (f.time, fluid, v, grey)
        })
        .collect();
    let speed_max = a.speed_max.unwrap_or_else(|| {
        let mut all: Vec<f32> = parts.iter().flat_map(|p| p.2.iter().copied()).collect();
        all.sort_by(f32::total_cmp);
        all.get(all.len() * 99 / 100)
            .map_or(1.0, |&v| f64::from(v).max(1e-3))
    });
    let dp = spacing(&parts[0].1);
    let out = match &a.out {
        Some(d) => d.clone(),
        None if a.file.is_dir() => a.file.clone(),
        None => a.file.parent().unwrap_or(Path::new(".")).to_path_buf(),
    };
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let mut written = Vec::new();
    for view in &views {
        for (time, fluid, v, grey) in &parts {
            let name = format!("render_{}_{:07.2}s.png", view.name, time);
            let snap = Snapshot {
                surface: &surface,
                points: fluid,
                boundary: grey,
                speed: v,
                spacing: dp,
                speed_max,
                title: format!(
                    "t = {:.1} s · {} view · {} fluid particles",
                    time,
                    view.name,
                    fluid.len()
                ),
            };
            render(&out.join(&name), view, &snap, size)?;
            written.push((name, *time, view.name));
        }
    }
    for (name, t, _) in &written {
        println!("t = {t:.2} s: {}", out.join(name).display());
    }
    add_strip(&out, &written)?;
    Ok(())
}

/// Adds (or replaces) the "Snapshots" section of `out/report.md`, when there is one.
fn add_strip(out: &Path, written: &[(String, f64, &str)]) -> Result<()> {
    let path = out.join("report.md");
    let Ok(text) = std::fs::read_to_string(&path) else {
        return Ok(());
    };
    let head = text
        .split("\n## Snapshots\n")
        .next()
        .unwrap_or(&text)
        .trim_end();
    let mut s = format!("{head}\n\n## Snapshots\n\n");
    for (name, t, view) in written {
        let _ = write!(s, "![t = {t:.1} s, {view}]({name}) ");
    }
    s.push('\n');
    runup_writers::write_atomic(&path, s.as_bytes())?;
    Ok(())
}
