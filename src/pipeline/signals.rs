//! SIGINT/SIGTERM: the first stops the run cleanly, a second exits at once.

use std::sync::atomic::{AtomicBool, Ordering};

/// Set by SIGINT/SIGTERM: the solver finishes its step, writes the final outputs and a
/// checkpoint, and the run ends with exit reason "interrupted".
pub(super) static INTERRUPTED: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(sig: libc::c_int) {
    // Only an atomic swap, and _exit on the second signal: async-signal-safe.
    if INTERRUPTED.swap(true, Ordering::SeqCst) {
        // SAFETY: _exit is async-signal-safe; the user asked twice.
        unsafe { libc::_exit(128 + sig) };
    }
}

/// Whether SIGINT or SIGTERM has arrived (after [`install_signal_handlers`]).
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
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
