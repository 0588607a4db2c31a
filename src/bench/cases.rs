//! The benchmark cases: each a scene as text plus what it stands for.

use anyhow::{Context, Result};
use runup_scene as scene;

/// One benchmark case: a scene as text plus what it stands for. Adding a case is one entry
/// of [`CASES`].
pub struct Case {
    /// Name given to `--case`.
    pub name: &'static str,
    /// One line on what it is and why it is here.
    pub about: &'static str,
    /// The scene text (TOML). Its spacing sets the default size.
    pub scene: fn() -> String,
    /// `--set` overrides applied to the text (as `runup run --set`).
    pub sets: &'static [&'static str],
}

/// The paper's stated values, which the coast scenes name relative to their file: the copy
/// built into the binary (a case's text has no folder to be relative to).
const REFERENCE: &str = "diagnostics.reference=builtin:records/debroux2001_fig4_5.csv";

/// SPHERIC benchmark 2's tank and column (Kleefsman et al. 2005, without the obstacle):
/// tank 3.22 × 1.0 × 1.0 m, water 1.228 × 1.0 × 0.55 m; dp = 18.8 mm gives ≈ 10⁵ fluid.
fn dam_break(h_over_dp: f64) -> String {
    format!(
        r#"
[run]
end_time = 1.0
frame_interval = 0.0

[particles]
setup = "tank"
fluid_spacing = 0.0188

[particles.tank]
size = [3.22, 1.0, 1.0]
fluid = [ {{ min = [0.0, 0.0, 0.0], max = [1.228, 1.0, 0.55] }} ]

[solver]
h_over_dp = {h_over_dp}

[solver.viscosity]
alpha = 0.02
"#
    )
}

/// Still water 0.5 m deep in a 1 × 1 × 0.6 m tank; dp = 17 mm gives ≈ 10⁵ fluid.
fn still_water() -> String {
    r#"
[run]
end_time = 1.0
frame_interval = 0.0

[particles]
setup = "tank"
fluid_spacing = 0.017

[particles.tank]
size = [1.0, 1.0, 0.6]
fluid = [ { min = [0.0, 0.0, 0.0], max = [1.0, 1.0, 0.5] } ]

[solver.viscosity]
alpha = 0.1
"#
    .to_string()
}

