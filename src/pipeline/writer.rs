//! The writer thread: diagnostics records and particle frames to every output sink.

use super::messages::FromDiagnostics;
use anyhow::Result;
use crossbeam_channel::{select, Receiver};
use runup_state::Snapshot;
use runup_writers::OutputSink;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// What the writer thread did.
pub(super) struct Written {
    pub frames: u64,
    pub records: u64,
    pub busy: Duration,
}

/// What arrives at the writer thread.
enum Item {
    Diagnostics(FromDiagnostics),
    Frame(Arc<Snapshot>),
}

/// The writer thread: records to every sink, frames to every sink, until both channels close.
/// Queued records go first: they are never skipped, so they are not held behind a slow frame.
pub(super) fn writer(
    mut sinks: Vec<Box<dyn OutputSink>>,
    records: Receiver<FromDiagnostics>,
    frames: Receiver<Arc<Snapshot>>,
) -> Result<Written> {
    let mut w = Written {
        frames: 0,
        records: 0,
        busy: Duration::ZERO,
    };
    let (mut rec_open, mut frame_open) = (true, true);
    let never_r = crossbeam_channel::never();
    let never_f = crossbeam_channel::never();
    while rec_open || frame_open {
        let item = match records.try_recv() {
            Ok(rec) => Item::Diagnostics(rec),
            Err(_) => {
                let rr = if rec_open { &records } else { &never_r };
                let fr = if frame_open { &frames } else { &never_f };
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
            Item::Diagnostics(FromDiagnostics::Record(rec)) => {
                for s in sinks.iter_mut() {
                    s.record(&rec)?;
                }
                w.records += 1;
            }
            Item::Diagnostics(FromDiagnostics::Gauges(g)) => {
                for s in sinks.iter_mut() {
                    s.gauges(&g)?;
                }
            }
            Item::Diagnostics(FromDiagnostics::Probe(p)) => {
                for s in sinks.iter_mut() {
                    s.probe(&p)?;
                }
            }
            Item::Diagnostics(FromDiagnostics::Load(l)) => {
                for s in sinks.iter_mut() {
                    s.load(&l)?;
                }
            }
            Item::Diagnostics(FromDiagnostics::Inundation(m)) => {
                for s in sinks.iter_mut() {
                    s.inundation(&m)?;
                }
            }
            Item::Frame(snap) => {
                for s in sinks.iter_mut() {
                    s.frame(&snap)?;
                }
                w.frames += 1;
            }
        }
        w.busy += t.elapsed();
    }
    for s in sinks.iter_mut() {
        s.finish()?;
    }
    Ok(w)
}
