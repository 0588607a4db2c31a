//! The tensile instability control (`[solver.tensile_control]`, δ+-SPH's TIC, Sun et al.
//! 2018, Comput. Phys. Commun. 224, eq. 9): what it changes, and that it changes nothing where
//! no particle is under tension away from the free surface.

use crate::helpers;
use runup_solver::{Solver, SolverConfig, Tait};
use runup_state::{Kind, Particles, Vec3};

/// A free block of `n` particles a side in `dim` dimensions (2: the x–z plane; dp = 1 cm,
/// zero gravity, inviscid, c_s = 10 m/s) at the uniform tension P = −1 kPa, with the particle
/// in the middle moved by `shift` dp along +x (towards its right neighbour). Returns the
/// solver (rates evaluated at t = 0) and the moved particle's slot.
fn block(dim: u8, n: usize, shift: f64, extra: &str) -> (Solver, usize) {
    let dp = 0.01;
    let cfg: SolverConfig = toml::from_str(&format!(
        "gravity = 0.0\ncharacteristic_velocity = 1.0\ndensity_range = [0.0, inf]\n{extra}\n\
         [viscosity]\nmodel = \"laminar\"\nmu = 0.0\n"
    ))
    .unwrap();
    let eos = Tait::new(1000.0, cfg.gamma, 10.0);
    let rho = eos.density(-1000.0);
    let mut p = Particles::default();
    let mid = n / 2;
    let (ny, volume) = if dim == 3 {
        (n, dp * dp * dp)
    } else {
        (1, dp * dp)
    };
    let y = |j: usize| if dim == 3 { (j as f64 + 0.5) * dp } else { 0.0 };
    for i in 0..n {
        for j in 0..ny {
            for k in 0..n {
                let centre = i == mid && k == mid && (dim == 2 || j == mid);
                let dx = if centre { shift * dp } else { 0.0 };
                let x = Vec3::new((i as f64 + 0.5) * dp + dx, y(j), (k as f64 + 0.5) * dp);
                p.push(Kind::Fluid, x, Vec3::zeros(), rho, 1000.0 * volume);
            }
        }
    }
    let l = n as f64 * dp;
    let gen = if dim == 3 {
        helpers::free(
            p,
            dp,
            Vec3::from_element(-l),
            Vec3::from_element(2.0 * l),
            l,
            3,
        )
    } else {
        helpers::free_2d(p, dp, [-l, -l], [2.0 * l, 2.0 * l], l)
    };
    let s = Solver::new(&cfg, gen);
    let moved = Vec3::new(
        (mid as f64 + 0.5 + shift) * dp,
        y(mid),
        (mid as f64 + 0.5) * dp,
    );
    let slot = (0..s.particles().len())
        .min_by(|&a, &b| {
            let d = |i: usize| (s.particles().pos[i] - moved).norm();
            d(a).total_cmp(&d(b))
        })
        .unwrap();
    (s, slot)
}

