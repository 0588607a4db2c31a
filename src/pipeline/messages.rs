//! What travels between the pipeline's threads.

use runup_state::{
    Checkpoint, DiagnosticsRecord, GaugeSample, InundationMaps, LoadSample, ProbeSample, Snapshot,
};
use std::sync::Arc;

/// What the solver thread sends the diagnostics thread, in step order.
pub(super) enum ToDiagnostics {
    /// A snapshot at a sampling instant; `last`: the run's final one.
    Snapshot { snap: Arc<Snapshot>, last: bool },
    /// A checkpoint on its way to the checkpoint thread; the stage attaches its sections.
    Checkpoint(Box<Checkpoint>),
}

/// What the diagnostics thread sends the writer thread (never skipped).
pub(super) enum FromDiagnostics {
    Record(DiagnosticsRecord),
    Gauges(GaugeSample),
    Probe(ProbeSample),
    Load(LoadSample),
    Inundation(Box<InundationMaps>),
}
