//! Laboratory geometry: floor profiles, solids and their checks (issue #27), and the DEM edge
//! that rounding used to drop.

use runup_particles::{generate, ParticlesConfig};
use runup_state::{Generated, Kind, Particles, Vec3};

/// Generates `[particles]` TOML `text` with a support of 2.6 dp, density ρ0 everywhere.
fn gen(text: &str) -> Result<Generated, String> {
    let cfg: ParticlesConfig = toml::from_str(text).map_err(|e| e.to_string())?;
    cfg.validate()?;
    let support = 2.6 * cfg.fluid_spacing;
    generate(&cfg, None, None, &|_| 1000.0, support).map_err(|e| e.to_string())
}

/// The error of a scene that must be refused (without printing the particles if it is not).
fn refused(r: Result<Generated, String>) -> String {
    match r {
        Ok(_) => panic!("the scene was accepted"),
        Err(e) => e,
    }
}

fn of(p: &Particles, kind: Kind) -> Vec<Vec3> {
    (0..p.len())
        .filter(|&i| p.kind[i] == kind)
        .map(|i| p.pos[i])
        .collect()
}

/// The nearest distance from each of `a` to any of `b` (brute force).
fn nearest(a: &[Vec3], b: &[Vec3]) -> Vec<f64> {
    a.iter()
        .map(|q| {
            b.iter()
                .map(|o| (o - q).norm())
                .fold(f64::INFINITY, f64::min)
        })
        .collect()
}

/// Distance from `(x, z)` to the bed of `floor` between x = 0 and `lx` (sampled finely).
fn bed_distance(floor: &runup_particles::Floor, lx: f64, x: f64, z: f64) -> f64 {
    (0..=20_000)
        .map(|i| {
            let u = lx * i as f64 / 20_000.0;
            (u - x).hypot(floor.at(u) - z)
        })
        .fold(f64::INFINITY, f64::min)
}

