//! Wave-maker motion laws (`wavemaker.motion`): the paper's sinusoidal piston, a piston driven
//! by a displacement time series, Goring's solitary-wave piston, a flap and a piston driven by
//! an elevation record ([`crate::Elevation`]).
//!
//! A [`Motion`] is a pure function of time. [`Motion::pose`] gives, for one instant, the rigid
//! motion that takes each paddle particle from its rest (generated) position to its position
//! and velocity; [`Motion::displacement`] and [`Motion::velocity`] are the scalars along the
//! stroke normal reported in the diagnostics (for a flap: those of the paddle's top).
//! Every law is frozen at its `stop_time` (position held, velocity zero after it).
//!
//! Split by concept: `motion` the [`Motion`] and its laws, `series` the displacement series,
//! `solitary` Goring's solitary-wave piston, `flap` the flap, `validation` the checks of the
//! section's motion keys.

mod flap;
mod motion;
mod series;
mod solitary;
mod validation;

#[cfg(test)]
mod tests;

pub use flap::Flap;
pub use motion::{Law, Motion, Pose};
pub use series::Series;
pub use solitary::Solitary;
pub(crate) use validation::validate;

use runup_state::Vec3;
use serde::{Deserialize, Serialize};

/// Scene key `wavemaker.motion`: which law moves the paddle.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MotionKind {
    /// Eq. (7): a piston with v = v_max·sin(π f t / 2) (keys `v_max`, `f`). The default.
    #[default]
    Sinusoidal,
    /// A piston following a displacement time series from a file (key `series`).
    Series,
    /// Goring's piston for a solitary wave (keys `height`, `depth`).
    Solitary,
    /// A flap rotating about a hinge, θ = θ_max sin(2πt/T) (keys `amplitude`, `period`,
    /// `hinge_depth`).
    Flap,
    /// A piston driven by a record of the free-surface elevation at the paddle (keys `series`,
    /// `transfer`, `depth`).
    Elevation,
}

impl MotionKind {
    /// The scene name of the motion.
    pub fn name(self) -> &'static str {
        match self {
            MotionKind::Sinusoidal => "sinusoidal",
            MotionKind::Series => "series",
            MotionKind::Solitary => "solitary",
            MotionKind::Flap => "flap",
            MotionKind::Elevation => "elevation",
        }
    }
}

/// Errors from building a wave-maker motion: unreadable or malformed series files, and
/// parameters that only the paddle's place can check (the depth).
#[derive(Debug, thiserror::Error)]
pub enum WavemakerError {
    /// The series file cannot be read.
    #[error("{file}: cannot read the wave-maker series: {err}; check `wavemaker.series`")]
    Io {
        /// The file.
        file: String,
        /// The cause.
        err: std::io::Error,
    },
    /// A malformed line or content in the series file.
    #[error("{file}:{line}: {msg}")]
    Series {
        /// The file.
        file: String,
        /// 1-based line number (of the last line for whole-file problems).
        line: usize,
        /// What is wrong and how to fix it.
        msg: String,
    },
    /// A parameter out of range, naming the key.
    #[error("{0}")]
    Parameter(String),
}

/// Where the paddle stands: what the laws need besides their own keys.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Paddle {
    /// A point of the paddle's line (its rest face) at the still-water level \[m\].
    pub origin: Vec3,
    /// Stroke direction: horizontal unit normal of the paddle, into the fluid.
    pub normal: Vec3,
    /// Still-water depth in front of the paddle \[m\].
    pub depth: f64,
}
