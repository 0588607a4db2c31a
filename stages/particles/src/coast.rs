//! Coasts: boundary particles on a DEM surface, walls on its sides, the ocean as a fluid lattice
//! (only the water connected to the ocean seed: see [`crate::ocean`]).

use crate::lattice::{centred, nodes, Clearance};
use crate::{push_wall, stroke_normal, Domain, GenerateError, Generated, ParticlesConfig};
use crate::{Motion, Wavemaker, WavemakerConfig};
use runup_dem::Dem;
use runup_state::{Kind, Particles, Vec3};

pub(crate) fn generate(
    cfg: &ParticlesConfig,
    wavemaker: Option<&WavemakerConfig>,
    motion: Option<&Motion>,
    dem: &Dem,
    hydrostatic: &dyn Fn(f64) -> f64,
    support: f64,
) -> Result<Generated, GenerateError> {
    let dp = cfg.fluid_spacing;
    let bs = cfg.boundary_spacing();
    let r0 = cfg.repulsion_radius();
    let sea = cfg.sea_level;
    let (xmin, xmax, ymin, ymax) = dem.extent();
    let (zmin, zmax) = dem.z_range();
    let mut p = Particles::default();

    // Terrain surface sampled at the boundary spacing (bilinear), stacked one kernel support
    // deep (so fluid on the seabed has a full support) and deeper under steep cells so no
    // hole wider than the spacing opens between neighbouring columns.
    let xs: Vec<f64> = nodes(xmin, xmax, bs).collect();
    let ys: Vec<f64> = nodes(ymin, ymax, bs).collect();
    let nx = xs.len();
    let heights: Vec<Option<f64>> = ys
        .iter()
        .flat_map(|&y| xs.iter().map(move |&x| (x, y)))
        .map(|(x, y)| dem.height_at(x, y))
        .collect();
    for (j, &y) in ys.iter().enumerate() {
        for (i, &x) in xs.iter().enumerate() {
            let Some(z) = heights[j * nx + i] else {
                continue;
            };
            push_wall(&mut p, Kind::Boundary, Vec3::new(x, y, z), cfg);
            let mut lowest = z;
            let neighbours = [(-1i64, 0i64), (1, 0), (0, -1), (0, 1)];
            for (di, dj) in neighbours {
                let (ii, jj) = (i as i64 + di, j as i64 + dj);
                if ii >= 0 && jj >= 0 && (ii as usize) < nx && (jj as usize) < ys.len() {
                    if let Some(zn) = heights[jj as usize * nx + ii as usize] {
                        lowest = lowest.min(zn);
                    }
                }
            }
            let mut zf = z - bs;
            // Full-support layers only where water can reach (below the walls' top): down to
            // where a fluid particle half a spacing above the surface (closer than it comes)
            // still has boundary neighbours, 2h − min(dp, bs)/2 below the surface; a deeper
            // layer would never be within 2h of the fluid.
            let reach = sea + cfg.walls.height;
            let floor = if z <= reach {
                (lowest + 0.5 * bs).min(z - (support - 0.5 * dp.min(bs)))
            } else {
                lowest + 0.5 * bs
            };
            while zf > floor {
                push_wall(&mut p, Kind::Boundary, Vec3::new(x, y, zf), cfg);
                zf -= bs;
            }
        }
    }

    let mut report = crate::Report {
        parts: vec![("seabed and terrain".into(), p.len())],
        ..crate::Report::default()
    };
    // Walls on the four sides, from the terrain up to sea level + walls.height.
    if cfg.walls.enabled {
        let top = sea + cfg.walls.height;
        let mut wall = |i: usize, j: usize| {
            if let Some(z) = heights[j * nx + i] {
                let mut zw = z + bs;
                while zw <= top {
                    push_wall(&mut p, Kind::Boundary, Vec3::new(xs[i], ys[j], zw), cfg);
                    zw += bs;
                }
            }
        };
        for i in 0..nx {
            wall(i, 0);
            wall(i, ys.len() - 1);
        }
        for j in 1..ys.len() - 1 {
            wall(0, j);
            wall(nx - 1, j);
        }
    }

    if cfg.walls.enabled {
        let n = p.len() - report.parts[0].1;
        report.parts.push(("walls".into(), n));
        if n == 0 {
            report.warnings.push(
                "particles.walls: no wall particle was made (the DEM's edges are NODATA or above \
                 sea level + walls.height); water reaching an edge leaves the domain"
                    .into(),
            );
        }
    }

    // The piston: a vertical sheet on its line, from below the seabed to sea level + top.
    let piston = match wavemaker {
        Some(w) => {
            let line = crate::placement::piston_line(w, Some(dem), sea)?;
            let normal = stroke_normal(&line)?;
            let a = Vec3::new(line.start[0], line.start[1], 0.0);
            let b = Vec3::new(line.end[0], line.end[1], 0.0);
            let len = (b - a).norm();
            let along: Vec<Vec3> = nodes(0.0, len, bs)
                .map(|s| a + (b - a) * (s / len))
                .collect();
            let bottom = along
                .iter()
                .filter_map(|q| dem.height_at(q.x, q.y))
                .fold(f64::INFINITY, f64::min)
                .min(sea)
                - bs;
            for q in &along {
                for l in 0..((support / bs - 1e-9).ceil().max(1.0) as usize) {
                    let back = normal * (-(l as f64) * bs);
                    for z in nodes(bottom, sea + w.top, bs) {
                        let b = Vec3::new(q.x, q.y, z) + back;
                        push_wall(&mut p, Kind::Piston, b, cfg);
                    }
                }
            }
            Some((a, normal, w.clone(), line))
        }
        None => None,
    };

    // The ocean: lattice nodes below sea level and above the terrain, on the stroke side of the
    // piston, no closer than r0 to any boundary particle.
    let clearance = Clearance::new(&p.pos, r0);
    let mass = cfg.rho0 * dp.powi(3);
    let mut deepest = sea;
    let zs: Vec<f64> = centred(zmin.min(sea), sea, dp).collect();
    let cx: Vec<f64> = centred(xmin, xmax, dp).collect();
    let cy: Vec<f64> = centred(ymin, ymax, dp).collect();
    let stroke_side = |x: f64, y: f64| {
        piston
            .as_ref()
            .is_none_or(|(a, n, w, l)| !crate::shadowed(w, l, a, n, &Vec3::new(x, y, sea)))
    };
    let ocean = crate::ocean::ocean_columns(dem, &cx, &cy, sea, cfg.ocean_seed, &stroke_side)?;
    for (j, &y) in cy.iter().enumerate() {
        for (i, &x) in cx.iter().enumerate() {
            if !ocean[j * cx.len() + i] {
                continue;
            }
            let Some(t) = dem.height_at(x, y) else {
                continue;
            };
            for &z in zs.iter().rev() {
                if z <= t {
                    break;
                }
                let q = Vec3::new(x, y, z);
                if piston
                    .as_ref()
                    .is_some_and(|(a, n, w, l)| crate::shadowed(w, l, a, n, &q))
                {
                    continue;
                }
                if clearance.is_clear(&q) {
                    p.push(Kind::Fluid, q, Vec3::zeros(), hydrostatic(sea - z), mass);
                    deepest = deepest.min(t);
                }
            }
        }
    }
    if p.count(Kind::Fluid) == 0 {
        return Err(GenerateError::NoFluid(format!(
            "no DEM cell connected to the ocean seed lies below particles.sea_level = {sea} m \
             on the wave-maker's stroke side deeper than r0 = {r0} m; check sea_level, \
             particles.ocean_seed and the DEM's elevation sign"
        )));
    }
    let top = zmax.max(sea + wavemaker.map_or(0.0, |w| w.top));
    let depth = crate::water_depth(cfg, Some(dem));
    debug_assert!(sea - deepest <= depth + 1e-9);
    let headroom = cfg.headroom.unwrap_or(4.0 * depth);
    Ok(Generated {
        particles: p,
        domain: Domain {
            min: Vec3::new(
                xmin - r0,
                ymin - r0,
                zmin.min(sea - depth) - support - 2.0 * bs,
            ),
            max: Vec3::new(xmax + r0, ymax + r0, top + headroom),
        },
        fluid_spacing: dp,
        boundary_spacing: bs,
        repulsion_radius: r0,
        rho0: cfg.rho0,
        water_depth: depth,
        dimensions: 3,
        wavemaker: piston
            .zip(motion)
            .map(|((_, normal, config, line), m)| Wavemaker {
                normal,
                config,
                line,
                motion: m.clone(),
            }),
        report,
    })
}

