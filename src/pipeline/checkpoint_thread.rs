//! The checkpoint thread: compresses and writes the checkpoints the diagnostics thread forwards,
//! committing each (the rename) only once the writer has synced the outputs up to its step.

use super::messages::CheckpointJob;
use anyhow::Result;
use crossbeam_channel::Receiver;
use runup_writers::CheckpointWriter;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// What the checkpoint thread did.
#[derive(Default)]
pub(super) struct CheckpointsWritten {
    /// Checkpoints committed.
    pub count: usize,
    /// Their bytes.
    pub bytes: u64,
    /// Time spent compressing and writing (not waiting for the writer's sync).
    pub busy: Duration,
    /// Time spent waiting for the writer's sync before committing.
    pub sync_wait: Duration,
}

/// Writes every checkpoint that arrives, counting each off `ck_done` once committed or failed.
/// The temp file is written and synced while the writer syncs the log; the rename waits for
/// the writer's answer, so a checkpoint on disk implies the log up to its step is.
pub(super) fn run(
    mut ck_writer: CheckpointWriter,
    ck_rx: Receiver<CheckpointJob>,
    ck_done: Arc<AtomicUsize>,
) -> Result<CheckpointsWritten> {
    let (mut busy, mut sync_wait) = (Duration::ZERO, Duration::ZERO);
    // A failed write (disk full) is logged and the run goes on, trying again at the
    // next checkpoint; only a failure of the last one ends the run with an error.
    let mut failed = None;
    for CheckpointJob {
        checkpoint: c,
        synced,
    } in ck_rx
    {
        let t = Instant::now();
        let mut waited = Duration::ZERO;
        let written = ck_writer.write_gated(&c, || {
            // This cannot hang: a writer that stopped never answers, but the answer's sender
            // goes with its sync request once the diagnostics thread, whose next send to the
            // stopped writer fails, ends and the records channel with it.
            let w = Instant::now();
            let answer = synced.recv().unwrap_or_else(|_| {
                Err("the writer stopped before syncing the outputs up to it".into())
            });
            waited = w.elapsed();
            answer.map_err(|e| format!("the outputs up to it were not synced: {e}"))
        });
        ck_done.fetch_sub(1, Ordering::SeqCst);
        busy += t.elapsed() - waited;
        sync_wait += waited;
        match written {
            Ok(path) => {
                failed = None;
                tracing::debug!("checkpoint {} at t = {} s", path.display(), c.time);
            }
            Err(e) => {
                let e = anyhow::Error::new(e);
                tracing::warn!(
                    "checkpoint at t = {} s not written: {e:#}; the run goes on and tries \
                     again at the next checkpoint (the newest good one is kept)",
                    c.time
                );
                failed = Some((c.time, e));
            }
        }
    }
    if let Some((t, e)) = failed {
        anyhow::bail!("the last checkpoint (t = {t} s) could not be written: {e:#}");
    }
    Ok(CheckpointsWritten {
        count: ck_writer.count(),
        bytes: ck_writer.bytes(),
        busy,
        sync_wait,
    })
}
