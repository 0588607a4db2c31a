//! The scene's wave-maker motion (`wavemaker.motion`): its keys checked and turned into a
//! [`runup_state::Motion`] (the laws themselves, pure functions of time that the solver
//! evaluates, live in `runup-state`).
//!
//! Split by concept: `motion` builds the law from the section and the paddle's place, `series`
//! reads the displacement series file, `validation` checks the section's motion keys (the
//! elevation record is read by `crate::record`).

mod motion;
mod series;
mod validation;

#[cfg(test)]
pub(crate) mod tests;

pub use motion::build_motion;
pub use series::{parse_series, read_series};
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