#[cfg(test)]
mod tests {
    use crate::{generate, ParticlesConfig};
    use runup_dem::Dem;
    use runup_state::Kind;

    #[test]
    fn the_fluid_fills_the_sea_but_not_the_inland_basin() {
        let dem = Dem::from_fn(60, 50, 10.0, crate::ocean::tests::basin_coast);
        let cfg: ParticlesConfig =
            toml::from_str("setup = \"coast\"\nfluid_spacing = 10.0\n[walls]\nheight = 20.0")
                .unwrap();
        let g = generate(&cfg, None, Some(&dem), &|_| 1000.0, 26.0).unwrap();
        let p = &g.particles;
        let fluid: Vec<_> = (0..p.len()).filter(|&k| p.kind[k] == Kind::Fluid).collect();
        assert!(fluid.len() > 1000, "{}", fluid.len());
        for &k in &fluid {
            let q = p.pos[k];
            let r = ((q.x - 300.0).powi(2) + (q.y - 350.0).powi(2)).sqrt();
            assert!(r > 60.0, "fluid in the basin at {q:?}");
            // Ocean only south of the shoreline (y = 200), and above the terrain.
            assert!(
                q.y < 200.0 && q.z > dem.height_at(q.x, q.y).unwrap(),
                "{q:?}"
            );
        }
        // Seeded in the basin, the basin is what fills: it is deep enough to hold fluid.
        let cfg = ParticlesConfig {
            ocean_seed: Some([300.0, 350.0]),
            ..cfg
        };
        let g = generate(&cfg, None, Some(&dem), &|_| 1000.0, 26.0).unwrap();
        let p = &g.particles;
        let inland = (0..p.len()).filter(|&k| p.kind[k] == Kind::Fluid);
        assert!(inland.clone().count() > 20, "{}", inland.clone().count());
        for k in inland {
            let q = p.pos[k];
            assert!(((q.x - 300.0).powi(2) + (q.y - 350.0).powi(2)).sqrt() < 60.0);
        }
    }
}
