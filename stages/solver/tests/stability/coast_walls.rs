//! Case 10: coast walls a kernel support deep (issue #27). A laboratory-scale coast from a DEM
//! (0.05 m cells, a flat bed then a 1:10 beach along x, 0.15 m wide, 0.18 m of water, dp =
//! 0.02 m): the fluid fills the water beside every wall as it does the interior (no hole), and
//! still water stays inside the walls (no leak).

use crate::helpers;
use runup_dem::Dem;
use runup_solver::Solver;
use runup_state::{Kind, Particles};

/// Fluid spacing, sea level \[m\] and the DEM: 51 × 4 nodes 0.05 m apart, flat (z = 0) to
/// x = 0.5 m, then rising 1:10 (the shoreline at x = 2.3 m, the last node at 2.525 m).
const DP: f64 = 0.02;
const SEA: f64 = 0.18;

fn bed(x: f64) -> f64 {
    ((x - 0.5) / 10.0).max(0.0)
}

/// The lab coast as a scene (defaults, walls 0.2 m above the water), with `extra` TOML.
fn scene(extra: &str) -> (runup_scene::Prepared, tempfile::TempDir) {
    let dem = Dem::from_fn(51, 4, 0.05, |x, _| bed(x));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("lab_coast.asc");
    let mut f = std::fs::File::create(&path).unwrap();
    runup_dem::write_esri_ascii(&dem, &mut f).unwrap();
    let text = format!(
        "[run]\nend_time = 1.0\n[dem]\npath = \"{}\"\ncrs = \"projected\"\n[particles]\n\
         setup = \"coast\"\nfluid_spacing = {DP}\nsea_level = {SEA}\n{extra}\n\
         [particles.walls]\nheight = 0.2\n",
        path.display()
    );
    (crate::common::scene(&text), dir)
}

/// Fluid particles in each lattice column (x fastest) of the `nx` × `ny` columns dp wide from
/// the DEM's corner (0.025, 0.025).
fn columns(p: &Particles, nx: usize, ny: usize) -> Vec<usize> {
    let mut n = vec![0; nx * ny];
    for i in helpers::fluid(p) {
        let q = p.pos[i];
        let (a, b) = ((q.x - 0.025) / DP, (q.y - 0.025) / DP);
        n[b.floor() as usize * nx + a.floor() as usize] += 1;
    }
    n
}

