//! Helpers shared by runup's tests (the binary's in `tests/`, the solver's in
//! `stages/solver/tests/`): scene texts and the published figures they are checked against.

use runup_scene::{prepare, Prepared, Source};

/// Prepares a scene from TOML text.
pub fn scene(text: &str) -> Prepared {
    prepare(
        &Source::Text {
            text: text.to_string(),
            name: "test scene".into(),
        },
        &[],
    )
    .expect("test scene is valid")
}

/// Prepares a scene from TOML text with the paper's model (`solver.preset = "debroux2001"`:
/// no density diffusion or viscosity added), for tests that measure an effect against it.
pub fn paper_scene(text: &str) -> Prepared {
    prepare(
        &Source::Text {
            text: text.to_string(),
            name: "test scene".into(),
        },
        &["solver.preset=debroux2001".to_string()],
    )
    .expect("test scene is valid")
}

/// A rectangular tank with one water block.
pub fn tank(size: [f64; 3], water: [[f64; 3]; 2], dp: f64, end_time: f64, extra: &str) -> String {
    format!(
        r#"
[run]
end_time = {end_time}
diagnostics_interval = {di}
frame_interval = 0.0

[particles]
setup = "tank"
fluid_spacing = {dp}

[particles.tank]
size = [{}, {}, {}]
fluid = [ {{ min = [{}, {}, {}], max = [{}, {}, {}] }} ]

{extra}
"#,
        size[0],
        size[1],
        size[2],
        water[0][0],
        water[0][1],
        water[0][2],
        water[1][0],
        water[1][1],
        water[1][2],
        di = end_time / 50.0
    )
}

/// Martin & Moyce (1952), Fig. 3, n² = 2 (column height 2a), a = 2.25 in: surge front
/// (T = t·sqrt(2g/a), Z = x/a), digitised by the PySPH authors (pypr/pysph,
/// `pysph/examples/db_exp_data.py`, BSD-3), as in
/// `../shared/data/dam_break/martin_moyce_1952_a225in.txt`; the points before the front
/// reaches x = 5a.
pub const MARTIN_MOYCE: [(f64, f64); 6] = [
    (0.832, 1.217),
    (1.219, 1.474),
    (1.997, 2.292),
    (2.547, 2.995),
    (3.345, 4.134),
    (4.034, 4.944),
];
