//! SIGINT/SIGTERM: the first stops the run cleanly, a second exits at once. While a scene is
//! being prepared (the DEM read, the particles generated: nothing written yet) the first
//! one exits at once.

use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};

/// Set by SIGINT/SIGTERM: the solver finishes its step, writes the final outputs and a
/// checkpoint, and the run ends with exit reason "interrupted".
pub(super) static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Set while a scene is being prepared ([`preparing`]).
static PREPARING: AtomicBool = AtomicBool::new(false);
/// The last signal that arrived.
static SIGNAL: AtomicI32 = AtomicI32::new(0);

extern "C" fn on_signal(sig: libc::c_int) {
    // Only atomics, write(2) and _exit: async-signal-safe.
    SIGNAL.store(sig, Ordering::SeqCst);
    if PREPARING.load(Ordering::SeqCst) {
        let msg = b"interrupted while preparing the scene (nothing was written)\n";
        // SAFETY: write and _exit are async-signal-safe; the buffer is a static.
        unsafe {
            libc::write(2, msg.as_ptr().cast(), msg.len());
            libc::_exit(128 + sig);
        }
    }
    if INTERRUPTED.swap(true, Ordering::SeqCst) {
        // SAFETY: _exit is async-signal-safe; the user asked twice.
        unsafe { libc::_exit(128 + sig) };
    }
}

/// Whether SIGINT or SIGTERM has arrived (after [`install_signal_handlers`]).
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}

/// The signal (SIGINT or SIGTERM) that stopped the run, once one has arrived: the process
/// then exits with 128 + it after the clean stop.
pub fn interrupting_signal() -> Option<i32> {
    interrupted().then(|| SIGNAL.load(Ordering::SeqCst))
}

/// Makes SIGINT (Ctrl-C) and SIGTERM stop the run cleanly instead of killing it; a second
/// one exits at once (status 128 + the signal). SIGXFSZ is ignored, so a write beyond a file
/// size limit (`ulimit -f`, a batch system's) fails with an error the run ends on cleanly
/// instead of killing the process.
pub fn install_signal_handlers() {
    // SAFETY: the handler only stores to an atomic, which is async-signal-safe; ignoring
    // SIGXFSZ turns the signal into the write's EFBIG error.
    unsafe {
        libc::signal(libc::SIGINT, on_signal as *const () as libc::sighandler_t);
        libc::signal(libc::SIGTERM, on_signal as *const () as libc::sighandler_t);
        libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
    }
}

/// Runs `f` (the preparation of a scene: reading the DEM, generating the particles) so that
/// the first SIGINT/SIGTERM exits at once (status 128 + the signal) instead of waiting for the
/// run to start: nothing has been written that a clean stop would keep.
pub fn preparing<T>(f: impl FnOnce() -> T) -> T {
    /// Clears the flag on every way out, panics included.
    struct Clear;
    impl Drop for Clear {
        fn drop(&mut self) {
            PREPARING.store(false, Ordering::SeqCst);
        }
    }
    PREPARING.store(true, Ordering::SeqCst);
    let _clear = Clear;
    // A signal that came before the flag was set is honoured now.
    if INTERRUPTED.load(Ordering::SeqCst) {
        eprintln!("interrupted while preparing the scene (nothing was written)");
        std::process::exit(128 + SIGNAL.load(Ordering::SeqCst));
    }
    f()
}
