//! Rectangular tanks (dam breaks, still water, flumes).

use crate::lattice::{centred, nodes, Clearance};
use crate::{stroke_normal, Domain, GenerateError, Generated, ParticlesConfig, TankConfig};
use crate::{Wavemaker, WavemakerConfig};
use runup_state::{Kind, Particles, Vec3};

pub(crate) fn generate(
    cfg: &ParticlesConfig,
    tank: &TankConfig,
    wavemaker: Option<&WavemakerConfig>,
    hydrostatic: &dyn Fn(f64) -> f64,
    support: f64,
) -> Result<Generated, GenerateError> {
    let dp = cfg.fluid_spacing;
    let bs = cfg.boundary_spacing();
    let r0 = cfg.repulsion_radius();
    let [lx, ly, lz] = tank.size;
    let mut p = Particles::default();
    let bmass = cfg.rho0 * bs.powi(3);

    // Floor and four walls, open at the top: a cell-centred lattice continuing outside the
    // tank's faces, `layers` deep, so a fluid particle at a wall has a full kernel support and
    // (when the spacings are equal) the boundary lattice continues the fluid's.
    let layers = (support / bs - 1e-9).ceil().max(1.0) as i64;
    let axis = |len: f64| -> Vec<f64> {
        let n = (len / bs).round().max(1.0) as i64;
        let step = len / n as f64;
        (-layers..n + layers)
            .map(|i| (i as f64 + 0.5) * step)
            .collect()
    };
    let (xs, ys, zs) = (axis(lx), axis(ly), axis(lz));
    for &z in zs.iter().filter(|&&z| z < lz) {
        for &y in &ys {
            for &x in &xs {
                let inside = x > 0.0 && x < lx && y > 0.0 && y < ly && z > 0.0;
                if !inside {
                    p.push(
                        Kind::Boundary,
                        Vec3::new(x, y, z),
                        Vec3::zeros(),
                        cfg.rho0,
                        bmass,
                    );
                }
            }
        }
    }
    let layers = layers as usize;

    let water_top = tank.fluid.iter().map(|b| b.max[2]).fold(0.0, f64::max);
    let piston = match wavemaker {
        Some(w) => {
            let normal = stroke_normal(w)?;
            let a = Vec3::new(w.start[0], w.start[1], 0.0);
            let b = Vec3::new(w.end[0], w.end[1], 0.0);
            let len = (b - a).norm();
            // The piston is `layers` sheets thick, behind its face (half a spacing back, like
            // the walls).
            for l in 0..layers {
                let back = normal * (-(l as f64 + 0.5) * bs);
                for s in nodes(0.0, len, bs) {
                    for z in centred(0.0, water_top + w.top, bs) {
                        let q = a + (b - a) * (s / len) + Vec3::new(0.0, 0.0, z) + back;
                        p.push(Kind::Piston, q, Vec3::zeros(), cfg.rho0, bmass);
                    }
                }
            }
            Some((a, normal, w.clone()))
        }
        None => None,
    };

    let clearance = Clearance::new(&p.pos, r0);
    let mass = cfg.rho0 * dp.powi(3);
    for b in &tank.fluid {
        for z in centred(b.min[2], b.max[2], dp) {
            let rho = hydrostatic(b.max[2] - z);
            for y in centred(b.min[1], b.max[1], dp) {
                for x in centred(b.min[0], b.max[0], dp) {
                    let q = Vec3::new(x, y, z);
                    let behind = piston
                        .as_ref()
                        .is_some_and(|(a, n, _)| (q - a).dot(n) < 0.0);
                    if !behind && clearance.is_clear(&q) {
                        p.push(Kind::Fluid, q, Vec3::zeros(), rho, mass);
                    }
                }
            }
        }
    }
    if p.count(Kind::Fluid) == 0 {
        return Err(GenerateError::NoFluid(format!(
            "the fluid boxes hold no lattice node at spacing {dp} m farther than r0 = {r0} m \
             from the walls; make the boxes larger or the spacing smaller"
        )));
    }
    let headroom = cfg.headroom.unwrap_or(lz.max(water_top));
    Ok(Generated {
        particles: p,
        domain: Domain {
            min: Vec3::new(-r0, -r0, -r0) - Vec3::repeat(layers as f64 * bs),
            max: Vec3::new(lx + r0, ly + r0, lz + headroom)
                + Vec3::new(1.0, 1.0, 0.0) * (layers as f64 * bs),
        },
        fluid_spacing: dp,
        boundary_spacing: bs,
        repulsion_radius: r0,
        rho0: cfg.rho0,
        water_depth: water_top,
        wavemaker: piston.map(|(_, normal, config)| Wavemaker { normal, config }),
    })
}
