//! Restoring the diagnostics stage's accumulators when a run resumes.

use anyhow::{anyhow, Result};
use runup_diagnostics::Stage;
use runup_state::Checkpoint;

/// Restores the stage's accumulators from the checkpoint being resumed, if any; those the
/// checkpoint lacks start afresh (with a warning).
pub(super) fn restore(stage: &mut Stage, resume: &Option<Checkpoint>) -> Result<()> {
    if let Some(c) = resume {
        let missing = stage
            .restore(&c.sections, c.time)
            .map_err(|e| anyhow!("cannot resume: {e}"))?;
        if !missing.is_empty() {
            tracing::warn!(
                "the checkpoint has no {} section: those diagnostics start afresh at t = {} s",
                missing.join(", "),
                c.time
            );
        }
    }
    Ok(())
}
