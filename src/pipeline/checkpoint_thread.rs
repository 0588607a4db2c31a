//! The checkpoint thread: compresses and writes the checkpoints the diagnostics thread forwards.

use anyhow::Result;
use crossbeam_channel::Receiver;
use runup_state::Checkpoint;
use runup_writers::CheckpointWriter;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Writes every checkpoint that arrives, counting each off `ck_done` once written or failed;
/// returns the checkpoints written, their bytes and the time spent.
pub(super) fn run(
    mut ck_writer: CheckpointWriter,
    ck_rx: Receiver<Checkpoint>,
    ck_done: Arc<AtomicUsize>,
) -> Result<(usize, u64, Duration)> {
    let mut busy = Duration::ZERO;
    // A failed write (disk full) is logged and the run goes on, trying again at the
    // next checkpoint; only a failure of the last one ends the run with an error.
    let mut failed = None;
    for c in ck_rx {
        let t = Instant::now();
        let written = ck_writer.write(&c);
        ck_done.fetch_sub(1, Ordering::SeqCst);
        busy += t.elapsed();
        match written {
            Ok(path) => {
                failed = None;
                tracing::debug!("checkpoint {} at t = {} s", path.display(), c.time);
            }
            Err(e) => {
                tracing::warn!(
                    "checkpoint at t = {} s not written: {e}; the run goes on and tries \
                     again at the next checkpoint (the newest good one is kept)",
                    c.time
                );
                failed = Some((c.time, e));
            }
        }
    }
    if let Some((t, e)) = failed {
        anyhow::bail!("the last checkpoint (t = {t} s) could not be written: {e}");
    }
    Ok((ck_writer.count(), ck_writer.bytes(), busy))
}
