//! The scenes on real coasts (`configs/okushiri_monai.toml`, `configs/kahului.toml`) load, and
//! the Okushiri scene runs a few simulated seconds at its coarse spacing without losing fluid
//! through the terrain. Needs the reference data: ignored unless `RUNUP_REFERENCE_DATA` was set at build time.

use std::path::{Path, PathBuf};

use runup_scene::{prepare, Prepared, Source};
use runup_solver::Solver;
use runup_state::Kind;
use runup_testkit as common;

fn reference() -> Option<PathBuf> {
    let dir = std::env::var_os("RUNUP_REFERENCE_DATA");
    if dir.is_none() {
        panic!("RUNUP_REFERENCE_DATA not set: this test reads ../shared/data");
    }
    dir.map(PathBuf::from)
}

/// The scene file, with its DEM taken from the reference data folder (wherever the checkout
/// is) and `sets` applied.
fn scene(file: &str, dem: &Path, sets: &[&str]) -> Prepared {
    let mut all = vec![format!("dem.path={:?}", dem.display().to_string())];
    all.extend(sets.iter().map(|s| s.to_string()));
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../configs")
        .join(file);
    prepare(&Source::File(path), &all).unwrap_or_else(|e| panic!("{file}: {e:#}"))
}

/// Fluid particles below the terrain surface (by more than `tol`), and the count in all.
fn below_terrain(p: &Prepared, solver: &Solver, tol: f64) -> (usize, usize) {
    let dem = p.dem.as_ref().expect("a coast scene has a DEM");
    let st = solver.particles();
    let fluid: Vec<usize> = (0..st.len())
        .filter(|&i| st.kind[i] == Kind::Fluid)
        .collect();
    let below = fluid
        .iter()
        .filter(|&&i| {
            let q = st.pos[i];
            dem.height_at(q.x, q.y).is_some_and(|t| q.z < t - tol)
        })
        .count();
    (below, fluid.len())
}

#[test]
#[cfg_attr(
    not(runup_reference_data),
    ignore = "reads ../shared/data: build and run with RUNUP_REFERENCE_DATA set"
)]
fn okushiri_monai_runs_without_losing_fluid_through_the_terrain() {
    let Some(root) = reference() else {
        return;
    };
    let dem = root.join("dem/okushiri/monai_coast_MO01.xyz");
    let p = scene("okushiri_monai.toml", &dem, &[]);
    let solver = Solver::new(&p.scene.solver, p.generated.clone());
    let (below0, n0) = below_terrain(&p, &solver, 0.0);
    assert_eq!(below0, 0, "fluid placed below the terrain");
    assert!(n0 > 10_000, "{n0} fluid particles");
    let mut solver = solver;
    let end = 2.0;
    while solver.state().time < end {
        solver.step(end);
    }
    let (below, n) = below_terrain(&p, &solver, 0.0);
    println!(
        "t = {:.2} s: {n} of {n0} fluid particles, {below} below the terrain, {} lost",
        solver.state().time,
        solver.losses().total()
    );
    common::assert_losses(&solver, 0, "okushiri coast, 2 s"); // measured: 0
    assert_eq!(n, n0);
    assert_eq!(below, 0, "fluid went through the terrain");
}

#[test]
#[cfg_attr(
    not(runup_reference_data),
    ignore = "reads ../shared/data: build and run with RUNUP_REFERENCE_DATA set"
)]
fn kahului_scene_generates_an_ocean_and_runs_coarse() {
    let Some(root) = reference() else {
        return;
    };
    let dem = root.join("dem/kahului/kahului_1arcsec.tt2");
    let p = scene("kahului.toml", &dem, &[]);
    let (below, n) = below_terrain(&p, &Solver::new(&p.scene.solver, p.generated.clone()), 0.0);
    assert_eq!(below, 0);
    assert!(n > 10_000, "{n} fluid particles");
    // The piston pushes south, into the harbour.
    let w = p.generated.wavemaker.as_ref().expect("a wave-maker");
    assert!((w.normal.y + 1.0).abs() < 1e-12, "{:?}", w.normal);

    // Coarse (8 m) for 1 s of simulated time: nothing lost, nothing through the terrain.
    let p = scene("kahului.toml", &dem, &["particles.fluid_spacing=8"]);
    let mut solver = Solver::new(&p.scene.solver, p.generated.clone());
    let (_, n0) = below_terrain(&p, &solver, 0.0);
    while solver.state().time < 1.0 {
        solver.step(1.0);
    }
    let (below, n) = below_terrain(&p, &solver, 0.0);
    println!("kahului 8 m, t = 1 s: {n} of {n0} fluid, {below} below the terrain");
    common::assert_losses(&solver, 0, "kahului 8 m, 1 s"); // measured: 0
    assert_eq!((n, below), (n0, 0));
}

#[test]
#[cfg_attr(
    not(runup_reference_data),
    ignore = "reads ../shared/data: build and run with RUNUP_REFERENCE_DATA set"
)]
fn okushiri_shoreline_faces_west_and_an_aimed_piston_pushes_onshore() {
    let Some(root) = reference() else {
        return;
    };
    let dem = root.join("dem/okushiri/monai_coast_MO01.xyz");
    let p = scene("okushiri_monai.toml", &dem, &[]);
    let d = p.dem.as_ref().unwrap();
    // The Monai coast runs roughly north-south with the sea to the west (see the DEM: land in
    // the east columns, sea in the west): the mean seaward normal points west.
    let (_, n) = runup_particles::mean_shoreline(d, 0.0).unwrap();
    assert!(n[0] < -0.8, "{n:?}");
    // A scene aimed 20° off onshore: the piston's stroke is the onshore direction turned 20°.
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/okushiri_monai.toml"),
    )
    .unwrap();
    let text = text
        .replace("start = [100.0, 3700.0]", "")
        .replace("end = [100.0, 150.0]", "")
        .replace(
            "[solver]\n",
            "[wavemaker.aim]\nangle = 20.0\ndistance = 700.0\nlength = 2000.0\n\n[solver]\n",
        );
    let aimed = prepare(
        &Source::Text {
            text,
            name: "aimed".into(),
        },
        &[format!("dem.path={:?}", dem.display().to_string())],
    )
    .unwrap_or_else(|e| panic!("{e:#}"));
    let w = aimed.generated.wavemaker.as_ref().unwrap();
    let (s, c) = 20f64.to_radians().sin_cos();
    let want = [-(c * n[0] - s * n[1]), -(s * n[0] + c * n[1])];
    assert!((w.normal.x - want[0]).abs() < 1e-9 && (w.normal.y - want[1]).abs() < 1e-9);
    assert!(aimed.generated.particles.count(Kind::Fluid) > 5_000);
}
