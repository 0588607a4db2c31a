//! Coasts: boundary particles on a DEM surface, walls on its sides, the ocean as a fluid lattice
//! (only the water connected to the ocean seed: see [`crate::ocean`]).

use crate::lattice::{centred, nodes, Clearance};
use crate::WavemakerConfig;
use crate::{push_wall, stroke_normal, GenerateError, ParticlesConfig};
use runup_dem::Dem;
use runup_state::{Domain, Generated, Kind, Motion, Particles, Vec3, Wavemaker};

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
    // The bottom of each node's stack (its deepest layer lies above it).
    let mut floors = vec![f64::NEG_INFINITY; heights.len()];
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
            floors[j * nx + i] = floor;
        }
    }

    let mut report = runup_state::Report {
        parts: vec![("seabed and terrain".into(), p.len())],
        ..runup_state::Report::default()
    };
    // Walls on the four sides, a kernel support thick outside the DEM's extent (layers at
    // (l + ½)·bs beyond its edge nodes, corners included), each column from as deep as the
    // seabed stack of the edge node beside it up to sea level + walls.height: the fluid at the
    // wall has a full support and the bed-wall corner is closed. The first layer is (dp + bs)/2
    // from the fluid lattice's first column (dp/2 inside the edge), beyond the default r0.
    let layers = cfg.wall_layers(support);
    if cfg.walls.enabled {
        let top = sea + cfg.walls.height;
        let (ex, ey) = (
            beyond(xmin, xmax, &xs, layers, bs),
            beyond(ymin, ymax, &ys, layers, bs),
        );
        for &(y, j, out_y) in &ey {
            for &(x, i, out_x) in &ex {
                let Some(z) = heights[j * nx + i].filter(|&z| z <= top) else {
                    continue;
                };
                if !(out_x || out_y) {
                    continue;
                }
                let mut zw = z;
                while zw > floors[j * nx + i] {
                    push_wall(&mut p, Kind::Boundary, Vec3::new(x, y, zw), cfg);
                    zw -= bs;
                }
                let mut zw = z + bs;
                while zw <= top {
                    push_wall(&mut p, Kind::Boundary, Vec3::new(x, y, zw), cfg);
                    zw += bs;
                }
            }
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
            // A paddle with a draft stops that far below the water, leaving a gap under it.
            let bottom = w.draft.map_or(bottom, |d| bottom.max(sea - d));
            for q in &along {
                for l in 0..cfg.wall_layers(support) {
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
    // Per lattice column: open nodes (in the water, off the piston's back) and those filled.
    let mut columns = vec![(0usize, 0usize); cx.len() * cy.len()];
    for (j, &y) in cy.iter().enumerate() {
        for (i, &x) in cx.iter().enumerate() {
            if !ocean[j * cx.len() + i] {
                continue;
            }
            let column = &mut columns[j * cx.len() + i];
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
                column.0 += 1;
                if clearance.is_clear(&q) {
                    p.push(Kind::Fluid, q, Vec3::zeros(), hydrostatic(sea - z), mass);
                    deepest = deepest.min(t);
                    column.1 += 1;
                }
            }
        }
    }
    if p.count(Kind::Fluid) == 0 {
        return Err(GenerateError::NoFluid(format!(
            "no DEM cell connected to the ocean seed lies below particles.sea_level = {sea} m \
             on the wave-maker's stroke side deeper than r0 = {r0} m; check sea_level, \
             particles.ocean_seed and the DEM's elevation sign",
            r0 = (r0 * 1e6).round() / 1e6
        )));
    }
    if cfg.walls.enabled {
        report
            .warnings
            .extend(holes_beside_walls(&columns, cx.len(), cy.len(), dp, bs, r0));
    }
    let top = zmax.max(sea + wavemaker.map_or(0.0, |w| w.top));
    let depth = crate::water_depth(cfg, Some(dem));
    debug_assert!(sea - deepest <= depth + 1e-9);
    let headroom = cfg.headroom.unwrap_or(4.0 * depth);
    // The walls' layers lie inside the domain.
    let pad = layers as f64 * bs + r0;
    Ok(Generated {
        particles: p,
        domain: Domain {
            min: Vec3::new(
                xmin - pad,
                ymin - pad,
                zmin.min(sea - depth) - support - 2.0 * bs,
            ),
            max: Vec3::new(xmax + pad, ymax + pad, top + headroom),
        },
        fluid_spacing: dp,
        boundary_spacing: bs,
        repulsion_radius: r0,
        rho0: cfg.rho0,
        water_depth: depth,
        dimensions: 3,
        wavemaker: piston
            .zip(motion)
            .map(|((_, normal, _, line), m)| Wavemaker {
                normal,
                line,
                motion: m.clone(),
            }),
        report,
    })
}

/// The edge nodes `v` of one axis (from `lo` to `hi`) with `layers` wall layers beyond each end
/// at (l + ½)·`bs`: each coordinate with the index of the edge node it continues and whether it
/// lies outside [lo, hi].
fn beyond(lo: f64, hi: f64, v: &[f64], layers: usize, bs: f64) -> Vec<(f64, usize, bool)> {
    let before = (0..layers)
        .rev()
        .map(|l| (lo - (l as f64 + 0.5) * bs, 0, true));
    let inside = v.iter().enumerate().map(|(i, &c)| (c, i, false));
    let after = (0..layers).map(|l| (hi + (l as f64 + 0.5) * bs, v.len() - 1, true));
    before.chain(inside).chain(after).collect()
}

/// Warnings for fluid missing beside a wall: the lattice line of columns next to each of the
/// four walls filled (of its open nodes) more than 10% less than the interior's columns (two
/// or more columns from every wall). `columns[j·nx + i]` holds (open, filled) per column.
pub(crate) fn holes_beside_walls(
    columns: &[(usize, usize)],
    nx: usize,
    ny: usize,
    dp: f64,
    bs: f64,
    r0: f64,
) -> Vec<String> {
    let share = |cells: &mut dyn Iterator<Item = (usize, usize)>| {
        let (open, filled) = cells.fold((0, 0), |(o, f), c| (o + c.0, f + c.1));
        (open, filled)
    };
    let (open, filled) = share(&mut (0..nx * ny).filter_map(|k| {
        let (i, j) = (k % nx, k / nx);
        (i >= 2 && j >= 2 && i + 2 < nx && j + 2 < ny).then_some(columns[k])
    }));
    if open == 0 {
        return Vec::new();
    }
    let interior = filled as f64 / open as f64;
    let names = [
        "west (x = min)",
        "east (x = max)",
        "south (y = min)",
        "north (y = max)",
    ];
    let on = |side: usize, i: usize, j: usize| match side {
        0 => i == 0,
        1 => i + 1 == nx,
        2 => j == 0,
        _ => j + 1 == ny,
    };
    let mut out = Vec::new();
    for (side, name) in names.iter().enumerate() {
        let (o, f) =
            share(&mut (0..nx * ny).filter_map(|k| on(side, k % nx, k / nx).then_some(columns[k])));
        let beside = f as f64 / o.max(1) as f64;
        // A short line (a few shallow columns) says little: the seabed alone may empty it.
        if o >= 50 && beside < 0.9 * interior {
            let gap = 0.5 * (dp + bs);
            let why = if r0 > gap * (1.0 + 1e-9) {
                format!("particles.repulsion_radius = {r0} m keeps fluid farther: lower it to at most that")
            } else {
                format!("particles.repulsion_radius = {r0} m is within it: the terrain beside the wall keeps it out")
            };
            out.push(format!(
                "particles.walls: fluid is missing beside the {name} wall (a hole): the lattice \
                 column next to it holds {f} of its {o} open nodes ({:.1}%), the interior {:.1}%; \
                 the wall's first layer is (fluid_spacing + boundary_spacing)/2 = {gap:.4} m from \
                 it, and {why}",
                100.0 * beside,
                100.0 * interior,
            ));
        }
    }
    out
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
