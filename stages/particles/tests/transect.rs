//! A 2D coast: the flume along `[particles.transect]` is the tank with the DEM's profile as its
//! floor (issue #27).

use runup_dem::Dem;
use runup_particles::{flume, generate, Floor, ParticlesConfig};
use runup_state::{Generated, Kind};

/// A DEM 61 × 5 nodes 0.05 m apart (x from 0.025 to 3.025 m): flat at z = −0.2 m to the node
/// at x = 1.025 m, then rising 1:8 (the shoreline at x = 2.625 m).
fn dem() -> Dem {
    Dem::from_fn(61, 5, 0.05, |x, _| -0.2 + ((x - 1.025) / 8.0).max(0.0))
}

fn gen(text: &str, dem: Option<&Dem>) -> Result<Generated, String> {
    let cfg: ParticlesConfig = toml::from_str(text).map_err(|e| e.to_string())?;
    cfg.validate()?;
    let support = 2.6 * cfg.fluid_spacing;
    generate(&cfg, None, dem, &|_| 1000.0, support).map_err(|e| e.to_string())
}

const COAST: &str = "setup = \"coast\"\ndimensions = 2\nfluid_spacing = 0.02\n[walls]\nheight = \
                     0.2\n[transect]\nstart = [0.025, 0.1]\nend = [3.025, 0.1]\n";

/// The transect's floor is the DEM's profile, exactly (the DEM is bilinear, the profile
/// piecewise linear between nodes): bed(s) = max(0, (s − 1)/8) above the lowest bed, and
/// sea level 0.2 m above it; and the flume generates the same particles as the hand-written tank
/// with that floor: equal counts of fluid, walls and floor, every fluid particle at the same place.
#[test]
fn a_transect_is_the_tank_with_the_dems_profile() {
    let d = dem();
    let cfg: ParticlesConfig = toml::from_str(COAST).unwrap();
    let f = flume(&cfg, Some(&d)).unwrap().unwrap();
    let t = f.tank.as_ref().unwrap();
    let floor = Floor::new(&t.floor);
    for k in 0..=300 {
        let s = k as f64 * 0.01;
        let want = ((s - 1.0) / 8.0).max(0.0);
        assert!(
            (floor.at(s) - want).abs() < 1e-12,
            "bed at {s}: {}",
            floor.at(s)
        );
    }
    assert!((f.sea_level - 0.2).abs() < 1e-12, "{}", f.sea_level);
    assert_eq!(t.size[0], 3.0);
    let g = gen(COAST, Some(&d)).unwrap();
    assert!(g.report.warnings.is_empty(), "{:?}", g.report.warnings);
    assert_eq!(g.dimensions, 2);
    let tank = format!(
        "setup = \"tank\"\ndimensions = 2\nfluid_spacing = 0.02\n[tank]\nsize = [3.0, 0.02, \
         {}]\nfloor = [[1.0, 0.0], [3.0, 0.25]]\nfluid = [{{ min = [0, 0, 0], max = [3.0, \
         0.02, 0.2] }}]",
        t.size[2]
    );
    let h = gen(&tank, None).unwrap();
    println!("transect {:?}, tank {:?}", g.report.parts, h.report.parts);
    assert_eq!(g.report.parts, h.report.parts);
    let fluid = |g: &Generated| {
        let p = &g.particles;
        (0..p.len())
            .filter(|&i| p.kind[i] == Kind::Fluid)
            .map(|i| p.pos[i])
            .collect::<Vec<_>>()
    };
    let (a, b) = (fluid(&g), fluid(&h));
    assert_eq!(a.len(), b.len());
    assert!(a.iter().zip(&b).all(|(p, q)| (p - q).norm() < 1e-12));
    // 0.2 m of water, 10 layers, over 50 dp of flat bed and the wedge up to the shore at
    // s = 2.6 m: every node above the bed and 0.4 dp clear of it filled (the bed is fitted).
    let clear = |x: f64, z: f64| {
        let d = (0..=30_000)
            .map(|i| {
                let u = 3.0 * i as f64 / 30_000.0;
                (u - x).hypot(floor.at(u) - z)
            })
            .fold(f64::INFINITY, f64::min);
        z >= floor.at(x) && d >= 0.4 * 0.02
    };
    let open = (0..150)
        .flat_map(|i| (0..10).map(move |k| ((i as f64 + 0.5) * 0.02, (k as f64 + 0.5) * 0.02)))
        .filter(|&(x, z)| clear(x, z))
        .count();
    assert_eq!(a.len(), open);
}

/// What a transect cannot be: off the DEM, over dry land, without `dimensions = 2`, or a 2D
/// coast without one; each message names the key.
#[test]
fn bad_transects_are_refused_naming_the_key() {
    let d = dem();
    let off = COAST.replace("end = [3.025, 0.1]", "end = [3.5, 0.1]");
    let e = gen(&off, Some(&d)).unwrap_err();
    assert!(
        e.contains("particles.transect") && e.contains("leaves the DEM"),
        "{e}"
    );
    let dry = COAST.replace(
        "fluid_spacing = 0.02",
        "fluid_spacing = 0.02\nsea_level = -0.5",
    );
    let e = gen(&dry, Some(&d)).unwrap_err();
    assert!(
        e.contains("particles.transect") && e.contains("above"),
        "{e}"
    );
    let none = COAST.split("[transect]").next().unwrap().to_string();
    let e = gen(&none, Some(&d)).unwrap_err();
    assert!(e.contains("[particles.transect]"), "{e}");
    let three = COAST.replace("dimensions = 2", "dimensions = 3");
    let e = gen(&three, Some(&d)).unwrap_err();
    assert!(
        e.contains("particles.transect") && e.contains("dimensions = 2"),
        "{e}"
    );
    let same = COAST.replace("end = [3.025, 0.1]", "end = [0.025, 0.1]");
    let e = gen(&same, Some(&d)).unwrap_err();
    assert!(
        e.contains("particles.transect") && e.contains("differ"),
        "{e}"
    );
}
