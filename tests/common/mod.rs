//! Helpers shared by the end-to-end tests.
#![allow(dead_code)]

use runup::scene::{prepare, Prepared, Source};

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
