//! `runup render`: snapshots from a run's log have water where the log's particles are and
//! terrain where there is none, and a strip of them lands in the run's report.md.

use runup_writers::render::{Projector, Surface, View};
use runup_writers::{PointFrame, TOPIC_PARTICLES, TOPIC_TERRAIN};
use std::path::Path;
use std::process::Command;

fn runup(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_runup"))
        .args(args)
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "runup {args:?} failed:\n{text}");
    text
}

/// The terrain and the last particle frame of the log in `dir`.
fn log_contents(dir: &Path) -> (Surface, PointFrame) {
    let parts = runup_writers::run_log_parts(dir).unwrap();
    let (mut surface, mut frame) = (None, None);
    runup_writers::read_run_log(&parts, |m| {
        if m.topic == TOPIC_TERRAIN {
            surface = Some(Surface::from_scene_update(m.data).unwrap());
        }
        if m.topic == TOPIC_PARTICLES {
            frame = Some(m.point_frame().unwrap());
        }
        Ok(())
    })
    .unwrap();
    (surface.unwrap(), frame.unwrap())
}

fn is_water(p: &image::Rgb<u8>) -> bool {
    let [r, g, b] = p.0;
    b >= 120 && b >= g && b - r >= 60
}

/// The built-in scene for 1 s, seen from above: at 300 fluid particles' pixels the picture is
/// water-coloured (all of them: from above the ocean's top layer covers its lower ones), at
/// 300 land nodes more than 40 m above the sea it is not (none of them); the front view has
/// both water and terrain; report.md gains the strip. Loss budget: not a solver test (the
/// scene's own first second; its losses are bounded in tests/paper_run.rs).
#[test]
fn a_rendered_frame_has_water_where_the_particles_are() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    runup(&[
        "run",
        "--set",
        "run.end_time=1",
        "--set",
        "run.frame_interval=0.5",
        "--set",
        "run.diagnostics_interval=0.5",
        "--threads",
        "2",
        "--out",
        out,
    ]);
    let text = runup(&[
        "render",
        out,
        "--at",
        "1",
        "--view",
        "top,front",
        "--size",
        "900x700",
    ]);
    assert!(text.contains("render_top_0001.00s.png"), "{text}");
    let (surface, frame) = log_contents(dir.path());
    let top = image::open(dir.path().join("render_top_0001.00s.png"))
        .unwrap()
        .to_rgb8();
    assert_eq!(top.dimensions(), (900, 700));
    let proj = Projector::fit(
        &View::parse("top").unwrap(),
        &surface,
        &frame.points,
        (900, 700),
    );
    let pixel = |p: [f64; 3]| {
        let (x, y, _) = proj.project(p);
        top.get_pixel(x as u32, y as u32)
    };
    let kind = frame.column("kind").unwrap();
    let fluid: Vec<[f32; 3]> = (0..frame.len())
        .filter(|&i| kind.get(i) == 0.0)
        .map(|i| frame.points[i])
        .collect();
    let step = (fluid.len() / 300).max(1);
    let fluid: Vec<bool> = fluid
        .iter()
        .step_by(step)
        .map(|p| is_water(pixel(p.map(f64::from))))
        .collect();
    let wet = fluid.iter().filter(|&&w| w).count();
    assert_eq!(
        wet,
        fluid.len(),
        "{wet} of {} particles' pixels are water",
        fluid.len()
    );
    let land: Vec<&[f64; 3]> = surface.points.iter().filter(|p| p[2] > 40.0).collect();
    assert!(land.len() > 300);
    let dry = land
        .iter()
        .step_by(land.len() / 300)
        .filter(|p| !is_water(pixel(***p)))
        .count();
    assert_eq!(
        dry,
        land.len().div_ceil(land.len() / 300),
        "land pixels drawn as water"
    );
    let front = image::open(dir.path().join("render_front_0001.00s.png"))
        .unwrap()
        .to_rgb8();
    let water = front.pixels().filter(|p| is_water(p)).count();
    let total = front.pixels().count();
    assert!(
        water > total / 50 && water < total / 2,
        "front view: {water} water pixels of {total}"
    );
    let report = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    assert!(
        report.contains("## Snapshots") && report.contains("(render_front_0001.00s.png)"),
        "{report}"
    );
    // Rendering again replaces the strip instead of adding a second one.
    runup(&["render", out, "--at", "1", "--view", "top"]);
    let report = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    assert_eq!(report.matches("## Snapshots").count(), 1);
    assert!(!report.contains("render_front"));
}

/// A tank has no terrain mesh: its boundary particles stand in, drawn under the fluid, so
/// the water shows through the walls from any side (before, the walls hid it all).
#[test]
fn a_tanks_water_shows_through_its_walls() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("tank.toml");
    std::fs::write(
        &scene,
        "[run]\nend_time = 0.1\ndiagnostics_interval = 0.05\nframe_interval = 0.05\n\
         [particles]\nsetup = \"tank\"\nfluid_spacing = 0.025\n\
         [particles.tank]\nsize = [1.0, 0.2, 0.4]\n\
         fluid = [ { min = [0.0, 0.0, 0.0], max = [0.4, 0.2, 0.3] } ]\n",
    )
    .unwrap();
    let out = dir.path().join("out");
    let out = out.to_str().unwrap();
    runup(&[
        "run",
        scene.to_str().unwrap(),
        "--out",
        out,
        "--threads",
        "1",
    ]);
    runup(&[
        "render", out, "--at", "0.1", "--view", "30:20", "--size", "600x400",
    ]);
    let png = std::path::Path::new(out).join("render_camera_0000.10s.png");
    let img = image::open(png).unwrap().to_rgb8();
    let water = img.pixels().filter(|p| is_water(p)).count();
    let total = img.pixels().count();
    assert!(water > total / 20, "{water} water pixels of {total}");
}

/// Refusals name the option and the fix.
#[test]
fn render_refuses_bad_views_and_sizes() {
    let bad = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_runup"))
            .args(args)
            .output()
            .unwrap();
        assert!(!out.status.success());
        String::from_utf8_lossy(&out.stderr).to_string()
    };
    let e = bad(&["render", "nowhere.mcap", "--at", "1", "--view", "side"]);
    assert!(
        e.contains("--view \"side\"") && e.contains("front, back, top"),
        "{e}"
    );
    let e = bad(&["render", "nowhere.mcap", "--at", "1", "--size", "big"]);
    assert!(e.contains("--size \"big\""), "{e}");
    let e = bad(&["render", "nowhere.mcap", "--at", "1"]);
    assert!(e.contains("nowhere.mcap"), "{e}");
}
