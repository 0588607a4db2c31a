//! Case 4: steep and rough terrain — water falling onto a near-vertical cliff and onto a DEM
//! whose neighbouring nodes jump by several boundary spacings: none may end up below the
//! terrain, none may stick to it.

use crate::helpers;
use runup_dem::Dem;
use runup_solver::Solver;
use runup_state::{Kind, Particles, Vec3};

/// What one terrain run measured.
pub struct Terrain {
    /// Most fluid particles found below the terrain surface at once.
    pub below: usize,
    /// Deepest a fluid particle was found below the terrain surface / bs.
    pub deepest: f64,
    /// Most fluid particles found at once below the lowest terrain within bs/2 of them
    /// horizontally (inside the terrain, not merely in front of a steep face's staircase).
    pub inside: usize,
    /// Fluid particles resting on the cliff face at the end (see [`cliff`]).
    pub stuck: usize,
    /// Drop of the fluid's centre of mass over the run \[m\].
    pub drop: f64,
    /// Particles lost.
    pub lost: u64,
    /// Largest |ρ/ρ0 − 1| over the run.
    pub density: f64,
}

/// A coast scene on the synthetic DEM `dem` (written to an ESRI ASCII file, read back by the
/// DEM stage as any scene's), `sea` its sea level, with a block of water [lo, hi] released
/// at rest (plus `push` m/s) above it, run to `t_end`.
#[allow(clippy::too_many_arguments)]
fn run(
    dem: &Dem,
    sea: f64,
    lo: Vec3,
    hi: Vec3,
    push: Vec3,
    t_end: f64,
    model: &str,
    stuck: &dyn Fn(&Particles) -> usize,
) -> Terrain {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("terrain.asc");
    let mut f = std::fs::File::create(&path).unwrap();
    runup_dem::write_esri_ascii(dem, &mut f).unwrap();
    let (dp, bs) = (0.04, 0.03);
    let text = format!(
        r#"
[run]
end_time = {t_end}
[dem]
path = "{}"
crs = "projected"
[particles]
setup = "coast"
fluid_spacing = {dp}
boundary_spacing = {bs}
sea_level = {sea}
[particles.walls]
height = 0.8
[solver]
characteristic_velocity = 3.0
[solver.viscosity]
alpha = 0.05
[solver.boundary]
model = "{model}"
"#,
        path.display(),
    );
    let mut p = crate::common::scene(&text);
    let terrain = p.dem.clone().unwrap();
    let r0 = p.generated.repulsion_radius;
    let q = &mut p.generated.particles;
    let mut z = lo.z + 0.5 * dp;
    while z < hi.z {
        let mut y = lo.y + 0.5 * dp;
        while y < hi.y {
            let mut x = lo.x + 0.5 * dp;
            while x < hi.x {
                let t = terrain.height_at(x, y).unwrap_or(f64::INFINITY);
                if z > t + 2.0 * r0 {
                    q.push(
                        Kind::Fluid,
                        Vec3::new(x, y, z),
                        push,
                        1000.0,
                        1000.0 * dp.powi(3),
                    );
                }
                x += dp;
            }
            y += dp;
        }
        z += dp;
    }
    let mut s = Solver::new(&p.scene.solver, p.generated);
    let below = |s: &Solver| {
        let q = s.particles();
        let (mut n, mut inside) = (0, 0);
        let mut deepest: f64 = 0.0;
        for i in helpers::fluid(q) {
            let x = q.pos[i];
            if let Some(t) = terrain.height_at(x.x, x.y) {
                if x.z < t {
                    n += 1;
                    deepest = deepest.max((t - x.z) / bs);
                    let a = 0.5 * bs;
                    let low = [-a, 0.0, a]
                        .iter()
                        .flat_map(|&dx| [-a, 0.0, a].map(|dy| (dx, dy)))
                        .filter_map(|(dx, dy)| terrain.height_at(x.x + dx, x.y + dy))
                        .fold(t, f64::min);
                    if x.z < low {
                        inside += 1;
                    }
                }
            }
        }
        (n, deepest, inside)
    };
    let com = |s: &Solver| {
        let q = s.particles();
        let f = helpers::fluid(q);
        f.iter().map(|&i| q.pos[i].z).sum::<f64>() / f.len() as f64
    };
    let z0 = com(&s);
    let (mut worst, mut deepest, mut density, mut inside) = (0usize, 0.0f64, 0.0f64, 0usize);
    helpers::run_to(&mut s, t_end, |s| {
        let (n, d, k) = below(s);
        worst = worst.max(n);
        deepest = deepest.max(d);
        inside = inside.max(k);
        density = density.max(helpers::density_dev(s.particles(), 1000.0));
    });
    assert!(!helpers::any_nan(s.particles()), "{model}: NaN");
    Terrain {
        below: worst,
        deepest,
        inside,
        stuck: stuck(s.particles()),
        drop: z0 - com(&s),
        lost: crate::common::assert_losses(&s, 0, &format!("terrain {model}")), // measured: 0
        density,
    }
}

