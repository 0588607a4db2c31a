//! δ+-SPH's particle shifting (`[solver.shifting] form = "sun"`) at a flat free surface: the
//! free-surface treatment keeps the shift along the surface, so a fluid at rest on a lattice
//! is not pulled apart across it.

use runup_solver::{ShiftingConfig, ShiftingForm, Solver, SolverConfig, ThreadComm};
use runup_state::{Domain, Generated, Kind, Particles, Vec3};
use runup_testkit as common;

const NX: usize = 24;
const NZ: usize = 10;
const DP: f64 = 0.1;

/// A 2D scene of fluid particles `p` (spacing DP) in a domain reaching `x_max` along x.
fn scene(p: Particles, x_max: f64) -> Generated {
    Generated {
        particles: p,
        domain: Domain {
            min: Vec3::new(-1.0, -0.5 * DP, -1.0),
            max: Vec3::new(x_max, 0.5 * DP, 2.0),
        },
        fluid_spacing: DP,
        boundary_spacing: DP,
        repulsion_radius: DP,
        rho0: 1000.0,
        water_depth: 1.0,
        dimensions: 2,
        wavemaker: None,
        report: Default::default(),
    }
}

/// A 2D slab NX × NZ of fluid at rest at ρ0 in zero gravity, a free surface on every side,
/// with column `shift.0`'s particle in row `shift.1` (from the top) moved by `shift.2` along
/// x. Returns the drift velocity of every particle by (column, row from the top).
fn drifts(shifting: ShiftingConfig, shift: (usize, usize, f64)) -> Vec<Vec<Vec3>> {
    let cfg = SolverConfig {
        gravity: 0.0,
        characteristic_velocity: Some(1.0),
        shifting: Some(shifting),
        ..SolverConfig::default()
    };
    cfg.validate().unwrap();
    let mut p = Particles::default();
    for i in 0..NX {
        for k in 0..NZ {
            let mut x = Vec3::new(i as f64 * DP, 0.0, (NZ - 1 - k) as f64 * DP);
            if (i, k) == (shift.0, shift.1) {
                x.x += shift.2 * DP;
            }
            p.push(Kind::Fluid, x, Vec3::zeros(), 1000.0, 1000.0 * DP * DP);
        }
    }
    let gen = scene(p, 4.0);
    let s = Solver::new(&cfg, gen);
    let (p, drift) = (s.particles(), s.slot_rates().drift);
    let mut out = vec![vec![Vec3::zeros(); NZ]; NX];
    for (q, d) in drift.iter().enumerate() {
        let i = (p.pos[q].x / DP).round() as usize;
        let k = NZ - 1 - (p.pos[q].z / DP).round() as usize;
        out[i][k] = *d;
    }
    out
}

fn sun() -> ShiftingConfig {
    ShiftingConfig {
        form: ShiftingForm::Sun,
        coefficient: None,
        surface_threshold: None,
        region_threshold: None,
        max_step: None,
        anti_clumping: None,
    }
}

/// Away from the slab's sides (column 12, more than 2h = 2.6 dp in), the lattice's ∇C points
/// straight across the top surface in the rows the kernel truncates. Bounds: the top two rows
/// (the surface region, ∇·r < 1.95) get no shift across the surface, |δv_z| < 1e-12 m/s
/// (rounding), against a bulk scale A h V/dp ≈ 5 m/s; with the region narrowed to
/// `region_threshold = 1.5` the second row is outside it and is shifted outwards, measured
/// δv_z = +0.285 m/s (bound > 0.1): the projection is what removes it. A particle of the
/// second row moved 0.2 dp along the surface is shifted back along it (δv_x < −0.01 m/s).
#[test]
fn sun_shifting_has_no_normal_component_at_a_flat_free_surface() {
    let d = drifts(sun(), (0, 0, 0.0));
    for (k, v) in d[12].iter().enumerate().take(4) {
        println!("row {k}: δv = ({:+.3e}, {:+.3e}) m/s", v.x, v.z);
    }
    for (k, v) in d[12].iter().enumerate().take(2) {
        assert!(v.z.abs() < 1e-12, "row {k}: δv_z = {} m/s", v.z);
    }
    let narrow = ShiftingConfig {
        region_threshold: Some(1.5),
        ..sun()
    };
    let d = drifts(narrow, (0, 0, 0.0));
    println!("region 1.5, row 1: δv_z = {:+.3e} m/s", d[12][1].z);
    assert!(d[12][1].z > 0.1, "region 1.5, row 1: δv_z = {}", d[12][1].z);
    let d = drifts(sun(), (12, 1, 0.2));
    println!(
        "row 1 moved 0.2 dp along x: δv = ({:+.3e}, {:+.3e}) m/s",
        d[12][1].x, d[12][1].z
    );
    assert!(d[12][1].x < -0.01, "moved particle: δv_x = {}", d[12][1].x);
}