/// A 2D flume with a 1:4 beach, its bed fitted (the default): no fluid under the bed or
/// nearer it than 0.4 spacings, every lattice node farther than that filled (no hole), the
/// closest fluid–bed pair at least 0.9 spacings apart, and under every fluid particle beside
/// the bed boundary particles at depths ½, 1½ and 2½ spacings along the bed's normal (a full
/// support deep, no staircase).
#[test]
fn a_sloping_floor_is_fitted_watertight_and_hole_free_in_2d() {
    let dp = 0.02;
    let g = gen(&format!(
        "setup = \"tank\"\nfluid_spacing = {dp}\ndimensions = 2\n[tank]\nsize = [2.0, 0.1, \
         0.6]\nfloor = [[0.8, 0.0], [2.0, 0.3]]\nfluid = [{{ min = [0, 0, 0], max = [2.0, 0.1, \
         0.2] }}]"
    ))
    .unwrap();
    let p = &g.particles;
    let (fluid, solid) = (of(p, Kind::Fluid), of(p, Kind::Boundary));
    let floor = runup_particles::Floor::new(&[[0.8, 0.0], [2.0, 0.3]]);
    let clear = |x: f64, z: f64| z >= floor.at(x) && bed_distance(&floor, 2.0, x, z) >= 0.4 * dp;
    let mut open = 0;
    for i in 0..100 {
        for k in 0..10 {
            let (x, z) = ((i as f64 + 0.5) * dp, (k as f64 + 0.5) * dp);
            open += usize::from(clear(x, z));
        }
    }
    assert_eq!(fluid.len(), open, "every clear node holds fluid");
    assert!(fluid.iter().all(|q| clear(q.x, q.z) && q.y == 0.0));
    let least = nearest(&fluid, &solid)
        .into_iter()
        .fold(f64::INFINITY, f64::min);
    assert!(
        least >= 0.9 * dp - 1e-12,
        "closest fluid-boundary pair {least}"
    );
    // The slope's inward normal (1:4 rising in x).
    let n = Vec3::new(0.25, 0.0, -1.0).normalize();
    for q in fluid
        .iter()
        .filter(|q| q.x > 0.9 && q.x < 1.9 && q.z < floor.at(q.x) + dp)
    {
        let above = bed_distance(&floor, 2.0, q.x, q.z);
        for k in 0..3 {
            let under = q + n * (above + (k as f64 + 0.5) * dp);
            let gap = solid
                .iter()
                .map(|s| (s - under).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(gap < 0.75 * dp, "no bed {k}½ spacings under {q:?} ({gap})");
        }
    }
    let parts = &g.report.parts;
    assert_eq!(parts[1].0, "floor");
    assert!(parts[1].1 > 100, "{parts:?}");
    assert!(g.report.warnings.is_empty(), "{:?}", g.report.warnings);
}

/// `floor_sampling = "lattice"` keeps the staircase: the bed is the lattice's nodes under the
/// profile, every open node filled, and the fluid one spacing from it (the lattices continue
/// each other), the column under each fluid particle boundary down to 2 spacings.
#[test]
fn a_lattice_floor_is_a_watertight_staircase() {
    let dp = 0.02;
    let g = gen(&format!(
        "setup = \"tank\"\nfluid_spacing = {dp}\ndimensions = 2\n[tank]\nsize = [2.0, 0.1, \
         0.6]\nfloor = [[0.8, 0.0], [2.0, 0.3]]\nfloor_sampling = \"lattice\"\nfluid = [{{ min \
         = [0, 0, 0], max = [2.0, 0.1, 0.2] }}]"
    ))
    .unwrap();
    let p = &g.particles;
    let (fluid, solid) = (of(p, Kind::Fluid), of(p, Kind::Boundary));
    let floor = runup_particles::Floor::new(&[[0.8, 0.0], [2.0, 0.3]]);
    let bed = |x: f64| floor.at(x);
    let mut open = 0;
    for i in 0..100 {
        for k in 0..10 {
            let (x, z) = ((i as f64 + 0.5) * dp, (k as f64 + 0.5) * dp);
            open += usize::from(z >= bed(x));
        }
    }
    assert_eq!(fluid.len(), open, "every open node holds fluid");
    let least = nearest(&fluid, &solid)
        .into_iter()
        .fold(f64::INFINITY, f64::min);
    assert!(
        (least - dp).abs() < 1e-12,
        "closest fluid-boundary pair {least}"
    );
    for q in fluid.iter().filter(|q| q.z < bed(q.x) + dp) {
        for k in 1..=2 {
            let below = q - Vec3::new(0.0, 0.0, k as f64 * dp);
            assert!(
                solid.iter().any(|s| (s - below).norm() < 1e-9),
                "no bed {k} spacings under {q:?}"
            );
        }
    }
    assert!(g.report.warnings.is_empty(), "{:?}", g.report.warnings);
}

/// The same beach in 3D, fitted: no fluid under the bed or within 0.4 spacings of it, none
/// nearer a boundary particle than 0.9 spacings, and no hole.
#[test]
fn a_sloping_floor_is_watertight_and_hole_free_in_3d() {
    let dp = 0.05;
    let g = gen(&format!(
        "setup = \"tank\"\nfluid_spacing = {dp}\n[tank]\nsize = [2.0, 0.3, 0.6]\nfloor = \
         [[0.5, 0.0], [2.0, 0.5]]\nfluid = [{{ min = [0, 0, 0], max = [2.0, 0.3, 0.3] }}]"
    ))
    .unwrap();
    let p = &g.particles;
    let (fluid, solid) = (of(p, Kind::Fluid), of(p, Kind::Boundary));
    let floor = runup_particles::Floor::new(&[[0.5, 0.0], [2.0, 0.5]]);
    let clear = |x: f64, z: f64| z >= floor.at(x) && bed_distance(&floor, 2.0, x, z) >= 0.4 * dp;
    let open = (0..40)
        .flat_map(|i| (0..6).map(move |k| ((i as f64 + 0.5) * dp, (k as f64 + 0.5) * dp)))
        .filter(|&(x, z)| clear(x, z))
        .count()
        * 6;
    assert_eq!(fluid.len(), open);
    let least = nearest(&fluid, &solid)
        .into_iter()
        .fold(f64::INFINITY, f64::min);
    assert!(least >= 0.9 * dp - 1e-12, "{least}");
}

/// A box standing in the water: no fluid inside or within r0, its particles one support deep,
/// and its faces a closed surface: Σ n A = 0 and Σ z n_z A = its volume (the voxels are the
/// box exactly when its corners lie on the lattice's cell faces).
#[test]
fn a_box_solid_is_filled_and_its_faces_close() {
    let dp = 0.02;
    let g = gen(&format!(
        "setup = \"tank\"\nfluid_spacing = {dp}\n[tank]\nsize = [1.0, 0.4, 0.5]\nfluid = \
         [{{ min = [0, 0, 0], max = [1.0, 0.4, 0.3] }}]\n[[solids]]\nname = \"block\"\nshape \
         = \"box\"\nmin = [0.4, 0.1, 0.1]\nmax = [0.6, 0.3, 0.2]"
    ))
    .unwrap();
    let s = &g.report.solids[0];
    assert_eq!(s.name, "block");
    let (mut sum, mut vol) = (Vec3::zeros(), 0.0);
    for f in &s.faces {
        sum += f.normal * f.area;
        vol += f.pos.z * f.normal.z * f.area;
    }
    assert!(sum.norm() < 1e-12, "{sum:?}");
    assert!((vol - 0.2 * 0.2 * 0.1).abs() < 1e-12, "{vol}");
    // 10 × 10 × 5 cells; a support of 2.6 dp leaves out the 6 × 6 nodes in the middle layer,
    // 3 dp from open space.
    assert_eq!(s.particles, 500 - 36);
    let fluid = of(&g.particles, Kind::Fluid);
    let inside =
        |q: &Vec3| q.x > 0.4 && q.x < 0.6 && q.y > 0.1 && q.y < 0.3 && q.z > 0.1 && q.z < 0.2;
    assert!(!fluid.iter().any(inside));
    // The water is the box of water less the solid, to the particle.
    assert_eq!(fluid.len(), 50 * 20 * 15 - 500);
}

/// A cylinder and a truncated cone: fluid stays out of them, their particles lie inside, and
/// counts are reported for each.
#[test]
fn cylinders_and_cones_are_solid() {
    let dp = 0.025;
    let g = gen(&format!(
        "setup = \"tank\"\nfluid_spacing = {dp}\n[tank]\nsize = [2.0, 1.0, 0.4]\nfluid = \
         [{{ min = [0, 0, 0], max = [2.0, 1.0, 0.2] }}]\n[[solids]]\nshape = \"cylinder\"\n\
         centre = [0.5, 0.5, 0.0]\nradius = 0.1\nlength = 0.4\n[[solids]]\nname = \"island\"\n\
         shape = \"cone\"\ncentre = [1.4, 0.5, 0.0]\nradius = 0.4\ntop_radius = 0.1\nheight = \
         0.3"
    ))
    .unwrap();
    let r = &g.report.solids;
    assert_eq!(
        (r[0].name.as_str(), r[1].name.as_str()),
        ("solid0", "island")
    );
    assert!(r[0].particles > 100 && r[1].particles > 1000, "{r:?}");
    let fluid = of(&g.particles, Kind::Fluid);
    for q in &fluid {
        let d0 = ((q.x - 0.5).powi(2) + (q.y - 0.5).powi(2)).sqrt();
        let d1 = ((q.x - 1.4).powi(2) + (q.y - 0.5).powi(2)).sqrt();
        assert!(d0 > 0.1, "{q:?} in the cylinder");
        assert!(d1 > 0.4 - q.z, "{q:?} in the cone");
    }
}

/// A mesh solid (a box written as binary STL) makes the same particles as the box shape.
#[test]
fn an_stl_box_is_the_box() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("block.stl");
    let (lo, hi) = ([0.4f32, 0.1, 0.1], [0.6f32, 0.3, 0.2]);
    let c = |i: usize| {
        stl_io::Vector::new([
            if i & 1 == 0 { lo[0] } else { hi[0] },
            if i & 2 == 0 { lo[1] } else { hi[1] },
            if i & 4 == 0 { lo[2] } else { hi[2] },
        ])
    };
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let tris: Vec<stl_io::Triangle> = quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .map(|t| stl_io::Triangle {
            normal: stl_io::Vector::new([0.0, 0.0, 0.0]),
            vertices: t.map(c),
        })
        .collect();
    let mut f = std::fs::File::create(&path).unwrap();
    stl_io::write_stl(&mut f, tris.iter()).unwrap();
    drop(f);
    let tank = "setup = \"tank\"\nfluid_spacing = 0.02\n[tank]\nsize = [1.0, 0.4, 0.5]\nfluid \
                = [{ min = [0, 0, 0], max = [1.0, 0.4, 0.3] }]\n[[solids]]\n";
    let mesh = gen(&format!(
        "{tank}shape = \"mesh\"\nfile = \"{}\"",
        path.display()
    ))
    .unwrap();
    let boxed = gen(&format!(
        "{tank}shape = \"box\"\nmin = [0.4, 0.1, 0.1]\nmax = [0.6, 0.3, 0.2]"
    ))
    .unwrap();
    // f32 corners (0.1f32 ≠ 0.1) move no lattice node across a face: the same particles.
    assert_eq!(
        mesh.report.solids[0].particles,
        boxed.report.solids[0].particles
    );
    assert_eq!(
        of(&mesh.particles, Kind::Fluid).len(),
        of(&boxed.particles, Kind::Fluid).len()
    );
    let missing = refused(gen(&format!(
        "{tank}shape = \"mesh\"\nfile = \"/nonexistent/x.stl\""
    )));
    assert!(
        missing.contains("particles.solids[0].file") && missing.contains("cannot open"),
        "{missing}"
    );
}

