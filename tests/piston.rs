//! The wave-maker follows eq. (7) exactly and is at rest after its stop time.

mod common;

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
    let omega = 0.5 * std::f64::consts::PI * w.f;
    let mut checked_after_stop = false;
    while s.state().time < 0.6 {
        s.step(0.6);
        let t = s.state().time;
        let exact_d = w.v_max / omega * (1.0 - (omega * t.min(w.stop_time)).cos());
        let exact_v = if t > w.stop_time {
            0.0
        } else {
            w.v_max * (omega * t).sin()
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
        if t > w.stop_time {
            checked_after_stop = true;
            assert!(q.vel[base[0].0].norm() == 0.0);
        }
    }
    assert!(checked_after_stop);
}
