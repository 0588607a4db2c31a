//! Scene builders and measurements shared by the stability cases.

use runup_solver::Solver;
use runup_state::{Domain, Generated, Kind, Particles, Vec3};

/// The three boundary models, as the scene names them.
pub const BOUNDARY_MODELS: [&str; 3] = ["dynamic_repulsive", "dynamic", "repulsive"];

/// A tank scene (`common::tank`) in `dim` dimensions (2: the x–z plane, `size[1]` unused).
pub fn tank(
    dim: u8,
    size: [f64; 3],
    water: [[f64; 3]; 2],
    dp: f64,
    extra: &str,
) -> runup_scene::Prepared {
    tank_with(dim, size, water, dp, "", extra)
}

/// As [`tank`], with more `[particles]` keys (`particles`: TOML lines).
pub fn tank_with(
    dim: u8,
    size: [f64; 3],
    water: [[f64; 3]; 2],
    dp: f64,
    particles: &str,
    extra: &str,
) -> runup_scene::Prepared {
    let text = crate::common::tank(size, water, dp, 10.0, extra).replace(
        "setup = \"tank\"",
        &format!("setup = \"tank\"\ndimensions = {dim}\n{particles}"),
    );
    crate::common::scene(&text)
}

/// A 2D scene (x–z plane) of the free fluid particles `p` (spacing `dp`, no boundary), in the
/// box `min`..`max` (x and z; y spans one spacing), still-water depth `depth`.
pub fn free_2d(p: Particles, dp: f64, min: [f64; 2], max: [f64; 2], depth: f64) -> Generated {
    free(
        p,
        dp,
        Vec3::new(min[0], -0.5 * dp, min[1]),
        Vec3::new(max[0], 0.5 * dp, max[1]),
        depth,
        2,
    )
}

/// A scene of the free fluid particles `p` (spacing `dp`, no boundary) in `dim` dimensions, in
/// the box `min`..`max`, still-water depth `depth`.
pub fn free(p: Particles, dp: f64, min: Vec3, max: Vec3, depth: f64, dim: u8) -> Generated {
    Generated {
        particles: p,
        domain: Domain { min, max },
        fluid_spacing: dp,
        boundary_spacing: dp,
        repulsion_radius: dp,
        rho0: 1000.0,
        water_depth: depth,
        wavemaker: None,
        report: Default::default(),
        dimensions: dim,
    }
}

/// Slots of the fluid particles.
pub fn fluid(p: &Particles) -> Vec<usize> {
    (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid).collect()
}

/// Kinetic and potential energy (z from 0) of the fluid [J, or J/m in 2D].
pub fn mechanical(p: &Particles, g: f64) -> (f64, f64) {
    fluid(p).iter().fold((0.0, 0.0), |(k, u), &i| {
        (
            k + 0.5 * p.mass[i] * p.vel[i].norm_squared(),
            u + p.mass[i] * g * p.pos[i].z,
        )
    })
}

/// Largest |ρ/ρ0 − 1| over the fluid.
pub fn density_dev(p: &Particles, rho0: f64) -> f64 {
    fluid(p)
        .iter()
        .map(|&i| (p.rho[i] / rho0 - 1.0).abs())
        .fold(0.0, f64::max)
}

/// Largest fluid speed [m/s].
pub fn max_speed(p: &Particles) -> f64 {
    fluid(p)
        .iter()
        .map(|&i| p.vel[i].norm())
        .fold(0.0, f64::max)
}

/// Whether any fluid particle holds a non-finite value.
pub fn any_nan(p: &Particles) -> bool {
    fluid(p).iter().any(|&i| {
        !(p.pos[i].iter().all(|c| c.is_finite())
            && p.vel[i].iter().all(|c| c.is_finite())
            && p.rho[i].is_finite()
            && p.pressure[i].is_finite())
    })
}

/// Fluid particles beyond the faces of the box `lo`–`hi` (the tank's inner faces; `None`
/// components are unbounded): how many, and the deepest excursion beyond a face \[m\].
pub fn outside(p: &Particles, lo: [Option<f64>; 3], hi: [Option<f64>; 3]) -> (usize, f64) {
    let mut n = 0;
    let mut deepest: f64 = 0.0;
    for i in fluid(p) {
        let mut d: f64 = 0.0;
        for c in 0..3 {
            if let Some(l) = lo[c] {
                d = d.max(l - p.pos[i][c]);
            }
            if let Some(h) = hi[c] {
                d = d.max(p.pos[i][c] - h);
            }
        }
        if d > 0.0 {
            n += 1;
        }
        deepest = deepest.max(d);
    }
    (n, deepest)
}

/// Nearest-neighbour distance of each fluid particle among the fluid, brute force over a cell
/// list of cell `cell` (positions only: x–z in 2D, since y is 0).
pub fn nearest(p: &Particles, cell: f64) -> Vec<f64> {
    use std::collections::HashMap;
    let f = fluid(p);
    let key = |x: &Vec3| {
        (
            (x.x / cell).floor() as i64,
            (x.y / cell).floor() as i64,
            (x.z / cell).floor() as i64,
        )
    };
    let mut cells: HashMap<(i64, i64, i64), Vec<usize>> = HashMap::new();
    for &i in &f {
        cells.entry(key(&p.pos[i])).or_default().push(i);
    }
    f.iter()
        .map(|&i| {
            let (a, b, c) = key(&p.pos[i]);
            let mut best = f64::MAX;
            for da in -1..=1 {
                for db in -1..=1 {
                    for dc in -1..=1 {
                        if let Some(v) = cells.get(&(a + da, b + db, c + dc)) {
                            for &j in v {
                                if j != i {
                                    best = best.min((p.pos[i] - p.pos[j]).norm());
                                }
                            }
                        }
                    }
                }
            }
            best
        })
        .collect()
}

/// Runs `s` to `t_end`, calling `each` after every step; returns the smallest dt taken.
pub fn run_to(s: &mut Solver, t_end: f64, mut each: impl FnMut(&Solver)) -> f64 {
    let mut dt_min = f64::MAX;
    while s.state().time < t_end {
        let info = s.step(t_end);
        if s.state().time < t_end {
            dt_min = dt_min.min(info.dt);
        }
        each(s);
    }
    dt_min
}
