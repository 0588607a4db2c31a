//! The wave-maker follows eq. (7) exactly and is at rest after its stop time.

use runup_testkit as common;

use runup_solver::Solver;
use runup_state::Kind;

#[test]
fn piston_follows_equation_7_and_stops() {
    let text = common::tank(
        [1.0, 0.1, 0.4],
        [[0.1, 0.0, 0.0], [1.0, 0.1, 0.2]],
        0.025,
        1.0,
        "[wavemaker]\nstart = [0.05, 0.1]\nend = [0.05, 0.0]\nv_max = 0.4\nf = 2.5\nstop_time = 0.4\ntop = 0.1\n",
    );
    let p = common::scene(&text);
    let w = p.scene.wavemaker.clone().unwrap();
    let cfg = p.scene.solver.clone();
    let mut s = Solver::new(&cfg, p.generated);
    let base: Vec<_> = {
        let q = s.particles();
        (0..q.len())
            .filter(|&i| q.kind[i] == Kind::Piston)
            .map(|i| (i, q.pos[i]))
            .collect()
    };
    // The start → end line runs south, so the stroke is along +x (left-hand normal).
    let (v_max, f, stop) = (w.v_max.unwrap(), w.f.unwrap(), w.stop_time());
    let omega = 0.5 * std::f64::consts::PI * f;
    let mut checked_after_stop = false;
    while s.state().time < 0.6 {
        s.step(0.6);
        let t = s.state().time;
        let exact_d = v_max / omega * (1.0 - (omega * t.min(stop)).cos());
        let exact_v = if t > stop {
            0.0
        } else {
            v_max * (omega * t).sin()
        };
        let q = s.particles();
        for &(i, b) in &base {
            let d = q.pos[i] - b;
            assert!(
                (d.x - exact_d).abs() <= 1e-12 * (1.0 + exact_d),
                "t={t}: {} vs {}",
                d.x,
                exact_d
            );
            assert_eq!((d.y, d.z), (0.0, 0.0));
            assert!(
                (q.vel[i].x - exact_v).abs() <= 1e-12,
                "t={t}: v {} vs {exact_v}",
                q.vel[i].x
            );
        }
        if t > stop {
            checked_after_stop = true;
            assert!(q.vel[base[0].0].norm() == 0.0);
        }
    }
    assert!(checked_after_stop);
    common::assert_losses(&s, 0, "piston motion"); // measured: 0
}

/// The solver's energy ledger closes the budget of a piston pushing water in a tank:
/// E(t) − E(0) = paddle work − dissipation, with E the fluid's kinetic + potential + Tait
/// internal energy plus the internal energy of the dynamic boundary particles (extrapolated
/// walls hold none), and the dissipation viscous plus what density diffusion moves out of the
/// internal energy plus the fluid's pressure work on extrapolated walls. With the paper's
/// model (f64 pairs), the default preset (Fourtakas, extrapolated walls, f32 lanes and f64), and
/// Fourtakas' diffusion with dynamic walls on the f32 lanes and on the f64 pairs. Measured
/// worst residual / paddle work: the paper's model 2.6% (0.075 J of 2.87 J); the default
/// preset 1.8% (11.7% before the ledger counted the walls' work, and the diffusion); Fourtakas
/// with `dynamic_repulsive` walls 0.79% (8.5% before the ledger counted the diffusion). The remainder is
/// energy the budget does not hold: the repulsive force's potential and the dynamic boundary's
/// density floor (ρ ≥ ρ0), which removes energy at every wall contact; it grows after the
/// paddle stops. Bound 5% for both.
#[test]
fn paddle_work_and_dissipation_close_the_energy_budget() {
    let paper = budget_residual(&["solver.preset=debroux2001"]);
    let fourtakas = budget_residual(&[
        "solver.density_diffusion.model=fourtakas",
        "solver.boundary.model=dynamic_repulsive",
    ]);
    let default = budget_residual(&[]);
    let default_f64 = budget_residual(&["solver.pair_precision=f64"]);
    let fourtakas_f64 = budget_residual(&[
        "solver.density_diffusion.model=fourtakas",
        "solver.boundary.model=dynamic_repulsive",
        "solver.pair_precision=f64",
    ]);
    for (name, worst) in [
        ("paper", paper),
        ("default preset (extrapolated walls)", default),
        ("default preset, f64 pairs", default_f64),
        ("fourtakas", fourtakas),
        ("fourtakas, f64 pairs", fourtakas_f64),
    ] {
        assert!(
            worst < 0.05,
            "{name}: budget residual {worst:.3e} of the paddle work"
        );
    }
}

/// Runs the piston tank with the `--set` overrides `sets`; returns the worst budget
/// residual over the run, as a fraction of the paddle work.
fn budget_residual(sets: &[&str]) -> f64 {
    let text = common::tank(
        [1.0, 0.1, 0.4],
        [[0.1, 0.0, 0.0], [1.0, 0.1, 0.2]],
        0.025,
        1.0,
        "[wavemaker]\nstart = [0.05, 0.1]\nend = [0.05, 0.0]\nv_max = 0.4\nf = 2.5\nstop_time = 0.4\ntop = 0.1\n",
    );
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let p = runup_scene::prepare(
        &runup_scene::Source::Text {
            text,
            name: "piston tank".into(),
        },
        &sets,
    )
    .expect("the piston tank is valid");
    let cfg = p.scene.solver.clone();
    let g = cfg.gravity;
    let mut s = Solver::new(&cfg, p.generated);
    let d = s.derived();
    let eos = runup_solver::Tait::new(1000.0, cfg.gamma, d.sound_speed);
    // Extrapolated walls hold no energy: the ledger counts the fluid's work on them.
    let walls_hold = cfg.boundary.model != runup_solver::BoundaryModel::Adami;
    let energy = |s: &Solver| {
        let q = s.particles();
        let (mut fluid, mut solid) = (0.0, 0.0);
        for i in 0..q.len() {
            let e = q.mass[i] * eos.internal_energy(q.rho[i]);
            if q.kind[i] == Kind::Fluid {
                fluid += q.mass[i] * (0.5 * q.vel[i].norm_squared() + g * q.pos[i].z) + e;
            } else if walls_hold {
                solid += e;
            }
        }
        (fluid, solid)
    };
    let (f0, s0) = energy(&s);
    let mut worst: f64 = 0.0;
    while s.state().time < 0.6 {
        s.step(0.6);
        let (f, b) = energy(&s);
        let led = s.state().energy;
        let residual = (f + b - f0 - s0) - (led.paddle_work - led.viscous_dissipation);
        worst = worst.max(residual.abs());
        if s.state().step.is_multiple_of(200) {
            println!(
                "{sets:?} t={:.3} dE_fluid={:.4e} dE_solid={:.4e} W={:.4e} D={:.4e} residual={:.3e}",
                s.state().time,
                f - f0,
                b - s0,
                led.paddle_work,
                led.viscous_dissipation,
                residual
            );
        }
    }
    let led = s.state().energy;
    let worst = worst / led.paddle_work;
    println!(
        "{sets:?}: worst residual / paddle work = {worst:.6e}; W = {:.9e} J, D = {:.9e} J",
        led.paddle_work, led.viscous_dissipation
    );
    assert!(led.paddle_work > 0.0, "the piston pushes the water");
    assert!(led.viscous_dissipation > 0.0);
    common::assert_losses(&s, 0, "piston energy budget"); // measured: 0
    worst
}
