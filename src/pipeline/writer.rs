//! The writer thread: diagnostics records and particle frames to every output sink, and the
//! syncs that let a checkpoint be committed.

use super::messages::FromDiagnostics;
use anyhow::Result;
use crossbeam_channel::{select, Receiver};
use runup_state::Snapshot;
use runup_writers::{OutputSink, WriteError};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// What the writer thread did.
#[derive(Default)]
pub(super) struct Written {
    pub frames: u64,
    pub records: u64,
    pub busy: Duration,
    /// Syncs at checkpoints, and the time they took (part of `busy`).
    pub syncs: u64,
    pub sync_time: Duration,
}

/// What arrives at the writer thread.
enum Item {
    Diagnostics(FromDiagnostics),
    Frame(Arc<Snapshot>),
}

/// The writer thread: records to every sink, frames to every sink, until both channels close.
/// Queued records go first: they are never skipped, so they are not held behind a slow frame.
///
/// On the first error of a sink it stops taking messages (so the run ends), still finishes
/// every sink (an MCAP log gets its summary and footer where its file can still be written)
/// and returns that error with what was written.
pub(super) fn writer(
    mut sinks: Vec<Box<dyn OutputSink>>,
    records: Receiver<FromDiagnostics>,
    frames: Receiver<Arc<Snapshot>>,
) -> (Written, Result<()>) {
    let mut w = Written {
        frames: 0,
        records: 0,
        busy: Duration::ZERO,
        syncs: 0,
        sync_time: Duration::ZERO,
    };
    let result = feed(&mut sinks, &records, &frames, &mut w);
    // Stop the stages upstream now: their sends fail and the run ends.
    drop((records, frames));
    let t = Instant::now();
    let mut finished: Result<(), WriteError> = Ok(());
    for s in sinks.iter_mut() {
        if let Err(e) = s.finish() {
            if finished.is_ok() {
                finished = Err(e);
            } else {
                tracing::warn!("{:#}", anyhow::Error::new(e));
            }
        }
    }
    w.busy += t.elapsed();
    let result = match (result, finished) {
        (Err(e), Err(f)) => {
            tracing::warn!(
                "finishing the outputs after that error: {:#}",
                anyhow::Error::new(f)
            );
            Err(e)
        }
        (Err(e), Ok(())) | (Ok(()), Err(e)) => Err(e),
        (Ok(()), Ok(())) => Ok(()),
    };
    (w, result.map_err(anyhow::Error::new))
}

/// Takes records and frames until both channels close or a sink fails.
fn feed(
    sinks: &mut [Box<dyn OutputSink>],
    records: &Receiver<FromDiagnostics>,
    frames: &Receiver<Arc<Snapshot>>,
    w: &mut Written,
) -> Result<(), WriteError> {
    let (mut rec_open, mut frame_open) = (true, true);
    let never_r = crossbeam_channel::never();
    let never_f = crossbeam_channel::never();
    while rec_open || frame_open {
        let item = match records.try_recv() {
            Ok(rec) => Item::Diagnostics(rec),
            Err(_) => {
                let rr = if rec_open { records } else { &never_r };
                let fr = if frame_open { frames } else { &never_f };
                select! {
                    recv(rr) -> msg => match msg {
                        Ok(rec) => Item::Diagnostics(rec),
                        Err(_) => { rec_open = false; continue; }
                    },
                    recv(fr) -> msg => match msg {
                        Ok(snap) => Item::Frame(snap),
                        Err(_) => { frame_open = false; continue; }
                    },
                }
            }
        };
        let t = Instant::now();
        match item {
            Item::Diagnostics(d) => take(sinks, frames, d, w)?,
            Item::Frame(snap) => write_frame(sinks, &snap, w)?,
        }
        w.busy += t.elapsed();
    }
    Ok(())
}

/// Before a checkpoint at `step` is committed: writes the frames already queued, then syncs
/// every sink. The solver offers a step's frame before it sends that step's checkpoint (which
/// reaches the writer as this sync, through the diagnostics thread), so every frame of a step
/// up to `step` is queued by now; one of a later step may be written too.
fn sync(
    sinks: &mut [Box<dyn OutputSink>],
    frames: &Receiver<Arc<Snapshot>>,
    step: u64,
    w: &mut Written,
) -> Result<(), WriteError> {
    while let Ok(snap) = frames.try_recv() {
        write_frame(sinks, &snap, w)?;
        if snap.step > step {
            break;
        }
    }
    for s in sinks.iter_mut() {
        s.sync()?;
    }
    Ok(())
}

fn write_frame(
    sinks: &mut [Box<dyn OutputSink>],
    snap: &Snapshot,
    w: &mut Written,
) -> Result<(), WriteError> {
    for s in sinks.iter_mut() {
        s.frame(snap)?;
    }
    w.frames += 1;
    Ok(())
}

/// Writes one message of the diagnostics thread to every sink, or syncs them.
fn take(
    sinks: &mut [Box<dyn OutputSink>],
    frames: &Receiver<Arc<Snapshot>>,
    d: FromDiagnostics,
    w: &mut Written,
) -> Result<(), WriteError> {
    match d {
        FromDiagnostics::Sync { step, done } => {
            let t = Instant::now();
            let synced = sync(sinks, frames, step, w);
            // The checkpoint thread waits for this answer before committing; if that
            // checkpoint already failed on its own, no one listens, and that is fine.
            let _ = done.send(synced.as_ref().map(|_| ()).map_err(chain));
            synced?;
            w.syncs += 1;
            w.sync_time += t.elapsed();
        }
        FromDiagnostics::Record(rec) => {
            for s in sinks.iter_mut() {
                s.record(&rec)?;
            }
            w.records += 1;
        }
        FromDiagnostics::Gauges(g) => {
            for s in sinks.iter_mut() {
                s.gauges(&g)?;
            }
        }
        FromDiagnostics::Probe(p) => {
            for s in sinks.iter_mut() {
                s.probe(&p)?;
            }
        }
        FromDiagnostics::Load(l) => {
            for s in sinks.iter_mut() {
                s.load(&l)?;
            }
        }
        FromDiagnostics::Inundation(m) => {
            for s in sinks.iter_mut() {
                s.inundation(&m)?;
            }
        }
    }
    Ok(())
}

/// An error and its causes, `: `-joined, each once ([`crate::error_chain`]).
fn chain(e: &WriteError) -> String {
    crate::error_chain(e)
}