/// The shifting form's keys are checked: the `sun`-only keys are refused with the default
/// `skillen` form, a region below the surface threshold and ranges are refused, each message
/// naming the key and the fix.
#[test]
fn shifting_keys_are_validated() {
    let with = |s: ShiftingConfig| SolverConfig {
        shifting: Some(s),
        ..SolverConfig::default()
    };
    let skillen = ShiftingConfig {
        form: ShiftingForm::Skillen,
        ..sun()
    };
    assert!(with(skillen.clone()).validate().is_ok());
    assert!(with(sun()).validate().is_ok());
    for s in [
        ShiftingConfig {
            max_step: Some(0.1),
            ..skillen.clone()
        },
        ShiftingConfig {
            region_threshold: Some(1.9),
            ..skillen.clone()
        },
        ShiftingConfig {
            anti_clumping: Some(0.2),
            ..skillen
        },
    ] {
        let e = with(s).validate().unwrap_err();
        assert!(
            e.contains("solver.shifting.") && e.contains("form = \"sun\""),
            "{e}"
        );
    }
    let e = with(ShiftingConfig {
        surface_threshold: Some(1.5),
        region_threshold: Some(1.0),
        ..sun()
    })
    .validate()
    .unwrap_err();
    assert!(e.contains("solver.shifting.region_threshold"), "{e}");
    for (s, key) in [
        (
            ShiftingConfig {
                max_step: Some(2.0),
                ..sun()
            },
            "solver.shifting.max_step",
        ),
        (
            ShiftingConfig {
                anti_clumping: Some(-0.1),
                ..sun()
            },
            "solver.shifting.anti_clumping",
        ),
        (
            ShiftingConfig {
                coefficient: Some(f64::NAN),
                ..sun()
            },
            "solver.shifting.coefficient",
        ),
    ] {
        let e = with(s).validate().unwrap_err();
        assert!(e.contains(key) && e.contains("allowed range"), "{e}");
    }
}

/// `form = "sun"` on two ranks (threads) gives one process's states bit for bit: the surface
/// normal sums the neighbours' ∇C, which the halo refresh carries from their owners.
#[test]
fn sun_shifting_on_two_ranks_is_bitwise_one_process() {
    let cfg = SolverConfig {
        gravity: 0.0,
        characteristic_velocity: Some(1.0),
        shifting: Some(sun()),
        ..SolverConfig::default()
    };
    // A free block moving along x and shearing, so that the shift and the normals act.
    let mut p = Particles::default();
    for i in 0..24 {
        for k in 0..8 {
            let x = Vec3::new(i as f64 * DP, 0.0, k as f64 * DP);
            let v = Vec3::new(0.2 + 0.05 * k as f64, 0.0, 0.02 * ((i % 3) as f64 - 1.0));
            p.push(Kind::Fluid, x, v, 1000.0, 1000.0 * DP * DP);
        }
    }
    let gen = scene(p, 4.0);
    let steps = 60;
    let run = |comm: Box<dyn runup_solver::Comm>| {
        let gen = gen.clone();
        let cfg = cfg.clone();
        std::thread::spawn(move || {
            let mut s = Solver::new_on(&cfg, gen, comm).expect("set up");
            for _ in 0..steps {
                s.step(f64::INFINITY);
            }
            common::assert_losses(&s, 0, "sun shifting, ranks"); // measured: 0
            s.gather().map(|(p, _)| p)
        })
    };
    let one = run(Box::new(runup_solver::SingleRank))
        .join()
        .unwrap()
        .unwrap();
    let handles: Vec<_> = ThreadComm::group(2)
        .into_iter()
        .map(|c| run(Box::new(c)))
        .collect();
    let got: Vec<_> = handles.into_iter().map(|h| h.join().unwrap()).collect();
    let many = got[0].clone().expect("rank 0 gathers");
    assert!(got[1].is_none());
    assert_eq!(one.len(), many.len());
    let moved = (0..one.len())
        .filter(|&i| (one.pos[i] - gen.particles.pos[i]).norm() > 0.0)
        .count();
    assert!(moved > 0);
    for i in 0..one.len() {
        assert_eq!(one.id[i], many.id[i]);
        for c in 0..3 {
            assert_eq!(
                one.pos[i][c].to_bits(),
                many.pos[i][c].to_bits(),
                "particle {} position",
                one.id[i]
            );
            assert_eq!(one.vel[i][c].to_bits(), many.vel[i][c].to_bits());
        }
        assert_eq!(one.rho[i].to_bits(), many.rho[i].to_bits());
    }
}
