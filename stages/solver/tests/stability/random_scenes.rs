//! A property test over random small 2D scenes (spacing, depth, dam-break fraction, paddle
//! speed within the valid ranges): no NaN, no penetration, energy non-increasing without a
//! wave-maker (and bounded by the paddle's work with one).

use crate::helpers;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use runup_solver::Solver;
use runup_state::Kind;

/// What one random scene measured.
struct Outcome {
    nan: bool,
    /// Most fluid particles found beyond a tank face at once.
    out: usize,
    /// Deepest a fluid particle went beyond a tank face, / dp.
    depth: f64,
    /// Most fluid particles found behind the paddle's face at once.
    behind: usize,
    /// Largest rise of KE + PE above E0 + paddle work, / (M g depth).
    rise: f64,
    lost: u64,
}

/// A 2D tank 1 m long, water `depth` deep over the first `fraction` of it (a dam break when
/// below 1), dp = `dp`; with a paddle (eq. 7, f = 2.5, stopping at 0.4 s, at x = 0.05 m)
/// when `v_paddle` > 0. Runs 800 steps.
fn scene(dp: f64, depth: f64, fraction: f64, v_paddle: f64) -> Outcome {
    let lx = 1.0;
    let x0 = if v_paddle > 0.0 { 0.05 } else { 0.0 };
    let wavemaker = if v_paddle > 0.0 {
        format!(
            "[wavemaker]\nstart = [0.05, 0.1]\nend = [0.05, 0.0]\nv_max = {v_paddle}\nf = 2.5\n\
             stop_time = 0.4\ntop = {depth}\n"
        )
    } else {
        String::new()
    };
    let p = helpers::tank(
        2,
        [lx, 0.1, 3.0 * depth],
        [[0.0, 0.0, 0.0], [x0 + fraction * (lx - x0), 0.1, depth]],
        dp,
        &format!("{wavemaker}[solver.viscosity]\nalpha = 0.02\n"),
    );
    let mut s = Solver::new(&p.scene.solver, p.generated);
    let q = s.particles();
    let mass: f64 = helpers::fluid(q).iter().map(|&i| q.mass[i]).sum();
    let (k0, u0) = helpers::mechanical(q, 9.81);
    let mut o = Outcome {
        nan: false,
        out: 0,
        depth: 0.0,
        behind: 0,
        rise: f64::MIN,
        lost: 0,
    };
    for _ in 0..800 {
        s.step(f64::INFINITY);
        let q = s.particles();
        o.nan |= helpers::any_nan(q);
        let (n, deepest) =
            helpers::outside(q, [Some(0.0), None, Some(0.0)], [Some(lx), None, None]);
        o.out = o.out.max(n);
        o.depth = o.depth.max(deepest / dp);
        let face = (0..q.len())
            .filter(|&i| q.kind[i] == Kind::Piston)
            .map(|i| q.pos[i].x)
            .fold(f64::MIN, f64::max);
        o.behind = o.behind.max(
            helpers::fluid(q)
                .iter()
                .filter(|&&i| q.pos[i].x < face)
                .count(),
        );
        let (k, u) = helpers::mechanical(q, 9.81);
        let work = s.state().energy.paddle_work;
        o.rise = o.rise.max((k + u - k0 - u0 - work) / (mass * 9.81 * depth));
    }
    // measured: 0 in all 10 scenes
    o.lost = crate::common::assert_losses(&s, 0, &format!("random scene dp {dp}, depth {depth}"));
    o
}

/// 10 scenes from seed 7 (the same scenes on every run: determinism, and CI time ~10 s); the
/// long mode draws fresh ones: `RUNUP_PROPTEST_CASES=200 RUNUP_PROPTEST_SEED=fresh` (a seed
/// from the clock, printed so that `RUNUP_PROPTEST_SEED=<seed>` replays it).
fn config() -> Config {
    let var = |k: &str| std::env::var(k).ok().filter(|v| !v.is_empty());
    let cases = var("RUNUP_PROPTEST_CASES").map_or(10, |v| {
        v.parse()
            .unwrap_or_else(|_| panic!("RUNUP_PROPTEST_CASES = {v:?}: give a number of scenes"))
    });
    let seed = match var("RUNUP_PROPTEST_SEED").as_deref() {
        None => 7,
        Some("fresh") => std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(1, |d| d.as_nanos() as u64),
        Some(v) => v
            .parse()
            .unwrap_or_else(|_| panic!("RUNUP_PROPTEST_SEED = {v:?}: give a number, or \"fresh\"")),
    };
    eprintln!("random scenes: {cases} cases from seed {seed} (RUNUP_PROPTEST_SEED={seed} replays)");
    Config {
        cases,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        ..Config::default()
    }
}

proptest! {
    #![proptest_config(config())]

    /// dp in [0.02, 0.04] m, depth in [6 dp, 0.3 m], the water over 25–100% of the tank, and
    /// half the scenes with a paddle of v_max in [0.05, 0.5] m/s (Mach ≤ 0.1 by the default
    /// V = max(v_max, sqrt(2 g depth))). Bounds: no NaN; no particle behind the paddle; none
    /// lost; none as deep beyond a wall's face as a third of a spacing (the first layer of
    /// boundary particles is half a spacing behind it: the default extrapolated walls have no
    /// repulsion: measured up to 0.13 dp past a face in these scenes, 0.28 dp in a shallow dam
    /// break over a quarter of the tank; the paper's walls keep every particle in front of it);
    /// KE + PE − paddle work never above
    /// its start by more than 0.5% of M g depth (measured ≤ 1.2e-3 over these 10 scenes; only
    /// the small initial elastic energy could feed a rise).
    #[test]
    fn random_small_scenes_stay_bounded(
        dp in 0.02f64..0.04,
        depth_frac in 0.0f64..1.0,
        fraction in 0.25f64..1.0,
        paddle in prop_oneof![Just(0.0), 0.05f64..0.5],
    ) {
        let depth = 6.0 * dp + depth_frac * (0.3 - 6.0 * dp);
        let o = scene(dp, depth, fraction, paddle);
        println!(
            "random scene dp {dp:.4}, depth {depth:.3}, fraction {fraction:.2}, paddle \
             {paddle:.3} m/s: beyond a face {} (deepest {:.3} dp), behind the paddle {}, max \
             rise {:+.2e} M g d, lost {}",
            o.out, o.depth, o.behind, o.rise, o.lost
        );
        prop_assert!(!o.nan);
        prop_assert!(o.depth < 1.0 / 3.0, "{} dp beyond a face", o.depth);
        prop_assert_eq!(o.behind, 0);
        prop_assert!(o.rise < 5e-3, "energy rose by {} M g d", o.rise);
    }
}
