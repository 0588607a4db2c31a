//! The scene file's shape: one section per stage, and `[run]`'s defaults and range checks.

use runup_dem::DemConfig;
use runup_particles::{ParticlesConfig, WavemakerConfig};
use runup_solver::SolverConfig;
use serde::{Deserialize, Serialize};

/// `[run]`: what to simulate for how long, and how often to sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    /// Simulated time to reach \[s\] (paper: 200).
    pub end_time: f64,
    /// Interval between diagnostics rows \[s\]. Default end_time / 400.
    #[serde(default)]
    pub diagnostics_interval: Option<f64>,
    /// Interval between particle frames in the MCAP log \[s\]; 0 writes none. Default
    /// end_time / 100.
    #[serde(default)]
    pub frame_interval: Option<f64>,
}

/// A whole scene file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// `[run]`.
    pub run: RunConfig,
    /// `[dem]` (coasts only), owned by the DEM stage.
    #[serde(default)]
    pub dem: Option<DemConfig>,
    /// `[particles]`, owned by the particle stage.
    pub particles: ParticlesConfig,
    /// `[wavemaker]` (optional), owned by the particle stage; its motion is the solver's.
    #[serde(default)]
    pub wavemaker: Option<WavemakerConfig>,
    /// `[solver]`, owned by the solver.
    #[serde(default)]
    pub solver: SolverConfig,
    /// `[checkpoint]`, owned by the writers.
    #[serde(default)]
    pub checkpoint: runup_writers::CheckpointConfig,
    /// `[output]`, owned by the writers: point fields, terrain mesh, compression, VTU.
    #[serde(default)]
    pub output: runup_writers::OutputConfig,
    /// `[diagnostics]` (gauges, inundation), owned by the diagnostics stage.
    #[serde(default)]
    pub diagnostics: runup_diagnostics::DiagnosticsConfig,
}

impl Scene {
    /// Sampling intervals of records, gauges and inundation \[s\] (defaults: the diagnostics
    /// interval).
    pub fn intervals(&self) -> runup_diagnostics::Intervals {
        let d = self.run.diagnostics_interval();
        runup_diagnostics::Intervals {
            records: d,
            gauges: self.diagnostics.gauge_interval.unwrap_or(d),
            inundation: self.diagnostics.inundation.interval.unwrap_or(d),
        }
    }
}

impl RunConfig {
    /// Diagnostics interval in force.
    pub fn diagnostics_interval(&self) -> f64 {
        self.diagnostics_interval.unwrap_or(self.end_time / 400.0)
    }
    /// Frame interval in force.
    pub fn frame_interval(&self) -> f64 {
        self.frame_interval.unwrap_or(self.end_time / 100.0)
    }
    pub(super) fn validate(&self) -> Result<(), String> {
        if !(self.end_time.is_finite() && self.end_time > 0.0) {
            return Err(format!(
                "run.end_time = {}: must be a positive number of seconds",
                self.end_time
            ));
        }
        let d = self.diagnostics_interval();
        if !(d.is_finite() && d > 0.0 && d <= self.end_time) {
            return Err(format!(
                "run.diagnostics_interval = {d}: allowed range is (0, end_time = {}]",
                self.end_time
            ));
        }
        let f = self.frame_interval();
        if !(f.is_finite() && f >= 0.0) {
            return Err(format!(
                "run.frame_interval = {f}: must be ≥ 0 (0 writes no frames)"
            ));
        }
        Ok(())
    }
}
