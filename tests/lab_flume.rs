//! A user's first flume (issue #27): `configs/flume_beach.toml`, a solitary wave H/d = 0.3
//! breaking on a 1:19.85 beach: with the scene defaults its bore runs up the beach at dp = d/10;
//! with the paper's walls it still carries its bore to the shore.

mod common;

use runup::study::runup::sheet_edge;
use runup_particles::Floor;
use runup_solver::Solver;
use runup_state::Kind;

/// What a run of the flume did by `t_end`.
struct Bore {
    /// Highest elevation the water's edge reached on the beach above the still water [m]: the
    /// bed under the edge of the sheet in touch with it (within 3 dp; the study's rule,
    /// `runup::study::runup::sheet_edge`), sampled every 0.01 s, minus d.
    runup: f64,
    /// The same for the farthest particle in touch with the bed, sheet or not [m] (reported:
    /// on a smooth free-slip bed a lone particle slides up the beach ballistically).
    reach: f64,
    /// Highest the water rose above the still-water level within 0.5 m of the still-water
    /// shoreline or beyond it [m].
    rise: f64,
    /// Largest |ρ/ρ0 − 1| of the fluid over the run.
    density: f64,
    lost: u64,
    fluid: usize,
}

impl Bore {
    /// Density within 5% of ρ0 (the loss budget, 0.5% of the fluid, is asserted by
    /// [`flume`]).
    fn within_budget(&self) {
        assert!(self.density < 0.05, "density deviation {}", self.density);
    }
}

const D: f64 = 0.2;
const TOE: f64 = 2.0;
/// The still-water shoreline: the 1:19.85 beach from x = 2 m reaches z = d at x = 5.97 m.
const SHORE: f64 = TOE + 19.85 * D;
/// Synolakis (1987, J. Fluid Mech. 185, breaking waves on 1:19.85, fitted to his laboratory
/// runups): R/d = 1.109 (H/d)^0.582 for H/d = 0.3.
fn breaking_law() -> f64 {
    1.109 * 0.3f64.powf(0.582)
}

/// The flume at spacing `dp` to `t_end` with `preset` and `extra` scene lines.
fn flume(preset: &str, extra: &str, dp: f64, t_end: f64) -> Bore {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/flume_beach.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let text = text
        .replace(
            "[particles]",
            &format!("[solver]\npreset = \"{preset}\"\n{extra}\n[particles]"),
        )
        .replace("fluid_spacing = 0.02", &format!("fluid_spacing = {dp}"));
    let p = common::scene(&text);
    let floor = Floor::new(&p.scene.particles.tank.as_ref().unwrap().floor);
    let mut s = Solver::new(&p.scene.solver, p.generated);
    let fluid = s.particles().count(Kind::Fluid);
    let (mut reach, mut density, mut rise) = (f64::NEG_INFINITY, 0.0f64, 0.0f64);
    let mut runup = f64::NEG_INFINITY;
    let mut next = 0.0;
    while s.state().time < t_end {
        s.step(t_end);
        let q = s.particles();
        let fl = || (0..q.len()).filter(|&i| q.kind[i] == Kind::Fluid);
        for i in fl() {
            assert!(
                q.pos[i].iter().all(|c| c.is_finite()) && q.rho[i].is_finite(),
                "{preset}: a non-finite particle at t = {}",
                s.state().time
            );
            density = density.max((q.rho[i] / 1000.0 - 1.0).abs());
            let bed = floor.at(q.pos[i].x);
            if q.pos[i].x > TOE && q.pos[i].z - bed < 3.0 * dp {
                reach = reach.max(bed - D);
            }
            if q.pos[i].x > SHORE - 0.5 {
                rise = rise.max(q.pos[i].z - D);
            }
        }
        if s.state().time >= next {
            next += 0.01;
            let at = fl().map(|i| (q.pos[i].x, q.pos[i].z));
            if let Some(x) = sheet_edge(at, &floor, TOE, 3.0 * dp, dp) {
                runup = runup.max(floor.at(x) - D);
            }
        }
    }
    let b = Bore {
        runup,
        reach,
        rise,
        density,
        // The budget: 0.5% of the fluid (a breaking jet may throw a few particles over the
        // tank); measured: 0, with both presets.
        lost: common::assert_losses(&s, fluid as u64 / 200, "lab flume"),
        fluid,
    };
    println!(
        "flume, preset {preset}, dp {dp}: {} fluid, t = {t_end} s: water at the shoreline rose \
         {:.4} m ({:.3} d); runup R/d = {:.3} (farthest particle on the bed {:.3}; breaking law \
         {:.3}), max |ρ/ρ0 − 1| = {:.3}, lost {}",
        b.fluid,
        b.rise,
        b.rise / D,
        b.runup / D,
        b.reach / D,
        breaking_law(),
        b.density,
        b.lost
    );
    b
}

/// With the scene defaults (a fitted bed, extrapolated free-slip walls) at d/10, the shipped
/// spacing, the bore crosses the flume and its sheet runs up the beach past the still-water
/// shoreline: R/d > 0.1 (measured 0.233; Synolakis' breaking law, fitted to his laboratory
/// runups, gives 1.109 (H/d)^0.582 = 0.550; at d/10, H = 3 dp, the sheet breaks up short of it;
/// d/20 and d/40 give 0.49 and 0.65, docs/accuracy.md, Laboratory validation). Particle-loss budget: 0.5% of the fluid (a breaking jet may
/// throw a few particles over the tank); density within 5% of ρ0 (Mach 0.1 keeps it near
/// 2%; the flume reached 11%); nothing non-finite.
#[test]
fn the_default_bore_runs_up_the_beach() {
    let b = flume("default", "", 0.02, 8.0);
    assert!(b.runup > 0.1 * D, "R/d = {:.3}", b.runup / D);
    b.within_budget();
}

/// With the paper's walls (`dynamic_repulsive`, as viscous as the fluid) and the other
/// defaults the bore still crosses the flume and reaches the shore: the water at the
/// still-water shoreline rises by more than 0.1 d (measured 0.17 d at t ≈ 6 s; the issue's
/// flume, without density diffusion, jammed as a static step ~1 m past the paddle). The same
/// budget as above.
#[test]
fn with_the_papers_walls_the_bore_reaches_the_shore() {
    let walls = "[solver.boundary]\nmodel = \"dynamic_repulsive\"\n";
    let b = flume("default", walls, 0.02, 8.0);
    assert!(
        b.rise > 0.1 * D,
        "the bore stalled: the shore rose {} m",
        b.rise
    );
    b.within_budget();
}

/// `check` and `run` warn when a solitary wave has fewer than 3 particles over its height
/// (the flume at dp = 2 cm has 3: no warning; at 4 cm, 1.5: the warning names the key and the
/// spacing that gives 3).
#[test]
fn a_wave_under_three_spacings_high_is_warned_of() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/flume_beach.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let warned = |dp: f64| {
        common::scene(&text.replace("fluid_spacing = 0.02", &format!("fluid_spacing = {dp}")))
            .warnings
            .into_iter()
            .filter(|w| w.contains("wavemaker.height"))
            .collect::<Vec<_>>()
    };
    assert!(warned(0.02).is_empty());
    let w = warned(0.04);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].contains("1.5 fluid spacings") && w[0].contains("particles.fluid_spacing ≤ 0.0200")
    );
}