/// A cliff: a plain at z = 0 and a plateau 0.4 m high, the face between the DEM nodes at
/// x = 0.51 and 0.57 m (one 0.06 m cell: 81°), 1.2 × 0.36 m, with a pool 0.08 m deep on the
/// plain; a block of water 0.2 × 0.24 × 0.16 m on the plateau's edge, pushed off it at 1 m/s,
/// run to 0.8 s (it falls 0.3 m in 0.25 s). Stuck: at the end, a fluid particle in front of
/// the face (0.43 < x < 0.57 m) between the pool's top + 3 dp and the plateau less dp,
/// moving slower than 10% of the fall speed sqrt(2 g 0.4 m) — water clinging to the face.
fn cliff(model: &str) -> Terrain {
    let cell = 0.06;
    let dem = Dem::from_fn(20, 6, cell, |x, _| if x < 0.5 { 0.0 } else { 0.4 });
    let sea = 0.08;
    let t_end = 0.8;
    run(
        &dem,
        sea,
        Vec3::new(0.56, 0.06, 0.4),
        Vec3::new(0.76, 0.30, 0.56),
        Vec3::new(-1.0, 0.0, 0.0),
        t_end,
        model,
        &|q: &Particles| {
            helpers::fluid(q)
                .iter()
                .filter(|&&i| {
                    let x = q.pos[i];
                    x.x > 0.43
                        && x.x < 0.57
                        && x.z > sea + 0.12
                        && x.z < 0.36
                        && q.vel[i].norm() < 0.1 * (2.0 * 9.81 * 0.4f64).sqrt()
                })
                .count()
        },
    )
}

/// Rough terrain: a 1:4 ramp down to a pool, with every DEM node (0.06 m apart) raised or
/// lowered by up to ±0.1 m (3.3 boundary spacings) by a fixed pseudo-random pattern; a block
/// of water dropped from 0.1 m above its upper part.
fn rough(model: &str) -> Terrain {
    let cell = 0.06;
    let bump = |x: f64, y: f64| {
        let (i, j) = ((x / cell) as u64, (y / cell) as u64);
        let h =
            (i.wrapping_mul(2_654_435_761) ^ j.wrapping_mul(40_503)).wrapping_mul(2_246_822_519);
        ((h >> 40) % 1000) as f64 / 1000.0 * 0.2 - 0.1
    };
    let dem = Dem::from_fn(20, 6, cell, |x, y| 0.3 - 0.25 * x + bump(x, y));
    run(
        &dem,
        0.05,
        Vec3::new(0.2, 0.06, 0.45),
        Vec3::new(0.5, 0.30, 0.6),
        Vec3::zeros(),
        0.8,
        model,
        &|_| 0,
    )
}

/// Bounds, for each boundary model (3D, dp = 0.04 m, boundary spacing bs = 0.03 m):
/// - no fluid particle is ever inside the terrain: below the lowest of the DEM's bilinear
///   surface within bs/2 of it horizontally (the boundary particles sample the surface every
///   bs, so a steep face is a staircase of columns bs apart): 0 at every step, every model;
/// - with dynamic boundary particles, none even below the bilinear surface at its own x, y
///   (0 at every step); Monaghan's repulsive-only walls let a few particles into the
///   staircase of the cliff's face (measured 3, at most 1.2 bs below the bilinear face, all
///   in front of a column: raising the strength D 4× or 16× does not remove them), bound 10;
/// - no particle clings to the cliff face at the end (count 0, see [`cliff`]);
/// - the water goes down: the centre of mass drops by more than 0.1 m on the cliff (of the
///   ~0.3 m fall to the pool) and 0.15 m on the rough ramp (measured: docs/stability.md's table);
/// - none lost, max |ρ/ρ0 − 1| below 20% (the landing is an impact at ~2.5 m/s with
///   c_s = 30 m/s: water hammer 8%).
#[test]
fn water_on_a_cliff_and_on_rough_terrain_stays_above_it() {
    for model in helpers::BOUNDARY_MODELS {
        for (case, r) in [("cliff", cliff(model)), ("rough", rough(model))] {
            println!(
                "{case} {model}: max below terrain {} (deepest {:.3} bs), inside {}, stuck {}, \
                 centre of mass dropped {:.3} m, lost {}, max |ρ/ρ0−1| {:.3}",
                r.below, r.deepest, r.inside, r.stuck, r.drop, r.lost, r.density
            );
            assert_eq!(r.inside, 0, "{case} {model}: particles inside the terrain");
            let below = if model == "repulsive" { 10 } else { 0 };
            assert!(
                r.below <= below,
                "{case} {model}: {} particles below the terrain",
                r.below
            );
            assert_eq!(r.stuck, 0, "{case} {model}: particles stuck to the face");
            let drop = if case == "cliff" { 0.1 } else { 0.15 };
            assert!(r.drop > drop, "{case} {model}: dropped only {} m", r.drop);
            assert!(
                r.density < 0.2,
                "{case} {model}: density deviation {}",
                r.density
            );
        }
    }
}