/// Generation: the column next to each wet wall holds as much fluid as the interior columns of
/// its x (the south and north walls) or as the next column in (the west wall, on the flat bed):
/// exact equality, every column of the 125 × 7 lattice. Before (walls one layer on the DEM's edge
/// nodes), the lattice line beside each wall was empty: the wall stood dp/2 from it, inside
/// r0 = 0.75 dp. No warning. The fluid: 3,763 particles, 0.811 of the wet volume / dp³ (the
/// bottom layer over the flat bed lies within r0 of the bed, as on every coast, and the beach's
/// toe holds less). The walls: ceil(2h/bs) = 4 layers (2h = 0.052 m, bs = 0.01538 m), each
/// column from a support below the bed up to 0.38 m: 31,732 particles (measured; the seabed has
/// 5,412; one layer on the edge nodes from the bed up made 6,495). With r0 = 1.2 dp (above the
/// clearance (dp + bs)/2 = 0.885 dp) the line beside the walls empties again and `check` warns
/// of a hole at the west and south walls (the lattice's 7 columns end 0.01 m short of the north
/// edge, so the north wall stands 1.4 dp from them: no hole there).
#[test]
fn coast_walls_leave_no_hole_beside_them() {
    let (p, _dir) = scene("");
    let g = &p.generated;
    assert!(p.warnings.is_empty(), "{:?}", p.warnings);
    let (nx, ny) = (125, 7);
    let n = columns(&g.particles, nx, ny);
    for i in 0..nx {
        for j in [0, ny - 1] {
            assert_eq!(
                n[j * nx + i],
                n[3 * nx + i],
                "column ({i}, {j}) against (i, 3)"
            );
        }
    }
    for j in 0..ny {
        assert_eq!(n[j * nx], n[j * nx + 1], "column (0, {j}) against (1, {j})");
        assert_eq!(
            n[j * nx],
            8,
            "column (0, {j}): 9 layers less the one at the bed"
        );
    }
    let fluid = g.particles.count(Kind::Fluid);
    // The wet volume (0.15 m × ∫(SEA − bed)⁺ dx over [0.025, 2.525]) in dp³: the bottom layer
    // over the flat bed lies within r0 of the bed and stays empty (docs/accuracy.md: Real coasts).
    let wet = 0.15 * (SEA * 0.475 + 0.5 * SEA * 1.8) / DP.powi(3);
    println!(
        "lab coast: {fluid} fluid ({:.3} of the wet volume / dp³ = {wet:.0}), parts {:?}",
        fluid as f64 / wet,
        g.report.parts
    );
    assert_eq!(fluid, 3_763, "fluid particles");
    let walls = g.report.parts.iter().find(|(k, _)| k == "walls").unwrap().1;
    assert_eq!(walls, 31_732, "wall particles");
    // Four layers beyond the west edge, each down below the bed by about a support.
    let bs = g.boundary_spacing;
    let support = 2.0 * p.derived.h;
    assert_eq!((support / bs).ceil(), 4.0);
    let q = &g.particles;
    for l in 0..4 {
        let x = 0.025 - (l as f64 + 0.5) * bs;
        let col: Vec<f64> = (0..q.len())
            .filter(|&k| q.kind[k] == Kind::Boundary && (q.pos[k].x - x).abs() < 1e-9)
            .map(|k| q.pos[k].z)
            .collect();
        let low = col.iter().copied().fold(f64::INFINITY, f64::min);
        let high = col.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        assert!(
            low < -support + 1.5 * bs && high > SEA + 0.2 - bs,
            "layer {l}: {low}..{high}"
        );
    }
    // An r0 above the clearance: the hole comes back and `check` says so.
    let (p, _dir) = scene(&format!("repulsion_radius = {}", 1.2 * DP));
    let holes: Vec<&String> = p.warnings.iter().filter(|w| w.contains("a hole")).collect();
    assert_eq!(holes.len(), 2, "{:?}", p.warnings);
    assert!(holes[0].contains("west") && holes[1].contains("south"));
    assert!(holes
        .iter()
        .all(|w| w.contains("particles.repulsion_radius")));
}

/// Still water on the lab coast with the defaults, 2,000 steps (0.82 s). Particle-loss budget:
/// none. No fluid particle reaches the walls' first layer, bs/2 beyond the DEM's extent (with
/// the default extrapolated walls, which have no repulsion, 2 particles went beyond the extent
/// itself; with the paper's walls none), or goes below the bed by dp/4 (0 measured, at every
/// step); nothing non-finite. KE ≤ 1e-2 M g H (measured 6.1e-3; the paper's walls 9.3e-4) and
/// the fastest particle < 30% of sqrt(gH) (measured 20.8%; the paper's walls 7.5%): a coast's
/// water is not at rest on its lattice as a tank's is (bs = 10/13 dp, so the seabed's lattice
/// does not continue the fluid's, and the empty bottom layer lets the water settle by up to a
/// spacing), about 300× the 3D tank on a slope (lab.rs): a bound that catches a blow-up or a
/// leak, not a measure of rest. Before (one layer on the edge nodes) the default r0 left the
/// line beside the walls empty, and with r0 < dp/2 the fluid leaked through the walls (issue
/// #27: 28% lost). 70 s in --release on 2 shared cores.
#[test]
fn still_water_on_a_lab_coast_stays_inside_its_walls() {
    let (p, _dir) = scene("");
    let half = 0.5 * p.generated.boundary_spacing;
    let mut s = Solver::new(&p.scene.solver, p.generated);
    let q = s.particles();
    let mass: f64 = helpers::fluid(q).iter().map(|&i| q.mass[i]).sum();
    let n0 = helpers::fluid(q).len();
    let (mut ke, mut outside, mut below) = (0.0f64, 0usize, 0usize);
    let t0 = std::time::Instant::now();
    for _ in 0..2000 {
        s.step(f64::INFINITY);
        let q = s.particles();
        ke = ke.max(helpers::mechanical(q, 9.81).0);
        let (o, _) = helpers::outside(
            q,
            [Some(0.025 - half), Some(0.025 - half), None],
            [None, Some(0.175 + half), None],
        );
        outside = outside.max(o);
        below = below.max(
            helpers::fluid(q)
                .into_iter()
                .filter(|&i| q.pos[i].z < bed(q.pos[i].x) - 0.25 * DP)
                .count(),
        );
    }
    let q = s.particles();
    assert!(!helpers::any_nan(q), "a non-finite value");
    let ke = ke / (mass * 9.81 * SEA);
    let speed = helpers::max_speed(q) / (9.81 * SEA).sqrt();
    println!(
        "still lab coast: {n0} fluid, t = {:.3} s, max KE/(MgH) = {ke:.2e}, fastest {speed:.2e} \
         sqrt(gH), outside the walls {outside}, below the bed {below}, lost {} ({:.1} s)",
        s.state().time,
        s.losses().total(),
        t0.elapsed().as_secs_f64()
    );
    crate::common::assert_losses(&s, 0, "still lab coast"); // measured: 0
    assert_eq!(outside, 0, "fluid at the walls' first layer");
    assert_eq!(below, 0, "fluid below the bed");
    assert!(ke < 1e-2, "KE {ke:.3e} of MgH");
    assert!(speed < 0.3, "fastest {speed:.3e} sqrt(gH)");
}

