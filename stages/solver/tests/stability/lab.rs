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

/// Still water `hw` deep over `floor` (sampled `sampling`) in a `dim`-D tank `size`, `steps`
/// steps.
fn run(
    (dim, sampling): (u8, &str),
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
            &format!(
                "[particles.tank]\nfloor = [{}]\nfloor_sampling = \"{sampling}\"\n",
                points.join(", ")
            ),
        );
    let p = crate::common::scene(&text);
    assert!(p.warnings.is_empty(), "{:?}", p.warnings);
    let bed = Floor::new(floor);
    let mut s = Solver::new(&p.scene.solver, p.generated);
    let q = s.particles();
    let mass: f64 = helpers::fluid(q).iter().map(|&i| q.mass[i]).sum();
    let n0 = helpers::fluid(q).len();
    let gap0 = largest_gap(q, &bed, dp, hw);
    // The fitted bed keeps the lattice 0.4–1.4 dp off it along its normal (vertically up to
    // 1.4/cos β dp; a level bed 0.5 dp).
    assert!(gap0 < 1.6, "at the start: gap {gap0} dp");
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
        lost: crate::common::assert_losses(
            &s,
            0,
            &format!("still water on a {sampling} floor, {dim}D"),
        ), // measured: 0
    };
    println!(
        "still water on a {sampling} floor profile, {dim}D, {n0} fluid, t = {:.2} s ({steps} steps): max \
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

/// Bounds of one still-water run: max KE / (M g H), fastest / sqrt(gH), largest bed gap [dp].
type Bounds = (f64, f64, f64);

/// 2D: H = 0.2 m over a flat floor then a 1:2 slope rising out of the water, dp = H/20, 5,000
/// steps (≈ 1 s, ≈ 60 passes of sound over the depth), each boundary model with a fluid-side
/// force on the staircase bed (`floor_sampling = "lattice"`) and on the fitted bed (the
/// default), and the paper's model. Particle-loss budget: none; no particle more than dp/4
/// into the bed. All KE is noise: the water starts hydrostatic. On the lattice the fluid and
/// the bed share one lattice and the water stays still: KE ≤ 2e-5 M g H (measured 3.6e-6),
/// fastest < 2% of sqrt(gH) (1.1%), no gap over 1.5 dp between the bed and the water above it.
/// On the fitted bed the lattice water meets the slope 0.4–1.4 dp off it and settles into
/// that gap along the whole slope; the sheet next to the frictionless bed keeps moving
/// (measured 2026-12-24, adami / DBC: KE 3.3e-4 / 1.2e-4, fastest 4.1% / 2.6% of sqrt(gH) at
/// the end, gaps of 1.6 / 2.4 dp opening at the toe): bounded at about twice that. The paper's model: KE ≤ 3e-4 (1.4e-4: its wall corner rings),
/// fastest < 7% (4.7%).
#[test]
fn still_water_on_a_slope_2d() {
    let fitted: Bounds = (8e-4, 0.08, 3.5);
    let lattice: Bounds = (2e-5, 0.02, 1.5);
    for (model, preset, sampling, (ke_max, v_max, gap_max)) in [
        ("dynamic_repulsive", "default", "lattice", lattice),
        ("dynamic", "default", "lattice", lattice),
        ("adami", "default", "lattice", lattice),
        (
            "dynamic_repulsive",
            "debroux2001",
            "lattice",
            (3e-4, 0.07, 1.5),
        ),
        ("adami", "default", "fitted", fitted),
        ("dynamic", "default", "fitted", fitted),
    ] {
        let extra =
            format!("[solver]\npreset = \"{preset}\"\n[solver.boundary]\nmodel = \"{model}\"\n");
        let r = run(
            (2, sampling),
            [1.2, 0.1, 0.5],
            &[[0.4, 0.0], [1.2, 0.4]],
            0.2,
            0.01,
            5000,
            &extra,
        );
        let tag = format!("{model} / {preset} / {sampling}");
        assert!(r.ke < ke_max, "{tag}: KE {:.3e} of MgH", r.ke);
        assert!(r.speed < v_max, "{tag}: fastest {:.3e} sqrt(gH)", r.speed);
        assert_eq!(r.leaked, 0, "{tag}: fluid inside the bed");
        assert!(
            r.gap < gap_max,
            "{tag}: a {:.2} dp gap above the bed",
            r.gap
        );
    }
}

/// 3D: a 1:3 beach in a flume 0.16 m wide at dp = H/10 (3,350 fluid particles), 1,500 steps
/// (≈ 0.5 s). The same budget. On the lattice bed, with the defaults and with adami walls and
/// f32 pairs: KE ≤ 2e-5 M g H (measured 9.5e-7), fastest < 2% of sqrt(gH) (0.15%), no gap over
/// 1.5 dp. On the fitted bed (the default) the sheet beside the slope moves (measured
/// 2026-12-24: KE 1.3e-3, fastest 10% of sqrt(gH), a 2.9 dp gap at the toe): bounded at about
/// twice that.
#[test]
fn still_water_on_a_slope_3d() {
    let adami = "[solver]\npair_precision = \"f32\"\n[solver.boundary]\nmodel = \"adami\"\n";
    let lattice: Bounds = (2e-5, 0.02, 1.5);
    for (tag, sampling, extra, (ke_max, v_max, gap_max)) in [
        ("defaults", "lattice", "", lattice),
        ("adami, f32 pairs", "lattice", adami, lattice),
        ("defaults", "fitted", "", (3e-3, 0.2, 4.0)),
    ] {
        let r = run(
            (3, sampling),
            [0.8, 0.16, 0.35],
            &[[0.3, 0.0], [0.8, 0.1667]],
            0.16,
            0.016,
            1500,
            extra,
        );
        let tag = format!("{tag} / {sampling}");
        assert!(r.ke < ke_max, "{tag}: KE {:.3e} of MgH", r.ke);
        assert!(r.speed < v_max, "{tag}: fastest {:.3e} sqrt(gH)", r.speed);
        assert_eq!(r.leaked, 0, "{tag}: fluid inside the bed");
        assert!(
            r.gap < gap_max,
            "{tag}: a {:.2} dp gap above the bed",
            r.gap
        );
    }
}