/// Under uniform tension, at t = 0 (a 24 × 24 block in 2D, 14 × 14 × 14 in 3D, the middle
/// particle 0.1 dp off its lattice site):
/// - without the control, the moved particle is pulled further towards the neighbour it moved
///   to (a_x > 0): the tensile instability (Swegle, Hicks & Attaway 1995) — with the cubic
///   spline at h = 1.3 dp the pull of the neighbour at 0.9 dp beats that of the one at
///   1.1 dp;
/// - with it, every particle farther than 2h + dp from the faces has exactly zero
///   acceleration: its own term is |P_a|/ρ_a² = −P_b/ρ_b² of every neighbour, so each pair
///   term is 0 (the difference form sees no gradient in a uniform pressure);
/// - the outermost layer (in the free-surface region: ∇·r ≈ 1.2 < 1.95 in 2D; on a face, an
///   edge or a corner of the 3D block below the 3D threshold 2.9) gets the standard force,
///   bit for bit. In 3D this checks the 3D threshold: the bulk (∇·r = 3 to rounding) is
///   above it, the faces below.
#[test]
fn tensile_control_removes_the_pull_of_uniform_tension_in_the_bulk() {
    for (dim, n) in [(2u8, 24usize), (3, 14)] {
        let (off, slot) = block(dim, n, 0.1, "");
        let (on, slot_on) = block(dim, n, 0.1, "[tensile_control]");
        assert_eq!(slot, slot_on);
        let a_off = off.accelerations()[slot];
        println!(
            "uniform tension {dim}D: moved particle a = {:+.3e} m/s² without the control, \
             {:+.3e} with",
            a_off.x,
            on.accelerations()[slot].x
        );
        assert!(
            a_off.x > 0.0,
            "{dim}D: no tensile pull without the control: {a_off:?}"
        );
        let dp = 0.01;
        let two_h = 2.6 * dp;
        let l = n as f64 * dp;
        let (mut bulk, mut ring) = (0, 0);
        for i in 0..on.particles().len() {
            let x = on.particles().pos[i];
            let mut edge = x.x.min(l - x.x).min(x.z).min(l - x.z);
            if dim == 3 {
                edge = edge.min(x.y).min(l - x.y);
            }
            let a = on.accelerations()[i];
            if edge > two_h + dp {
                assert_eq!(a.norm(), 0.0, "{dim}D bulk particle at {x:?}: a = {a:?}");
                bulk += 1;
            }
            if edge < dp {
                let b = off.accelerations()[i];
                assert_eq!(a, b, "{dim}D surface particle at {x:?}");
                assert!(b.norm() > 0.0);
                ring += 1;
            }
        }
        let outer = if dim == 3 {
            n.pow(3) - (n - 2).pow(3)
        } else {
            4 * (n - 1)
        };
        assert_eq!(ring, outer, "{dim}D outermost layer");
        assert!(bulk >= 100, "{dim}D: {bulk} bulk particles");
        println!("  {dim}D: {bulk} bulk particles at rest, {ring} on the surface as without it");
    }
}

/// Where no particle away from the free surface is under tension the control changes
/// nothing: 2D still water (0.3 m, dp = 1.5 cm) with dynamic boundaries, 400 steps with and
/// without `[solver.tensile_control]`, gives the same bits. The premise is checked: the least
/// pressure deeper than 2h stays positive (measured 504 Pa). Not with repulsive-only walls:
/// their still water is far from still (docs/stability.md) and its interior goes under
/// tension (measured −12 kPa), where the control does act.
#[test]
fn tensile_control_changes_nothing_without_tension() {
    for model in ["dynamic_repulsive", "dynamic"] {
        let mut states = Vec::new();
        for extra in ["", "[solver.tensile_control]\n"] {
            let p = helpers::tank(
                2,
                [0.6, 0.1, 0.5],
                [[0.0, 0.0, 0.0], [0.6, 0.1, 0.3]],
                0.015,
                // The f64 pair passes in both runs: the control has no f32 form, so the
                // default preset would give the run without it the f32 ones.
                &format!(
                    "[solver]\npair_precision = \"f64\"\n\
                     [solver.viscosity]\nalpha = 0.02\n[solver.boundary]\nmodel = \"{model}\"\n\
                     {extra}"
                ),
            );
            let mut s = Solver::new(&p.scene.solver, p.generated);
            for _ in 0..400 {
                s.step(f64::INFINITY);
            }
            crate::common::assert_losses(&s, 0, &format!("tensile {model} {extra:?}")); // measured: 0
            let q = s.particles();
            let pmin = helpers::fluid(q)
                .iter()
                .filter(|&&i| q.pos[i].z < 0.3 - 2.6 * 0.015 && q.pos[i].z > 2.6 * 0.015)
                .map(|&i| q.pressure[i])
                .fold(f64::MAX, f64::min);
            println!("{model} {extra:?}: least pressure deeper than 2h {pmin:.1} Pa");
            assert!(pmin > 0.0, "{model}: tension at depth, {pmin} Pa");
            let bits: Vec<u64> = q
                .pos
                .iter()
                .chain(&q.vel)
                .flat_map(|v| v.iter().map(|c| c.to_bits()).collect::<Vec<_>>())
                .chain(q.rho.iter().map(|r| r.to_bits()))
                .collect();
            states.push((bits, s.state().time.to_bits()));
        }
        assert!(
            states[0] == states[1],
            "{model}: the control changed the run"
        );
    }
}
