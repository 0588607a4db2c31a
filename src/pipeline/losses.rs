//! The run's stop when its losses exceed `solver.max_lost_fraction`: a typed error.

use runup_state::Losses;
use std::fmt;
use std::path::PathBuf;

/// A run stopped because it lost more fluid particles than `solver.max_lost_fraction`
/// allows (`exit_reason = "losses"` in `summary.json`). The run wrote a checkpoint of the
/// step it stopped at and its `summary.json` before returning this error.
#[derive(Debug, Clone, PartialEq)]
pub struct LossesExceeded {
    /// `solver.max_lost_fraction`.
    pub max_lost_fraction: f64,
    /// Fluid particles at the start of the run (fluid now + lost).
    pub fluid_start: u64,
    /// The losses by reason and the first particles lost.
    pub losses: Losses,
    /// The step the run stopped at.
    pub step: u64,
    /// Its time \[s\].
    pub time: f64,
    /// The checkpoint written at the stop.
    pub checkpoint: PathBuf,
}

impl fmt::Display for LossesExceeded {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let l = &self.losses;
        writeln!(
            f,
            "the run lost {} of its {} fluid particles ({:.3} %), more than solver.max_lost_fraction \
             = {} allows: {}; stopped at t = {} s (step {}).",
            l.total(),
            self.fluid_start,
            100.0 * l.total() as f64 / self.fluid_start.max(1) as f64,
            self.max_lost_fraction,
            l.by_reason(),
            self.time,
            self.step
        )?;
        writeln!(f, "The first lost:")?;
        for p in &l.first {
            writeln!(f, "  {p}")?;
        }
        write!(
            f,
            "A checkpoint of this step was written: {}. A blow-up (non-finite particles) needs \
             a fixed scene (docs/stability.md); a scene that is meant to lose water may state its \
             budget, or go on with `runup resume {} --set solver.max_lost_fraction=F`.",
            self.checkpoint.display(),
            self.checkpoint.display()
        )
    }
}

impl std::error::Error for LossesExceeded {}