/// The lab coast's profile as a 2D flume (`particles.dimensions = 2`, `[particles.transect]`
/// along its middle, x from 0.025 to 2.525 m): 620 fluid particles and 0.18 m of water over
/// the DEM's bed, still for 5,000 steps (2.1 s) with the defaults. Particle-loss budget: none.
/// No particle below the bed or beyond the flume's walls (0 measured), nothing non-finite.
/// The flume's bed is fitted to the profile (the default), so the lattice water settles onto
/// it at the start: max KE ≤ 7e-3 M g H (measured 2026-12-24: 3.4e-3; 1.2e-6 on the lattice
/// staircase) and the fastest particle at the end under 6% of sqrt(gH) (measured 3.1%; 0.6%).
/// 10 s in --release on 2 shared cores.
#[test]
fn still_water_on_a_coast_transect_2d() {
    let (p, _dir) =
        scene("dimensions = 2\n[particles.transect]\nstart = [0.025, 0.1]\nend = [2.525, 0.1]\n");
    assert!(p.warnings.is_empty(), "{:?}", p.warnings);
    assert!(p.dem.is_none(), "a 2D coast runs as its flume");
    let g = &p.generated;
    assert_eq!(g.dimensions, 2);
    let n0 = g.particles.count(Kind::Fluid);
    let mut s = Solver::new(&p.scene.solver, p.generated);
    let q = s.particles();
    let mass: f64 = helpers::fluid(q).iter().map(|&i| q.mass[i]).sum();
    let (mut ke, mut outside, mut below) = (0.0f64, 0usize, 0usize);
    // The flume's bed: the DEM's shifted by its lowest (0 here) and x from the transect's start.
    let flume_bed = |x: f64| bed(x + 0.025);
    let t0 = std::time::Instant::now();
    for _ in 0..5000 {
        s.step(f64::INFINITY);
        let q = s.particles();
        ke = ke.max(helpers::mechanical(q, 9.81).0);
        outside =
            outside.max(helpers::outside(q, [Some(0.0), None, None], [Some(2.5), None, None]).0);
        below = below.max(
            helpers::fluid(q)
                .into_iter()
                .filter(|&i| q.pos[i].z < flume_bed(q.pos[i].x) - 0.25 * DP)
                .count(),
        );
    }
    let q = s.particles();
    assert!(!helpers::any_nan(q), "a non-finite value");
    let ke = ke / (mass * 9.81 * SEA);
    let speed = helpers::max_speed(q) / (9.81 * SEA).sqrt();
    println!(
        "still coast transect 2D: {n0} fluid, t = {:.3} s, max KE/(MgH) = {ke:.2e}, fastest \
         {speed:.2e} sqrt(gH), outside {outside}, below the bed {below}, lost {} ({:.1} s)",
        s.state().time,
        s.losses().total(),
        t0.elapsed().as_secs_f64()
    );
    crate::common::assert_losses(&s, 0, "still coast transect 2D"); // measured: 0
    assert_eq!(outside, 0, "fluid beyond the flume's walls");
    assert_eq!(below, 0, "fluid below the bed");
    assert!(ke < 7e-3, "KE {ke:.3e} of MgH");
    assert!(speed < 0.06, "fastest {speed:.3e} sqrt(gH)");
}
