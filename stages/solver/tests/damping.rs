//! Damping zones end to end: a block of water moving into a zone loses its kinetic energy there
//! while an identical block beside it, outside the zone, keeps it.

use runup_testkit as common;

use runup_scene::{prepare, Source};
use runup_solver::Solver;
use runup_state::{Kind, Vec3};

/// No gravity, a 3.5 × 2 × 1 m tank, two 0.5 × 0.4 × 0.4 m blocks floating clear of the walls
/// at 1 m/s along +x, 1 m apart across it; the zone x ∈ [1.5, 2.5] (damping growing with x,
/// κ = 20/s) covers the first block's lane only. After 1.2 s the damped block keeps under 3% of
/// its kinetic energy (measured 0.86%) and its front stopped short of x = 2.2 (undamped: 2.675;
/// a lone particle would stop (3W²v/κ)^(1/3) = 0.53 m into the zone); the free one keeps all of
/// it (1e-9; measured: exactly), as it moves rigidly without pressure or viscous forces.
#[test]
fn a_zone_absorbs_what_enters_it() {
    let text = r#"
[run]
end_time = 1.2
frame_interval = 0.0

[particles]
setup = "tank"
fluid_spacing = 0.05

[particles.tank]
size = [3.5, 2.0, 1.0]
fluid = [ { min = [1.0, 0.1, 0.3], max = [1.5, 0.5, 0.7] },
          { min = [1.0, 1.5, 0.3], max = [1.5, 1.9, 0.7] } ]

[solver]
gravity = 0.0
characteristic_velocity = 1.0

[[solver.damping]]
min = [1.5, 0.0, 0.0]
max = [2.5, 1.0, 1.0]
direction = "+x"
strength = 20.0
"#;
    let mut p = prepare(
        &Source::Text {
            text: text.into(),
            name: "damping".into(),
        },
        &[],
    )
    .unwrap();
    let q = &mut p.generated.particles;
    for i in 0..q.len() {
        if q.kind[i] == Kind::Fluid {
            q.vel[i] = Vec3::new(1.0, 0.0, 0.0);
        }
    }
    let mut s = Solver::new(&p.scene.solver, p.generated);
    let ke = |s: &Solver| {
        let q = s.particles();
        let (mut damped, mut free) = (0.0, 0.0);
        for i in 0..q.len() {
            if q.kind[i] == Kind::Fluid {
                let e = 0.5 * q.mass[i] * q.vel[i].norm_squared();
                if q.pos[i].y < 1.0 {
                    damped += e;
                } else {
                    free += e;
                }
            }
        }
        (damped, free)
    };
    let (d0, f0) = ke(&s);
    assert!(d0 > 0.0 && (d0 - f0).abs() < 1e-12 * d0, "two equal blocks");
    while s.state().time < 1.2 {
        s.step(1.2);
        if s.state().step.is_multiple_of(100) {
            let (d, _) = ke(&s);
            println!("t={:.3}: damped block keeps {:.4}", s.state().time, d / d0);
        }
    }
    let (d, f) = ke(&s);
    println!(
        "damped block keeps {:.4} of its KE, free block {:.3e} relative change; {} steps",
        d / d0,
        (f - f0) / f0,
        s.state().step
    );
    assert!(
        d < 0.03 * d0,
        "damped block kept {:.3} of its energy",
        d / d0
    );
    assert!((f - f0).abs() < 1e-9 * f0, "free block: {f} vs {f0}");
    // The solver's ledger counts what the zone removed: the damped block's lost kinetic energy,
    // less the little that went into compression, viscosity and the walls instead (measured:
    // 1.0% with the default extrapolated walls, whose pressure does work on the sliding block;
    // 1e-4 with DBC walls).
    let loss = s.state().energy.damping_loss;
    println!(
        "ledger damping loss {loss:.4e} J, the block lost {:.4e} J",
        d0 - d
    );
    assert!(
        (loss - (d0 - d)).abs() < 0.02 * (d0 - d),
        "ledger {loss} vs lost {}",
        d0 - d
    );
    // The zone held the damped block back: its front stopped well short of 1.5 + 0.8 m.
    let q = s.particles();
    let front = (0..q.len())
        .filter(|&i| q.kind[i] == Kind::Fluid && q.pos[i].y < 1.0)
        .map(|i| q.pos[i].x)
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(front < 2.2, "front at {front}");
    common::assert_losses(&s, 0, "damping zone"); // measured: 0
}

#[test]
fn bad_zone_is_named() {
    let text = common::tank(
        [1.0, 0.1, 0.4],
        [[0.0, 0.0, 0.0], [1.0, 0.1, 0.2]],
        0.025,
        0.1,
        "[[solver.damping]]\nmin = [0.5, 0.0, 0.0]\nmax = [1.0, 0.1, 0.4]\ndirection = \"east\"\nstrength = 5.0\n",
    );
    let err = match prepare(
        &Source::Text {
            text,
            name: "s.toml".into(),
        },
        &[],
    ) {
        Ok(_) => panic!("accepted"),
        Err(e) => e.to_string(),
    };
    assert!(
        err.contains("solver.damping") && err.contains("direction = \"east\""),
        "{err}"
    );
}
