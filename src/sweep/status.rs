//! What the sweep records and reads per scenario: its `status.json`, and the fields of its
//! run's `summary.json` that say whether it is done.

use super::scenario::Scenario;
use anyhow::Result;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// `DIR/NAME/status.json`: what the sweep did with a scenario.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Status {
    /// Scene hash (hex) the scenario's `out/` was started for.
    pub scene_hash: String,
    /// Child processes started for it (fresh runs and resumes).
    pub runs: u32,
    /// Of those, resumes from a checkpoint.
    pub resumes: u32,
    /// Exit code of the last child (None: killed by a signal, or never run).
    pub exit_code: Option<i32>,
    /// Wall time of all its children together \[s\].
    pub wall_s: f64,
    /// "done", "failed" or "interrupted".
    pub state: String,
}

impl Status {
    /// Reads `dir/status.json` (None if absent or unreadable).
    pub fn read(dir: &Path) -> Option<Self> {
        let text = std::fs::read_to_string(dir.join("status.json")).ok()?;
        serde_json::from_str(&text).ok()
    }

    /// Writes `dir/status.json` (atomically).
    pub(super) fn write(&self, dir: &Path) -> Result<()> {
        let path = dir.join("status.json");
        runup_writers::write_atomic(&path, serde_json::to_string_pretty(self)?.as_bytes())?;
        Ok(())
    }
}

/// The fields of a scenario's `summary.json` the sweep reads.
#[derive(Debug, Clone, Deserialize)]
pub struct RunSummary {
    /// Scene hash, hex.
    pub scene_hash: String,
    /// "completed", "until", "interrupted", "losses" (stopped by `solver.max_lost_fraction`)
    /// or "error: MESSAGE".
    pub exit_reason: String,
    /// Simulated time reached \[s\].
    pub sim_time: f64,
    /// Wall time of the (last part of the) run's stepping loop \[s\].
    pub wall_s: f64,
    /// Particles lost.
    pub particles_lost: u64,
    /// Particle counts at the start.
    pub particles: Counts,
    /// Inundation numbers (None without maps).
    #[serde(default)]
    pub inundation: Option<runup_writers::InundationStats>,
    /// RMS relative difference from the scene's reference values (None without one).
    #[serde(default)]
    pub reference_rms_relative: Option<f64>,
}

/// Particle counts of a summary.
#[derive(Debug, Clone, Deserialize)]
pub struct Counts {
    /// Fluid particles at the start.
    pub fluid: u64,
}

impl RunSummary {
    /// Reads `out/summary.json` (None if absent or not a run summary).
    pub fn read(out: &Path) -> Option<Self> {
        let text = std::fs::read_to_string(out.join("summary.json")).ok()?;
        serde_json::from_str(&text).ok()
    }
}

/// Whether the scenario's run is finished: its summary has its hash and "completed".
pub fn is_done(s: &Scenario) -> bool {
    RunSummary::read(&s.out())
        .is_some_and(|r| r.scene_hash == format!("{:016x}", s.hash) && r.exit_reason == "completed")
}
