//! Case 5: thin runup — a solitary wave running up a dry 1:20 beach to a film of one or two
//! particles.

use crate::helpers;
use runup_solver::Solver;
use runup_state::{Kind, Vec3};

/// What one runup measured.
pub struct Runup {
    /// Largest upward speed of any fluid particle over the run [m/s], away from the paddle
    /// (x > 0.3 m).
    pub w_max: f64,
    /// The same next to the paddle (x ≤ 0.3 m).
    pub w_paddle: f64,
    /// Largest fluid speed over the run [m/s].
    pub v_max: f64,
    /// Largest |ρ/ρ0 − 1| over the run.
    pub density: f64,
    /// Most fluid particles found below the beach at once.
    pub below: usize,
    /// Highest fluid particle beyond the initial waterline over the run, above still water \[m\].
    pub runup: f64,
    /// Farthest the front (the largest x of the fluid) advanced beyond the initial waterline,
    /// in dp.
    pub advance: f64,
    /// Particles lost.
    pub lost: u64,
}

/// Still-water depth d, wave height H (Goring's piston), beach slope 1:20 from the toe.
const D: f64 = 0.1;
const H: f64 = 0.02;
const TOE: f64 = 0.4;

fn beach(x: f64) -> f64 {
    (x - TOE).max(0.0) / 20.0
}

/// How one runup is set up besides its boundary model.
#[derive(Clone, Copy)]
pub struct Setup {
    /// dp = d / `per_depth`.
    pub per_depth: f64,
    /// Boundary spacing over dp (1: the tank's default).
    pub boundary_over_dp: f64,
    /// `[solver.settle] time` \[s\], if any.
    pub settle: Option<f64>,
    /// The repulsion radius r0 over dp (`None`: the default, 0.75 max(dp, bs)).
    pub repulsion_over_dp: Option<f64>,
}

/// The set-up of the bounded runs: dp = d/8, boundary spacing dp, no settling.
pub const PLAIN: Setup = Setup {
    per_depth: 8.0,
    boundary_over_dp: 1.0,
    settle: None,
    repulsion_over_dp: None,
};

