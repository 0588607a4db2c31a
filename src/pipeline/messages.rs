//! What travels between the pipeline's threads.

use crossbeam_channel::{Receiver, Sender};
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
    /// A checkpoint at `step` waits to be committed: write the frames of steps up to it, sync
    /// every sink (the log's chunk closed, files synced) and answer on `done`.
    Sync {
        step: u64,
        done: Sender<Result<(), String>>,
    },
}

/// What the diagnostics thread sends the checkpoint thread: a checkpoint with its sections,
/// to be committed once the writer answers on `synced` that the outputs up to its step are on
/// disk (a closed channel means the writer failed: the checkpoint is not committed).
pub(super) struct CheckpointJob {
    pub checkpoint: Checkpoint,
    pub synced: Receiver<Result<(), String>>,
}
