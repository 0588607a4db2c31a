//! The diagnostics thread: snapshots into records, gauge, probe and load samples for the
//! writer; checkpoints on to the checkpoint thread with the stage's sections attached, each
//! behind a sync request to the writer that the checkpoint thread waits for before committing.

use super::messages::{CheckpointJob, FromDiagnostics, ToDiagnostics};
use crossbeam_channel::{bounded, Receiver, Sender};
use runup_diagnostics::Stage;
use runup_state::InundationMaps;
use std::time::{Duration, Instant};

/// Runs the stage on every message until the solver's channel closes; returns the time spent
/// computing and the final inundation maps (also sent to the writer).
pub(super) fn run(
    mut stage: Stage,
    diag_rx: Receiver<ToDiagnostics>,
    rec_tx: Sender<FromDiagnostics>,
    diag_ck_tx: Sender<CheckpointJob>,
) -> (Duration, Option<InundationMaps>) {
    let mut busy = Duration::ZERO;
    for msg in diag_rx {
        match msg {
            ToDiagnostics::Snapshot { snap, last } => {
                let t = Instant::now();
                let out = stage.process(&snap, last);
                busy += t.elapsed();
                let items = out
                    .record
                    .map(FromDiagnostics::Record)
                    .into_iter()
                    .chain(out.gauges.map(FromDiagnostics::Gauges))
                    .chain(out.probes.into_iter().map(FromDiagnostics::Probe))
                    .chain(out.loads.into_iter().map(FromDiagnostics::Load));
                for item in items {
                    if rec_tx.send(item).is_err() {
                        return (busy, None); // the writer failed; its error is reported
                    }
                }
            }
            ToDiagnostics::Checkpoint(mut c) => {
                c.sections.extend(stage.sections());
                // In order with the records: the writer syncs everything up to this step.
                let (done, synced) = bounded(1);
                if rec_tx
                    .send(FromDiagnostics::Sync { step: c.step, done })
                    .is_err()
                {
                    return (busy, None); // the writer failed; its error is reported
                }
                let job = CheckpointJob {
                    checkpoint: *c,
                    synced,
                };
                if diag_ck_tx.send(job).is_err() {
                    return (busy, None); // the checkpoint writer failed
                }
            }
        }
    }
    let maps = stage.inundation_maps();
    if let Some(m) = &maps {
        let _ = rec_tx.send(FromDiagnostics::Inundation(Box::new(m.clone())));
    }
    (busy, maps)
}