/// A 2D flume 3.6 m long, d = 0.1 m, dp = d/8 (`setup`), the paddle at x = 0.1 m, the beach
/// from x = 0.4 m (the shoreline at 2.4 m, the beach 0.16 m high at the end wall), run to
/// `t_end`.
pub fn run(model: &str, t_end: f64, setup: Setup) -> Runup {
    let dp = D / setup.per_depth;
    let lx = 3.6;
    let settle = setup
        .settle
        .map_or(String::new(), |t| format!("[solver.settle]\ntime = {t}\n"));
    let mut p = helpers::tank_with(
        2,
        [lx, 0.1, 0.3],
        [[0.0, 0.0, 0.0], [lx, 0.1, D]],
        dp,
        &format!(
            "boundary_spacing = {}\n{}",
            setup.boundary_over_dp * dp,
            setup
                .repulsion_over_dp
                .map_or(String::new(), |r| format!("repulsion_radius = {}", r * dp))
        ),
        &format!(
            "[wavemaker]\nmotion = \"solitary\"\nstart = [0.1, 0.1]\nend = [0.1, 0.0]\n\
             height = {H}\ntop = 0.1\n[solver]\npreset = \"debroux2001\"\n\
             [solver.viscosity]\nalpha = 0.02\n\
             [solver.boundary]\nmodel = \"{model}\"\n{settle}"
        ),
    );
    let g = &mut p.generated;
    let (bs, r0) = (g.boundary_spacing, g.repulsion_radius);
    let q = &mut g.particles;
    // The beach: boundary particles every bs along x under z = (x − toe)/20, three layers
    // deep (the kernel support 2h = 2.6 dp), above the tank's floor; fluid closer than r0
    // above the beach, or under it, removed.
    let keep: Vec<bool> = (0..q.len())
        .map(|i| q.kind[i] != Kind::Fluid || q.pos[i].z > beach(q.pos[i].x) + r0)
        .collect();
    q.retain(|i| keep[i]);
    let mut x = TOE + 0.5 * bs;
    while x < lx {
        for l in 0..3 {
            let z = beach(x) - (l as f64 + 0.5) * bs;
            if z > 0.0 {
                q.push(
                    Kind::Boundary,
                    Vec3::new(x, 0.0, z),
                    Vec3::zeros(),
                    1000.0,
                    1000.0 * bs * bs,
                );
            }
        }
        x += bs;
    }
    let mut s = Solver::new(&p.scene.solver, p.generated);
    let mut r = Runup {
        w_max: 0.0,
        w_paddle: 0.0,
        v_max: 0.0,
        density: 0.0,
        below: 0,
        runup: f64::MIN,
        advance: 0.0,
        lost: 0,
    };
    // The shoreline of the water as the run starts (after the settling run, if any).
    let shore = {
        let q = s.particles();
        helpers::fluid(q)
            .iter()
            .map(|&i| q.pos[i].x)
            .fold(0.0, f64::max)
    };
    helpers::run_to(&mut s, t_end, |s| {
        let q = s.particles();
        let f = helpers::fluid(q);
        for &i in &f {
            let w = if q.pos[i].x > 0.3 {
                &mut r.w_max
            } else {
                &mut r.w_paddle
            };
            *w = w.max(q.vel[i].z);
        }
        r.v_max = r.v_max.max(helpers::max_speed(q));
        r.density = r.density.max(helpers::density_dev(q, 1000.0));
        r.below = r.below.max(
            f.iter()
                .filter(|&&i| q.pos[i].z < beach(q.pos[i].x))
                .count(),
        );
        let front = f.iter().map(|&i| q.pos[i].x).fold(0.0, f64::max);
        r.advance = r.advance.max((front - shore) / dp);
        r.runup = f
            .iter()
            .filter(|&&i| q.pos[i].x > shore)
            .map(|&i| q.pos[i].z - D)
            .fold(r.runup, f64::max);
    });
    assert!(!helpers::any_nan(s.particles()), "{model}: NaN");
    r.lost = crate::common::assert_losses(&s, 0, &format!("runup {model}")); // measured: 0
    println!(
        "runup {model} to t = {t_end} s: {} steps, max upward speed {:.3} m/s ({:.2} sqrt(gd)), \
         at the paddle {:.3} m/s, \
         max speed {:.3} m/s, max |ρ/ρ0−1| {:.3}, below the beach {}, front advanced {:.1} dp, runup {:.4} m = \
         {:.3} d (Synolakis's non-breaking {:.3} d), lost {}",
        s.state().step,
        r.w_max,
        r.w_max / (9.81 * D).sqrt(),
        r.w_paddle,
        r.v_max,
        r.density,
        r.below,
        r.advance,
        r.runup,
        r.runup / D,
        2.831 * 20f64.sqrt() * (H / D).powf(1.25),
        r.lost
    );
    r
}

/// Bounds, for each boundary model, run to 4.5 s (the front's farthest reach is at ≈ 4 s):
/// H/d = 0.2, so the wave breaks on the 1:20 slope (Synolakis's breaking limit there is
/// H/d ≈ 0.03) and reaches the initial waterline, where the water is one particle deep, as a
/// bore running into a film of one or two particles:
/// - no particle away from the paddle (x > 0.3 m) moves upward faster than sqrt(g d) = 0.99
///   m/s, the shallow-water celerity: a breaking bore's particles rise at a fraction of it
///   (measured ≤ 0.34 sqrt(gd)); a particle blown off the wet/dry front would exceed it;
///   none faster than 2 sqrt(g(d + H)) = 2.2 m/s (Ritter's tip speed);
/// - max |ρ/ρ0 − 1| below 5% (no impact: the static ~1% plus the bore; measured 2.9%);
/// - no fluid particle below the beach, none lost;
/// - the front advances more than 10 dp beyond the initial waterline (it runs up; measured
///   ≈ 24 dp).
///
/// Found by this case: (1) the runup height, 0.19 d above still water at dp = d/8, is far
/// below Synolakis's 1.69 d for a non-breaking wave (the formula does not hold for this
/// breaking wave, and one-particle films are under-resolved: a convergence study is open
/// work); (2) next to the paddle a particle rises at 0.54 m/s at t ≈ 0.4 s while the paddle
/// moves at 2 mm/s (reported as `w_paddle`; the lattice settling, which a settling run
/// removes: see the next test); (3) Monaghan's repulsive-only walls do not hold this scene as
/// generated (17 particles below the beach, one thrown up at 1.73 m/s, the front stalled at
/// 0.7 dp): `thin_runup_with_repulsive_walls` below gives the set-up that holds it.
#[test]
fn a_solitary_wave_runs_up_a_dry_beach_without_launching_particles() {
    for model in ["dynamic_repulsive", "dynamic"] {
        check(model, PLAIN, true);
    }
}

