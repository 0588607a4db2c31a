//! Rectangular tanks (dam breaks, still water, flumes).

use crate::lattice::{centred, nodes, Clearance};
use crate::{
    push_wall, stroke_normal, Floor, FloorSampling, GenerateError, ParticlesConfig, TankConfig,
    WavemakerConfig,
};
use runup_state::{Domain, Generated, Kind, Motion, Particles, Report, Vec3, Wavemaker};

pub(crate) fn generate(
    cfg: &ParticlesConfig,
    tank: &TankConfig,
    wavemaker: Option<&WavemakerConfig>,
    motion: Option<&Motion>,
    hydrostatic: &dyn Fn(f64) -> f64,
    support: f64,
) -> Result<Generated, GenerateError> {
    let dp = cfg.fluid_spacing;
    let bs = cfg.boundary_spacing();
    let r0 = cfg.repulsion_radius();
    let [lx, ly, lz] = tank.size;
    let mut p = Particles::default();

    // Floor and four walls, open at the top: a cell-centred lattice continuing outside the
    // tank's faces, `layers` deep, so a fluid particle at a wall has a full kernel support and
    // (when the spacings are equal) the boundary lattice continues the fluid's.
    let layers = cfg.wall_layers(support) as i64;
    let axis = |len: f64| -> Vec<f64> {
        let n = (len / bs).round().max(1.0) as i64;
        let step = len / n as f64;
        (-layers..n + layers)
            .map(|i| (i as f64 + 0.5) * step)
            .collect()
    };
    // 2D: one layer at y = 0, walls in x and z only.
    let two_d = cfg.dimensions == 2;
    // A coast's profile run as a flume (see `crate::transect::flume`).
    let from_transect = cfg.transect.is_some();
    let (xs, zs) = (axis(lx), axis(lz));
    let ys = if two_d { vec![0.0] } else { axis(ly) };
    let fluid_ys = |b: &crate::FluidBox| {
        if two_d {
            vec![0.0]
        } else {
            centred(b.min[1], b.max[1], dp).collect()
        }
    };
    // A profile sampled along itself replaces the lattice's floor under the tank's interior.
    let floor = Floor::new(&tank.floor);
    let fitted = tank.floor_sampling == FloorSampling::Fitted && !floor.is_flat();
    for &z in zs.iter().filter(|&&z| z < lz) {
        for &y in &ys {
            for &x in &xs {
                let within = x > 0.0 && x < lx && (two_d || (y > 0.0 && y < ly));
                // Inside the tank, or under its interior where the fitted bed stands instead.
                let skip = within && (z > 0.0 || fitted);
                if !skip {
                    push_wall(&mut p, Kind::Boundary, Vec3::new(x, y, z), cfg);
                }
            }
        }
    }
    let mut report = Report {
        parts: vec![("walls".into(), p.len())],
        ..Report::default()
    };

    // The floor's profile (unless fitted) and the solids, on the same lattice inside the tank.
    let shapes = cfg
        .solids
        .iter()
        .enumerate()
        .map(|(i, s)| s.shape(&format!("particles.solids[{i}]")))
        .collect::<Result<Vec<_>, _>>()
        .map_err(GenerateError::Placement)?;
    // Inside, the lattice is the fluid's (boxes from a corner on it): nodes (i + ½)·bs from
    // the tank's corner, whatever the tank's size.
    let within = |len: f64| -> Vec<f64> {
        (0..)
            .map(|i| (i as f64 + 0.5) * bs)
            .take_while(|&c| c < len)
            .collect()
    };
    let iys = if two_d { vec![0.0] } else { within(ly) };
    let filled = crate::fill::fill(&within(lx), &iys, &within(lz), &floor, &shapes, support);
    for (&q, &o) in filled.pos.iter().zip(&filled.owner) {
        if !(fitted && o == 0) {
            push_wall(&mut p, Kind::Boundary, q, cfg);
        }
    }
    let profile = crate::bed::polyline(&floor, lx);
    if fitted {
        let start = p.len();
        for q in crate::bed::fitted(&profile, bs, layers as usize) {
            for &y in &iys {
                push_wall(&mut p, Kind::Boundary, Vec3::new(q[0], y, q[1]), cfg);
            }
        }
        report.parts.push(("floor".into(), p.len() - start));
    } else if !floor.is_flat() {
        let n = filled.owner.iter().filter(|&&o| o == 0).count();
        report.parts.push(("floor".into(), n));
    }
    for (i, (s, faces)) in cfg.solids.iter().zip(filled.faces).enumerate() {
        let name = s.name(i);
        let n = filled.owner.iter().filter(|&&o| o == i + 1).count();
        if n == 0 {
            return Err(GenerateError::Placement(format!(
                "particles.solids[{i}] ({name}) holds no boundary particle: no lattice node at \
                 spacing {bs} m inside the tank lies in it{}; make it larger than the spacing or \
                 move it into the tank [0, {lx}] × [0, {ly}] × [0, {lz}]",
                if two_d {
                    " (a 2D scene is the plane y = 0: the solid must cross it)"
                } else {
                    ""
                }
            )));
        }
        let (lo, hi) = shapes[i].bounds();
        let size = [lx, ly, lz];
        if (0..3).any(|c| (c != 1 || !two_d) && (lo[c] < 0.0 || hi[c] > size[c])) {
            report.warnings.push(format!(
                "particles.solids[{i}] ({name}) reaches outside the tank [0, {lx}] × [0, {ly}] \
                 × [0, {lz}] (its bounds {:?} to {:?}): it is cut at the tank's faces",
                lo.as_slice(),
                hi.as_slice()
            ));
        }
        report.solids.push(runup_state::SolidReport {
            name,
            particles: n,
            faces,
        });
    }
    let layers = layers as usize;

    let water_top = tank.fluid.iter().map(|b| b.max[2]).fold(0.0, f64::max);
    let piston = match wavemaker {
        Some(w) => {
            let line = crate::placement::piston_line(w, None, water_top)?;
            let normal = stroke_normal(&line)?;
            let a = Vec3::new(line.start[0], line.start[1], 0.0);
            let b = Vec3::new(line.end[0], line.end[1], 0.0);
            let len = (b - a).norm();
            if two_d && normal.y.abs() > 1e-9 {
                return Err(GenerateError::NoFluid(
                    "in 2D the wave-maker line must run along y (start and end with the same x) \
                     so that it moves along x"
                        .into(),
                ));
            }
            let bed = floor.at(a.x).max(floor.at(b.x));
            if bed > 0.0 && !from_transect {
                return Err(GenerateError::Placement(format!(
                    "the wave-maker stands where the floor profile is raised ({bed} m at x = \
                     {} to {}); put it on the level floor z = 0 (particles.tank.floor)",
                    a.x, b.x
                )));
            }
            // A coast's flume may stand its paddle on the raised bed: its sheets start a
            // support below the bed there, on the lattice (z = 0 in a hand-written tank).
            let low = ((floor.at(a.x).min(floor.at(b.x)) - support) / bs)
                .floor()
                .max(0.0)
                * bs;
            // A paddle with a draft stops that far below the water, leaving a gap under it.
            let low = w.draft.map_or(low, |d| low.max(water_top - d));
            let a = if two_d { Vec3::new(a.x, 0.0, 0.0) } else { a };
            let along = if two_d {
                vec![0.0]
            } else {
                nodes(0.0, len, bs).collect()
            };
            // The piston is `layers` sheets thick, behind its face (half a spacing back, like
            // the walls).
            for l in 0..layers {
                let back = normal * (-(l as f64 + 0.5) * bs);
                for &s in &along {
                    for z in centred(low, water_top + w.top, bs) {
                        let q = a
                            + (b - a) * (s / len) * f64::from(u8::from(!two_d))
                            + Vec3::new(0.0, 0.0, z)
                            + back;
                        push_wall(&mut p, Kind::Piston, q, cfg);
                    }
                }
            }
            Some((a, normal, w.clone(), line))
        }
        None => None,
    };

    let clearance = Clearance::new(&p.pos, r0);
    let mass = cfg.rho0 * dp.powi(i32::from(cfg.dimensions));
    for (i, b) in tank.fluid.iter().enumerate() {
        if !from_transect {
            warn_lattice_fit(i, b, dp, two_d, &mut report.warnings);
        }
        let (mut open, mut dropped) = (0usize, 0usize);
        for z in centred(b.min[2], b.max[2], dp) {
            let rho = hydrostatic(b.max[2] - z);
            for y in fluid_ys(b) {
                for x in centred(b.min[0], b.max[0], dp) {
                    let q = Vec3::new(x, y, z);
                    if crate::fill::owner_of(&q, &floor, &shapes).is_some() {
                        continue;
                    }
                    // A fitted bed's first layer is half a spacing down: fluid keeps (nearly)
                    // half a spacing above it, as on a level floor.
                    if fitted && crate::bed::distance(&profile, q.x, q.z) < 0.4 * dp {
                        continue;
                    }
                    let behind = piston
                        .as_ref()
                        .is_some_and(|(a, n, w, l)| crate::shadowed(w, l, a, n, &q));
                    if behind {
                        continue;
                    }
                    open += 1;
                    if clearance.is_clear(&q) {
                        p.push(Kind::Fluid, q, Vec3::zeros(), rho, mass);
                    } else {
                        dropped += 1;
                    }
                }
            }
        }
        if dropped as f64 > 0.005 * open as f64 {
            let key = if from_transect {
                "particles.transect (its water)".to_string()
            } else {
                format!("particles.tank.fluid[{i}]")
            };
            report.warnings.push(format!(
                "{key}: {dropped} of its {open} lattice nodes ({:.1}%) lie \
                 closer than r0 = {r0} m to boundary particles and were left out, leaving gaps \
                 beside walls, floor or solids; the fluid lattice is offset from the boundary's: \
                 give the box corners on multiples of fluid_spacing and boundary_spacing = \
                 fluid_spacing, or a tank size that is a multiple of it",
                100.0 * dropped as f64 / open.max(1) as f64,
                r0 = (r0 * 1e6).round() / 1e6,
            ));
        }
    }
    if p.count(Kind::Fluid) == 0 {
        return Err(GenerateError::NoFluid(format!(
            "the fluid boxes hold no lattice node at spacing {dp} m farther than r0 = {r0} m \
             from the walls; make the boxes larger or the spacing smaller",
            r0 = (r0 * 1e6).round() / 1e6
        )));
    }
    let headroom = cfg.headroom.unwrap_or(lz.max(water_top));
    Ok(Generated {
        particles: p,
        domain: if two_d {
            // One cell across y: the neighbour search visits 9 cells, not 27.
            let pad = layers as f64 * bs + r0;
            Domain {
                min: Vec3::new(-pad, -0.5 * dp, -pad),
                max: Vec3::new(lx + pad, 0.5 * dp, lz + headroom),
            }
        } else {
            Domain {
                min: Vec3::new(-r0, -r0, -r0) - Vec3::repeat(layers as f64 * bs),
                max: Vec3::new(lx + r0, ly + r0, lz + headroom)
                    + Vec3::new(1.0, 1.0, 0.0) * (layers as f64 * bs),
            }
        },
        fluid_spacing: dp,
        boundary_spacing: bs,
        repulsion_radius: r0,
        rho0: cfg.rho0,
        water_depth: water_top,
        dimensions: cfg.dimensions,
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

/// Warns when the lattice of fluid box `i` (whole layers of `dp`) falls short of the box by more
/// than 0.5% along an axis, naming the sizes that fit.
fn warn_lattice_fit(i: usize, b: &crate::FluidBox, dp: f64, two_d: bool, out: &mut Vec<String>) {
    for (c, axis) in ["x", "y", "z"].iter().enumerate() {
        if c == 1 && two_d {
            continue;
        }
        let e = b.max[c] - b.min[c];
        let n = (e / dp + 1e-9).floor();
        let held = n * dp;
        if e - held > 0.005 * e {
            out.push(format!(
                "particles.tank.fluid[{i}]: its {axis} extent {e} m holds {n} whole layers of \
                 fluid_spacing {dp} m = {held:.6} m ({:.1}% less); make it {held:.6} or \
                 {:.6} m, or pick a spacing that divides it",
                100.0 * (e - held) / e,
                held + dp
            ));
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::{
        FluidBox, MotionKind, ParticlesConfig, Setup, TankConfig, WallsConfig, WavemakerConfig,
    };
    use runup_state::{Generated, Kind};

    fn scene(water_behind: bool) -> runup_state::Particles {
        scene_with(water_behind, None, None).particles
    }

    fn scene_with(water_behind: bool, draft: Option<f64>, layers: Option<u32>) -> Generated {
        let cfg = ParticlesConfig {
            fluid_spacing: 0.05,
            boundary_spacing: None,
            rho0: 1000.0,
            repulsion_radius: None,
            headroom: None,
            wall_layers: layers,
            setup: Setup::Tank,
            sea_level: 0.0,
            ocean_seed: None,
            tank: Some(TankConfig {
                size: [1.0, 0.4, 0.5],
                fluid: vec![FluidBox {
                    min: [0.0; 3],
                    max: [1.0, 0.4, 0.3],
                }],
                floor: vec![],
                floor_sampling: Default::default(),
            }),
            walls: WallsConfig::default(),
            dimensions: 3,
            solids: vec![],
            transect: None,
        };
        // A piston across the middle half of the tank's width at x = 0.5, moving +x.
        let w = WavemakerConfig {
            start: Some([0.5, 0.3]),
            end: Some([0.5, 0.1]),
            frame: crate::LineFrame::Local,
            aim: None,
            top: 0.1,
            draft,
            motion: MotionKind::Sinusoidal,
            v_max: Some(1.0),
            f: Some(1.0),
            stop_time: Some(1.0),
            series: None,
            transfer: None,
            height: None,
            depth: None,
            hinge_depth: None,
            amplitude: None,
            period: None,
            water_behind,
        };
        let m = crate::motion(&cfg, &w, None, 9.81).unwrap();
        crate::generate(&cfg, Some((&w, &m)), None, &|_| 1000.0, 0.13).unwrap()
    }

    /// `particles.wall_layers`: the floor, walls and piston are that many layers deep (the
    /// deepest floor layer at (n − ½)·bs below it), and fewer than a support's worth
    /// (2h = 0.13 m at bs = 0.05 m: 3) is warned of as thin walls.
    #[test]
    fn wall_layers_set_the_walls_depth() {
        let deepest = |g: &Generated, kind: Kind| {
            let p = &g.particles;
            (0..p.len())
                .filter(|&i| p.kind[i] == kind)
                .map(|i| p.pos[i].z.min(p.pos[i].x.min(1.0 - p.pos[i].x)))
                .fold(f64::INFINITY, f64::min)
        };
        let mut counts = Vec::new();
        for (layers, want) in [(None, 3), (Some(3), 3), (Some(2), 2), (Some(1), 1)] {
            let g = scene_with(true, None, layers);
            let z = deepest(&g, Kind::Boundary);
            let expect = -(want as f64 - 0.5) * 0.05;
            assert!(
                (z - expect).abs() < 1e-9,
                "{layers:?}: deepest {z}, want {expect}"
            );
            let pistons = g.particles.count(Kind::Piston);
            let thin = g.report.warnings.iter().any(|w| w.contains("thin walls"));
            assert_eq!(thin, want < 3, "{layers:?}: {:?}", g.report.warnings);
            counts.push((g.particles.count(Kind::Boundary), pistons));
        }
        assert_eq!(counts[0], counts[1]);
        assert!(
            counts[1].0 > counts[2].0 && counts[2].0 > counts[3].0,
            "{counts:?}"
        );
        assert_eq!(counts[1].1, 3 * counts[3].1, "piston sheets");
    }

    /// A piston with a draft reaches only that far below the water top (0.3 m): its lowest
    /// particles lie half a spacing (0.025 m) above 0.3 − 0.1; without one, half a spacing
    /// above the floor.
    #[test]
    fn a_draft_leaves_a_gap_under_the_piston() {
        let lowest = |p: &runup_state::Particles| {
            (0..p.len())
                .filter(|&i| p.kind[i] == Kind::Piston)
                .map(|i| p.pos[i].z)
                .fold(f64::INFINITY, f64::min)
        };
        let full = lowest(&scene_with(true, None, None).particles);
        let gap = lowest(&scene_with(true, Some(0.1), None).particles);
        assert!((full - 0.025).abs() < 1e-9, "full depth starts at {full}");
        assert!((gap - 0.225).abs() < 1e-9, "a 0.1 m draft starts at {gap}");
    }

    /// Without `water_behind` the piston's back side is dry within its span only; with it,
    /// water fills both sides. The piston itself is no closer than r0 to any fluid.
    #[test]
    fn water_behind_the_piston() {
        for behind in [false, true] {
            let p = scene(behind);
            let shadow = (0..p.len()).filter(|&i| {
                let q = p.pos[i];
                p.kind[i] == Kind::Fluid && q.x < 0.5 && q.y > 0.1 && q.y < 0.3
            });
            let around = (0..p.len())
                .filter(|&i| p.kind[i] == Kind::Fluid && p.pos[i].x < 0.5 && p.pos[i].y < 0.1);
            assert_eq!(shadow.count() > 0, behind);
            assert!(around.count() > 0, "water beyond the piston's ends is kept");
        }
    }
}