/// A 0.55 m column at dp = 0.03 m holds 18 layers (0.54 m): the scene is told, with the sizes
/// that fit; a solid smaller than the spacing is refused; one reaching out of the tank is
/// reported cut.
#[test]
fn silent_geometry_changes_are_reported() {
    let g = gen(
        "setup = \"tank\"\nfluid_spacing = 0.03\n[tank]\nsize = [1.2, 0.3, 0.9]\nfluid = \
         [{ min = [0, 0, 0], max = [0.3, 0.3, 0.55] }]",
    )
    .unwrap();
    let w = g.report.warnings.join("\n");
    assert!(
        w.contains("fluid[0]") && w.contains("z extent 0.55") && w.contains("18 whole layers"),
        "{w}"
    );
    assert!(!w.contains("x extent") && !w.contains("y extent"), "{w}");
    let tiny = refused(gen(
        "setup = \"tank\"\nfluid_spacing = 0.03\n[tank]\nsize = [1.2, 0.3, 0.9]\nfluid = [{ \
         min = [0, 0, 0], max = [0.3, 0.3, 0.54] }]\n[[solids]]\nshape = \"box\"\nmin = [0.59, \
         0.1, 0.1]\nmax = [0.61, 0.11, 0.11]",
    ));
    assert!(
        tiny.contains("particles.solids[0]") && tiny.contains("no boundary particle"),
        "{tiny}"
    );
    let cut = gen(
        "setup = \"tank\"\nfluid_spacing = 0.03\n[tank]\nsize = [1.2, 0.3, 0.9]\nfluid = [{ \
         min = [0, 0, 0], max = [0.3, 0.3, 0.54] }]\n[[solids]]\nshape = \"cylinder\"\ncentre \
         = [0.8, 0.3, 0.0]\nradius = 0.1\nlength = 0.3",
    )
    .unwrap();
    assert!(g.report.warnings.len() == 1);
    assert!(cut
        .report
        .warnings
        .iter()
        .any(|w| w.contains("cut at the tank's faces")));
}

