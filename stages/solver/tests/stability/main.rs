//! Hard cases stay numerically stable (issue #7): small but genuinely hard scenes, each run
//! long enough to show its failure mode, each asserting measured bounds. The bounds, what was
//! measured and why each bound is what it is are written next to each test. The table of cases
//! × bounds × measured values is docs/stability.md.
//!
//! Run with `cargo test --release -p runup-solver --test stability -- --nocapture` to see the measurements.

use runup_testkit as common;

mod helpers;

mod coast_walls;
mod escape;
mod impact;
mod lab;
mod paddle;
mod patch;
mod precision;
mod random_scenes;
mod runup;
mod still_water;
mod tensile;
mod terrain;