/// The benchmark cases, in the order `runup bench` runs them when no `--case` is given (all but
/// the `effect_*` cases — `dam_break_h13` with one effect switched on —, `lean_lists_off`, and the
/// `idle_boundary_*` cases — still water in taller and taller tanks, whose walls above the
/// water are idle boundary particles — which run by name, see `tools/bench_effects.sh`).
pub const CASES: &[Case] = &[
    Case {
        name: "dam_break_h13",
        about:
            "3D dam break (SPHERIC test 2 tank, no obstacle), h = 1.3 dp, ~1e5 fluid, at release",
        scene: || dam_break(1.3),
        sets: &[],
    },
    Case {
        name: "dam_break_h2",
        about: "the same dam break at h = 2 dp (~240 neighbours, DualSPHysics' usual setting)",
        scene: || dam_break(2.0),
        sets: &[],
    },
    Case {
        name: "coast",
        about: "the built-in default scene (synthetic coast, piston), as written: ~3.9e4 fluid",
        scene: || scene::DEFAULT_SCENE.to_string(),
        sets: &["dem.path=builtin:coast_default.asc", REFERENCE],
    },
    Case {
        name: "paper",
        about: "configs/debroux2001.toml with the f64 pair passes: the paper's scene at 13 m (~1.5e5 fluid, 5.6e5 boundary)",
        scene: || include_str!("../../configs/debroux2001.toml").to_string(),
        sets: &[
            "dem.path=builtin:coast_default.asc",
            REFERENCE,
            "solver.pair_precision=f64",
        ],
    },
    Case {
        name: "still_water",
        about: "still water 0.5 m deep in a 1 m square tank, ~1e5 fluid",
        scene: still_water,
        sets: &[],
    },
    Case {
        name: "effect_wendland",
        about: "dam_break_h13 with kernel = wendland_c2",
        scene: || dam_break(1.3),
        sets: &["solver.kernel=wendland_c2"],
    },
    Case {
        name: "effect_artificial",
        about: "dam_break_h13 with artificial viscosity (α = 0.02)",
        scene: || dam_break(1.3),
        sets: &[
            "solver.viscosity.model=artificial",
            "solver.viscosity.alpha=0.02",
        ],
    },
    Case {
        name: "effect_laminar",
        about: "dam_break_h13 with laminar viscosity",
        scene: || dam_break(1.3),
        sets: &["solver.viscosity.model=laminar"],
    },
    Case {
        name: "effect_molteni",
        about: "dam_break_h13 with Molteni δ-SPH (δ = 0.1)",
        scene: || dam_break(1.3),
        sets: &["solver.density_diffusion.model=molteni"],
    },
    Case {
        name: "effect_fourtakas",
        about: "dam_break_h13 with Fourtakas density diffusion",
        scene: || dam_break(1.3),
        sets: &["solver.density_diffusion.model=fourtakas"],
    },
    Case {
        name: "effect_xsph",
        about: "dam_break_h13 with XSPH (ε = 0.5)",
        scene: || dam_break(1.3),
        sets: &["solver.xsph.epsilon=0.5"],
    },
    Case {
        name: "effect_shifting",
        about: "dam_break_h13 with particle shifting (A = 2)",
        scene: || dam_break(1.3),
        sets: &["solver.shifting.coefficient=2.0"],
    },
    Case {
        name: "effect_shifting_sun",
        about: "dam_break_h13 with δ+-SPH's particle shifting (form = sun)",
        scene: || dam_break(1.3),
        sets: &["solver.shifting.form=sun"],
    },
    Case {
        name: "effect_tensile",
        about: "dam_break_h13 with the δ+-SPH tensile instability control",
        scene: || dam_break(1.3),
        sets: &["solver.tensile_control.surface_threshold=2.9"],
    },
    Case {
        name: "effect_dynamic",
        about: "dam_break_h13 with dynamic boundaries only (no repulsion)",
        scene: || dam_break(1.3),
        sets: &["solver.boundary.model=dynamic"],
    },
    Case {
        name: "effect_repulsive",
        about: "dam_break_h13 with Monaghan repulsive boundaries only",
        scene: || dam_break(1.3),
        sets: &["solver.boundary.model=repulsive"],
    },
    Case {
        name: "effect_symplectic",
        about: "dam_break_h13 with the symplectic integrator (two evaluations a step)",
        scene: || dam_break(1.3),
        sets: &["solver.integrator=symplectic"],
    },
    Case {
        name: "lean_lists_off",
        about: "dam_break_h13 with solver.neighbour_lists = false (neighbours found twice, \
                ~900 B less per fluid particle)",
        scene: || dam_break(1.3),
        sets: &["solver.neighbour_lists=false"],
    },
    Case {
        name: "f32_dam_break_h13",
        about: "dam_break_h13 with solver.pair_precision = f32 (sixteen pairs at a time, no lists)",
        scene: || dam_break(1.3),
        sets: &["solver.pair_precision=f32"],
    },
    Case {
        name: "f32_dam_break_h2",
        about: "dam_break_h2 with solver.pair_precision = f32",
        scene: || dam_break(2.0),
        sets: &["solver.pair_precision=f32"],
    },
    Case {
        name: "f32_paper",
        about: "configs/debroux2001.toml as written (solver.pair_precision = f32)",
        scene: || include_str!("../../configs/debroux2001.toml").to_string(),
        sets: &[
            "dem.path=builtin:coast_default.asc",
            REFERENCE,
            "solver.pair_precision=f32",
        ],
    },
    Case {
        name: "idle_boundary_x1",
        about: "still_water in a tank 0.6 m tall: the walls above the water are idle boundary",
        scene: still_water,
        sets: &["particles.tank.size=[1.0, 1.0, 0.6]"],
    },
    Case {
        name: "idle_boundary_x4",
        about: "still_water in a tank 2.4 m tall: the walls above the water are idle boundary",
        scene: still_water,
        sets: &["particles.tank.size=[1.0, 1.0, 2.4]"],
    },
    Case {
        name: "idle_boundary_x8",
        about: "still_water in a tank 4.8 m tall: the walls above the water are idle boundary",
        scene: still_water,
        sets: &["particles.tank.size=[1.0, 1.0, 4.8]"],
    },
];

/// Finds a case by name.
pub fn case(name: &str) -> Result<&'static Case> {
    CASES.iter().find(|c| c.name == name).with_context(|| {
        let names: Vec<&str> = CASES.iter().map(|c| c.name).collect();
        format!(
            "--case {name}: no such benchmark case; the cases are {} (see runup bench --list)",
            names.join(", ")
        )
    })
}
