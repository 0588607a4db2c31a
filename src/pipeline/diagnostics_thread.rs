//! The diagnostics thread: snapshots into records, gauge, probe and load samples for the
//! writer (a spill queue: never dropped, never waited for); checkpoints on to the checkpoint
//! thread with the stage's sections attached, each behind a sync request to the writer that
//! the checkpoint thread waits for before committing.

use super::messages::{CheckpointJob, FromDiagnostics, ToDiagnostics};
use super::spill::{Halt, Spill, SpillStats};
use crossbeam_channel::{bounded, Receiver, Sender};
use runup_diagnostics::Stage;
use runup_state::InundationMaps;
use std::time::{Duration, Instant};

/// The halt's reason when the writer falls `n` records behind.
pub(super) fn records_behind(n: usize) -> String {
    format!(
        "the writer fell {n} records behind (a stalled disk, or a `--frames` reader that does \
         not read), so the run stops here with a checkpoint rather than hold more in memory; \
         free the writer and `runup resume`"
    )
}

/// What the diagnostics thread hands back: its busy time, the final inundation maps (also
/// sent to the writer) and how its record queue was used.
pub(super) struct DiagnosticsDone {
    pub busy: Duration,
    pub maps: Option<InundationMaps>,
    pub records: SpillStats,
}

/// Runs the stage on every message until the solver's channel closes.
pub(super) fn run(
    mut stage: Stage,
    diag_rx: Receiver<ToDiagnostics>,
    mut rec_tx: Spill<FromDiagnostics>,
    diag_ck_tx: Sender<CheckpointJob>,
    halt: std::sync::Arc<Halt>,
) -> DiagnosticsDone {
    let done = |busy, maps, rec_tx: &Spill<FromDiagnostics>| DiagnosticsDone {
        busy,
        maps,
        records: rec_tx.stats,
    };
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
                    if rec_tx.send(item, &halt).is_err() {
                        return done(busy, None, &rec_tx); // the writer failed; its error is reported
                    }
                }
            }
            ToDiagnostics::Checkpoint(mut c) => {
                c.sections.extend(stage.sections());
                // In order with the records: the writer syncs everything up to this step.
                let (synced_tx, synced) = bounded(1);
                let sync = FromDiagnostics::Sync {
                    step: c.step,
                    done: synced_tx,
                };
                if rec_tx.send(sync, &halt).is_err() {
                    return done(busy, None, &rec_tx); // the writer failed; its error is reported
                }
                let job = CheckpointJob {
                    checkpoint: *c,
                    synced,
                };
                if diag_ck_tx.send(job).is_err() {
                    return done(busy, None, &rec_tx); // the checkpoint writer failed
                }
            }
        }
    }
    let maps = stage.inundation_maps();
    if let Some(m) = &maps {
        let _ = rec_tx.send(FromDiagnostics::Inundation(Box::new(m.clone())), &halt);
    }
    done(busy, maps, &rec_tx)
}
