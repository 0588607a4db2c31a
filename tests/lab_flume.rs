//! A user's first flume (issue #27): `configs/flume_beach.toml`, a solitary wave H/d = 0.3
//! breaking on a 1:19.85 beach at dp = d/10, must run up as far as Synolakis' breaking law
//! with the scene defaults, and still carry its bore to the shore with the paper's walls.

mod common;

use runup_particles::Floor;
use runup_solver::Solver;
use runup_state::Kind;

/// What a run of the flume did by `t_end`.
struct Bore {
    /// Highest elevation the water's edge reached on the beach above the still water [m]: the
    /// largest bed height under any fluid particle within 2 dp of the bed (in touch with it,
    /// not spray), minus d.
    runup: f64,
    /// Highest the water rose above the still-water level within 0.5 m of the still-water
    /// shoreline or beyond it [m].
    rise: f64,
    /// Largest |ρ/ρ0 − 1| of the fluid over the run.
    density: f64,
    lost: u64,
    fluid: usize,
}

impl Bore {
    /// Particle-loss budget 0.5% of the fluid (a breaking jet may throw a few particles over
    /// the tank); density within 5% of ρ0.
    fn within_budget(&self) {
        assert!(self.density < 0.05, "density deviation {}", self.density);
        assert!(
            (self.lost as f64) <= 0.005 * self.fluid as f64,
            "{} of {} particles lost",
            self.lost,
            self.fluid
        );
    }
}

const D: f64 = 0.2;
/// The still-water shoreline: the 1:19.85 beach from x = 2 m reaches z = d at x = 5.97 m.
const SHORE: f64 = 2.0 + 19.85 * D;

fn flume(preset: &str, extra: &str, t_end: f64) -> Bore {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/flume_beach.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let text = text.replace(
        "[particles]",
        &format!("[solver]\npreset = \"{preset}\"\n{extra}\n[particles]"),
    );
    let p = common::scene(&text);
    let dp = p.generated.fluid_spacing;
    let floor = Floor::new(&p.scene.particles.tank.as_ref().unwrap().floor);
    let mut s = Solver::new(&p.scene.solver, p.generated);
    let fluid = s.particles().count(Kind::Fluid);
    let (mut runup, mut density, mut rise): (f64, f64, f64) = (f64::NEG_INFINITY, 0.0, 0.0);
    while s.state().time < t_end {
        s.step(t_end);
        let q = s.particles();
        for i in 0..q.len() {
            if q.kind[i] != Kind::Fluid {
                continue;
            }
            assert!(
                q.pos[i].iter().all(|c| c.is_finite()) && q.rho[i].is_finite(),
                "{preset}: a non-finite particle at t = {}",
                s.state().time
            );
            density = density.max((q.rho[i] / 1000.0 - 1.0).abs());
            let bed = floor.at(q.pos[i].x);
            if q.pos[i].x > 2.0 && q.pos[i].z - bed < 2.0 * dp {
                runup = runup.max(bed - D);
            }
            if q.pos[i].x > SHORE - 0.5 {
                rise = rise.max(q.pos[i].z - D);
            }
        }
    }
    let b = Bore {
        runup,
        rise,
        density,
        lost: s.state().lost,
        fluid,
    };
    println!(
        "flume, preset {preset}: {} fluid, t = {t_end} s: water at the shoreline rose {:.4} m \
         ({:.3} d); runup R = {:.4} m (R/d = {:.3}), max |ρ/ρ0 − 1| = {:.3}, lost {}",
        b.fluid,
        b.rise,
        b.rise / D,
        b.runup,
        b.runup / D,
        b.density,
        b.lost
    );
    b
}

/// With the scene defaults (extrapolated, free-slip walls: `solver.boundary.model = "adami"`,
/// `solver.viscosity.boundary_factor = 0`) the bore runs up the beach as far as Synolakis'
/// (1987, J. Fluid Mech. 185, eq. for breaking waves on 1:19.85, fitted to his laboratory
/// runups) R/d = 1.109 (H/d)^0.582 = 0.550 for H/d = 0.3: within 15% (measured R/d = 0.553,
/// +0.5%, at d/10). Particle-loss budget: 0.5% of the fluid (a breaking jet may throw a few
/// particles over the tank); density within 5% of ρ0 (Mach 0.1 keeps it near 1%; the issue's
/// flume reached 11%); nothing non-finite.
#[test]
fn the_default_bore_runs_up_as_far_as_synolakis_law() {
    let b = flume("default", "", 8.0);
    let law = 1.109 * 0.3f64.powf(0.582);
    assert!(
        (b.runup / D / law - 1.0).abs() < 0.15,
        "R/d = {:.3} against the breaking law's {law:.3}",
        b.runup / D
    );
    b.within_budget();
}

/// With the paper's walls (`dynamic_repulsive`, as viscous as the fluid) and the other
/// defaults the bore still crosses the flume and reaches the shore: the water at the
/// still-water shoreline rises by more than 0.1 d (measured 0.17 d at t ≈ 6 s; the issue's
/// flume, without density diffusion, jammed as a static step ~1 m past the paddle). Its edge
/// stops 0.12 m short of the shoreline (R/d −0.03, reported, not bounded): those walls keep
/// the water about h off the bed. The same budget as above.
#[test]
fn with_the_papers_walls_the_bore_reaches_the_shore() {
    let walls = "[solver.boundary]\nmodel = \"dynamic_repulsive\"\n";
    let b = flume("default", walls, 8.0);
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
