//! Case 9: laboratory geometry (issue #27): still water against a sloping floor and around
//! solids stays still, inside its walls, with no hole opening beside them.

use crate::helpers;
use runup_particles::Floor;
use runup_solver::Solver;
use runup_state::Particles;

/// What one run measured.
struct Lab {
    /// Largest fluid KE over the run / (M g H).
    ke: f64,
    /// Fastest fluid particle at the end / sqrt(g H).
    speed: f64,
    /// Fluid particles below the bed (more than dp/4 into it) at the end: a leak.
    leaked: usize,
    /// Largest gap between the bed and the lowest fluid particle over each dp-wide column under
    /// water (in dp), at the end; 0.5 dp at the start (the first layer's centre).
    gap: f64,
    lost: u64,
}

/// The lowest fluid particle over each dp-wide column (x, and y in 3D) whose bed is at least
/// 3 dp under the still-water level `hw`, minus the bed there, in dp: the largest.
fn largest_gap(p: &Particles, floor: &Floor, dp: f64, hw: f64) -> f64 {
    use std::collections::BTreeMap;
    let mut low: BTreeMap<(i64, i64), (f64, f64)> = BTreeMap::new();
    for i in helpers::fluid(p) {
        let q = p.pos[i];
        let k = ((q.x / dp).floor() as i64, (q.y / dp).floor() as i64);
        let bed = floor.at(((k.0 as f64) + 0.5) * dp);
        if bed > hw - 3.0 * dp {
            continue;
        }
        let e = low.entry(k).or_insert((f64::MAX, bed));
        e.0 = e.0.min(q.z);
    }
    low.values()
        .map(|&(z, bed)| (z - bed) / dp)
        .fold(0.0, f64::max)
}

/// Still water `hw` deep over `floor` in a tank `size`, `steps` steps.
fn run(
    dim: u8,
    size: [f64; 3],
    floor: &[[f64; 2]],
    hw: f64,
    dp: f64,
    steps: u64,
    extra: &str,
) -> Lab {
    let points: Vec<String> = floor
        .iter()
        .map(|p| format!("[{}, {}]", p[0], p[1]))
        .collect();
    let text = crate::common::tank(size, [[0.0; 3], [size[0], size[1], hw]], dp, 10.0, extra)
        .replace(
            "setup = \"tank\"",
            &format!("setup = \"tank\"\ndimensions = {dim}"),
        )
        .replace(
            "[particles.tank]\n",
            &format!("[particles.tank]\nfloor = [{}]\n", points.join(", ")),
        );
    let p = crate::common::scene(&text);
    assert!(p.warnings.is_empty(), "{:?}", p.warnings);
    let bed = Floor::new(floor);
    let mut s = Solver::new(&p.scene.solver, p.generated);
    let q = s.particles();
    let mass: f64 = helpers::fluid(q).iter().map(|&i| q.mass[i]).sum();
    let n0 = helpers::fluid(q).len();
    let gap0 = largest_gap(q, &bed, dp, hw);
    assert!(
        (gap0 - 0.5).abs() < 0.5 + 1e-9,
        "at the start: gap {gap0} dp"
    );
    let mut ke: f64 = 0.0;
    for _ in 0..steps {
        s.step(f64::INFINITY);
        ke = ke.max(helpers::mechanical(s.particles(), 9.81).0);
    }
    let q = s.particles();
    assert!(!helpers::any_nan(q), "{dim}D: a non-finite value");
    let leaked = helpers::fluid(q)
        .into_iter()
        .filter(|&i| q.pos[i].z < bed.at(q.pos[i].x) - 0.25 * dp)
        .count();
    let r = Lab {
        ke: ke / (mass * 9.81 * hw),
        speed: helpers::max_speed(q) / (9.81 * hw).sqrt(),
        leaked,
        gap: largest_gap(q, &bed, dp, hw),
        lost: s.state().lost,
    };
    println!(
        "still water on a floor profile, {dim}D, {n0} fluid, t = {:.2} s ({steps} steps): max \
         KE/(MgH) = {:.2e}, fastest {:.2e} sqrt(gH), {} below the bed, largest bed gap {:.2} dp \
         (start {gap0:.2}), lost {}",
        s.state().time,
        r.ke,
        r.speed,
        r.leaked,
        r.gap,
        r.lost
    );
    r
}

/// 2D: H = 0.2 m over a flat floor then a 1:2 slope rising out of the water, dp = H/20, 5,000
/// steps (≈ 1 s, ≈ 60 passes of sound over the depth), with the scene defaults (each boundary
/// model with a fluid-side force) and with the paper's model. Particle-loss budget: none.
/// Bounds: KE ≤ 2e-5 M g H with the defaults (measured 3.6e-6) and ≤ 3e-4 with the paper's
/// model (measured 1.4e-4: its wall corner rings, README Scene defaults) — all KE is noise,
/// the water starts hydrostatic; fastest particle < 2% (defaults; measured 1.1%) or 7% (paper;
/// 4.7%) of sqrt(gH); no particle more than dp/4 into the bed, and no gap over 1.5 dp between
/// the bed and the water above it (a hole opening beside the slope, or the water pulling off it).
#[test]
fn still_water_on_a_slope_2d() {
    for (model, preset, ke_max, v_max) in [
        ("dynamic_repulsive", "default", 2e-5, 0.02),
        ("dynamic", "default", 2e-5, 0.02),
        ("adami", "default", 2e-5, 0.02),
        ("dynamic_repulsive", "debroux2001", 3e-4, 0.07),
    ] {
        let extra =
            format!("[solver]\npreset = \"{preset}\"\n[solver.boundary]\nmodel = \"{model}\"\n");
        let r = run(
            2,
            [1.2, 0.1, 0.5],
            &[[0.4, 0.0], [1.2, 0.4]],
            0.2,
            0.01,
            5000,
            &extra,
        );
        let tag = format!("{model} / {preset}");
        assert_eq!(r.lost, 0, "{tag}: particles lost");
        assert!(r.ke < ke_max, "{tag}: KE {:.3e} of MgH", r.ke);
        assert!(r.speed < v_max, "{tag}: fastest {:.3e} sqrt(gH)", r.speed);
        assert_eq!(r.leaked, 0, "{tag}: fluid inside the bed");
        assert!(r.gap < 1.5, "{tag}: a {:.2} dp gap above the bed", r.gap);
    }
}

/// 3D: a 1:3 beach in a flume 0.16 m wide at dp = H/10 (3,350 fluid particles), 1,500 steps
/// (≈ 0.5 s), the defaults. Same budget; KE ≤ 2e-5 M g H (measured 9.5e-7), fastest < 2% of
/// sqrt(gH) (0.15%), no leak, no gap.
#[test]
fn still_water_on_a_slope_3d() {
    let adami = "[solver]\npair_precision = \"f32\"\n[solver.boundary]\nmodel = \"adami\"\n";
    for (tag, extra) in [("defaults", ""), ("adami, f32 pairs", adami)] {
        let r = run(
            3,
            [0.8, 0.16, 0.35],
            &[[0.3, 0.0], [0.8, 0.1667]],
            0.16,
            0.016,
            1500,
            extra,
        );
        assert_eq!(r.lost, 0, "{tag}: particles lost");
        assert!(r.ke < 2e-5, "{tag}: KE {:.3e} of MgH", r.ke);
        assert!(r.speed < 0.02, "{tag}: fastest {:.3e} sqrt(gH)", r.speed);
        assert_eq!(r.leaked, 0, "{tag}: fluid inside the bed");
        assert!(r.gap < 1.5, "{tag}: a {:.2} dp gap above the bed", r.gap);
    }
}
