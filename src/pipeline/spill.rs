//! The hand-offs that must never block the solver: spill queues with a stated limit, and the
//! halt that stops a run (with a final checkpoint and an error) when a limit is reached.
//!
//! A spill queue is an unbounded channel whose sends never block. Up to its nominal `depth`
//! it behaves like the bounded channel it replaces; past it, each send is counted as spilled
//! (held in memory until the receiver catches up); at its `limit` the send still goes through
//! (nothing is ever dropped) but raises the [`Halt`], and the solver ends the run at its next
//! step, so what is held stays within the limit plus the few items of that last step.

use crossbeam_channel::{unbounded, Receiver, SendError, Sender};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

/// A reason to stop the run with an error, raised by any thread and seen by the solver at
/// every step (like a signal, but the run then ends with an error).
#[derive(Default)]
pub(super) struct Halt {
    raised: AtomicBool,
    reason: Mutex<Option<String>>,
}

impl Halt {
    /// Raises the halt; the first reason raised is kept.
    pub fn raise(&self, why: String) {
        let mut r = self.reason.lock().unwrap_or_else(|e| e.into_inner());
        if r.is_none() {
            *r = Some(why);
        }
        self.raised.store(true, Ordering::SeqCst);
    }

    /// Whether a halt was raised.
    pub fn raised(&self) -> bool {
        self.raised.load(Ordering::SeqCst)
    }

    /// The first reason raised.
    pub fn reason(&self) -> Option<String> {
        self.reason
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }
}

/// How a spill queue was used over the run.
#[derive(Debug, Default, Clone, Copy)]
pub(super) struct SpillStats {
    /// Sends that found `depth` or more items queued (held beyond the nominal depth).
    pub spilled: u64,
    /// Most items queued at once.
    pub peak: usize,
}

/// The sending half of a spill queue (its one sender).
pub(super) struct Spill<T> {
    tx: Sender<T>,
    depth: usize,
    limit: usize,
    /// Says what fell behind and what to do, given the limit: the halt's reason.
    explain: fn(usize) -> String,
    /// Its use so far.
    pub stats: SpillStats,
}

/// A spill queue of nominal `depth` (at most `limit`) holding at most about `limit` items;
/// `explain(limit)` is the error the run stops with when the limit is reached.
pub(super) fn spill<T>(
    depth: usize,
    limit: usize,
    explain: fn(usize) -> String,
) -> (Spill<T>, Receiver<T>) {
    let (tx, rx) = unbounded();
    let tx = Spill {
        tx,
        depth: depth.min(limit),
        limit,
        explain,
        stats: SpillStats::default(),
    };
    (tx, rx)
}

impl<T> Spill<T> {
    /// Sends without blocking; raises `halt` when the queue reaches its limit. Fails only
    /// when the receiver is gone.
    pub fn send(&mut self, item: T, halt: &Halt) -> Result<(), SendError<T>> {
        let queued = self.tx.len();
        if queued >= self.depth {
            self.stats.spilled += 1;
        }
        self.stats.peak = self.stats.peak.max(queued + 1);
        if queued + 1 >= self.limit && !halt.raised() {
            halt.raise((self.explain)(self.limit));
        }
        self.tx.send(item)
    }

    /// Sets the limit (at least the nominal depth), e.g. once the size of an item is known.
    pub fn set_limit(&mut self, limit: usize) {
        self.limit = limit.max(self.depth);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sends_never_block_count_spills_and_halt_at_the_limit() {
        let halt = Halt::default();
        let (mut tx, rx) = spill::<u32>(2, 5, |n| format!("{n} behind"));
        for i in 0..4 {
            tx.send(i, &halt).unwrap();
        }
        assert_eq!((tx.stats.spilled, tx.stats.peak), (2, 4));
        assert!(!halt.raised());
        tx.send(4, &halt).unwrap();
        assert!(halt.raised());
        assert_eq!(halt.reason().as_deref(), Some("5 behind"));
        // Nothing is dropped past the limit, and the first reason is kept.
        tx.send(5, &halt).unwrap();
        halt.raise("later".into());
        assert_eq!(halt.reason().as_deref(), Some("5 behind"));
        assert_eq!(rx.try_iter().collect::<Vec<_>>(), vec![0, 1, 2, 3, 4, 5]);
        drop(rx);
        assert!(tx.send(6, &halt).is_err());
    }
}