/// Fluid boxes off the boundary lattice lose nodes within r0 of the walls: the scene is told
/// how many and how to align them.
#[test]
fn fluid_dropped_beside_walls_is_reported() {
    let g = gen(
        "setup = \"tank\"\nfluid_spacing = 0.03\nboundary_spacing = 0.02\n[tank]\nsize = \
         [0.6, 0.3, 0.6]\nfluid = [{ min = [0, 0, 0], max = [0.6, 0.3, 0.3] }]\n[[solids]]\n\
         shape = \"box\"\nmin = [0.2, 0.0, 0.0]\nmax = [0.31, 0.3, 0.13]",
    )
    .unwrap();
    let w = g.report.warnings.join("\n");
    assert!(
        w.contains("closer than r0") && w.contains("were left out"),
        "{w}"
    );
}

/// Issue #27's edge bug: a DEM of 7 × 7 nodes 0.05 m apart with its first node at 0 put its
/// last sample at 6·0.05 = 0.30000000000000004, past the last node, so the north terrain row
/// and the north wall vanished. Now every edge has its terrain row (7 nodes) and its wall: 3
/// layers (support 0.13 m at bs = 0.05 m) beyond the edge, the first bs/2 out, from the terrain
/// down a support and up to 0.1 m above the water (at least 7 nodes × 3 heights above the bed).
#[test]
fn the_dems_last_row_and_its_wall_are_kept() {
    let mut text = String::from(
        "ncols 7\nnrows 7\nxllcenter 0\nyllcenter 0\ncellsize 0.05\nNODATA_value -9999\n",
    );
    for _ in 0..7 {
        text.push_str("-0.2 -0.2 -0.2 -0.2 -0.2 -0.2 -0.2\n");
    }
    let raw = runup_dem::parse_esri_ascii(&text, "flume.asc").unwrap();
    let cfg: runup_dem::DemConfig =
        toml::from_str("path = \"flume.asc\"\ncrs = \"projected\"").unwrap();
    let dem = runup_dem::prepare(runup_dem::MapGrid::from_dem(raw), &cfg).unwrap();
    let pc: ParticlesConfig = toml::from_str(
        "setup = \"coast\"\nfluid_spacing = 0.05\nboundary_spacing = 0.05\n[walls]\nheight = \
         0.1",
    )
    .unwrap();
    let g = generate(&pc, None, Some(&dem), &|_| 1000.0, 0.13).unwrap();
    let b = of(&g.particles, Kind::Boundary);
    let (x0, x1, y0, y1) = dem.extent();
    let inside = move |v: f64, lo: f64, hi: f64| v >= lo && v <= hi;
    for (name, edge, first) in [
        (
            "south",
            Box::new(move |q: &Vec3| q.y == y0 && inside(q.x, x0, x1))
                as Box<dyn Fn(&Vec3) -> bool>,
            Box::new(move |q: &Vec3| (q.y - (y0 - 0.025)).abs() < 1e-12 && inside(q.x, x0, x1))
                as Box<dyn Fn(&Vec3) -> bool>,
        ),
        (
            "north",
            Box::new(move |q: &Vec3| q.y == y1 && inside(q.x, x0, x1)),
            Box::new(move |q: &Vec3| (q.y - (y1 + 0.025)).abs() < 1e-12 && inside(q.x, x0, x1)),
        ),
        (
            "west",
            Box::new(move |q: &Vec3| q.x == x0 && inside(q.y, y0, y1)),
            Box::new(move |q: &Vec3| (q.x - (x0 - 0.025)).abs() < 1e-12 && inside(q.y, y0, y1)),
        ),
        (
            "east",
            Box::new(move |q: &Vec3| q.x == x1 && inside(q.y, y0, y1)),
            Box::new(move |q: &Vec3| (q.x - (x1 + 0.025)).abs() < 1e-12 && inside(q.y, y0, y1)),
        ),
    ] {
        let terrain = b
            .iter()
            .filter(|q| edge(q) && (q.z + 0.2).abs() < 1e-12)
            .count();
        let wall = b.iter().filter(|q| first(q) && q.z > -0.2).count();
        let deep = b.iter().filter(|q| first(q) && q.z < -0.2 - 0.07).count();
        assert_eq!(terrain, 7, "{name} terrain row");
        assert!(wall >= 7 * 3, "{name} wall: {wall} particles");
        assert_eq!(deep, 7, "{name} wall below the bed");
    }
}