/// The default walls after a damped settling run of 0.3 s (`[solver.settle]`): every bound
/// above holds, and the particle rising next to the paddle at start-up (0.54 m/s unsettled,
/// found (2) above) rises at most 0.2 m/s: that was the lattice settling against the
/// piston's face and the beach, not the piston (measured 0.078 m/s; away from the paddle
/// ≤ 0.265 m/s, density 1.3%, front +21.3 dp, runup 0.166 d).
#[test]
fn settling_removes_the_paddle_start_up_in_the_thin_runup() {
    let setup = Setup {
        settle: Some(0.3),
        ..PLAIN
    };
    let r = check("dynamic_repulsive", setup, true);
    assert!(r.w_paddle < 0.2, "next to the paddle {} m/s", r.w_paddle);
}

/// Repulsive-only walls hold every bound above when set up for it (measured: rises
/// ≤ 0.305 m/s, density 2.5%, 0 below, none lost, front +18.1 dp; the front is chaotic:
/// with r0 typed as 0.01875 m it went +25.6 dp, at r0 = 1.75 dp +24.3 dp). Each of the three
/// settings is needed:
/// - boundary particles dp/2 apart (Monaghan's spacing): at dp the fluid slips between
///   them at the beach's toe, 17 particles below the beach;
/// - a damped settling run of 0.3 s (`[solver.settle]`, κ = 33/s) before the paddle starts:
///   the lattice starts r0 to r0 + dp off the beach and the walls give no pressure, so without
///   it the water falls onto Monaghan's force and rebounds, throwing a particle up at
///   1.99 m/s (2.0 sqrt(gd)) at t ≈ 0.06 s;
/// - a repulsion radius r0 = 1.5 dp (the default is 0.75 max(dp, bs)): with the default the
///   film left on the beach rests in the wells between boundary particles and the front never
///   advances (0.0 dp; 0.1–9.1 dp at r0 = 1.25 dp). At 1.5 dp a fluid particle feels about
///   six boundary particles of a row and the wall's potential is smooth along it.
#[test]
fn thin_runup_with_repulsive_walls() {
    check("repulsive", REPULSIVE_SET_UP, true);
}

/// The repulsive-only walls' set-up for the thin runup (see above).
const REPULSIVE_SET_UP: Setup = Setup {
    per_depth: 8.0,
    boundary_over_dp: 0.5,
    settle: Some(0.3),
    repulsion_over_dp: Some(1.5),
};

/// The bounds above (the front's advance only with `front`); returns the measurements.
fn check(model: &str, setup: Setup, front: bool) -> Runup {
    let r = run(model, 4.5, setup);
    let c = (9.81 * D).sqrt();
    assert!(r.w_max < c, "{model}: a particle rose at {} m/s", r.w_max);
    assert!(
        r.v_max < 2.0 * (9.81 * (D + H)).sqrt(),
        "{model}: {} m/s",
        r.v_max
    );
    assert!(r.density < 0.05, "{model}: density deviation {}", r.density);
    assert_eq!(r.below, 0, "{model}: below the beach");
    assert!(
        !front || r.advance > 10.0,
        "{model}: the front advanced {} dp",
        r.advance
    );
    r
}
