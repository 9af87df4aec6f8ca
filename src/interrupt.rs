//! Ctrl-C and SIGTERM: the first one asks the running sweep to stop at the next batch
//! or dispatch boundary (its finished batches are kept and `run --resume` continues);
//! a second one ends the process at once (the last checkpoint still stands).
//!
//! Only the `railsweep` binary installs the handler ([`install`]); library users and
//! tests never see the flag set unless they call [`request`].

use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);
static SIGNAL: AtomicI32 = AtomicI32::new(0);

/// The run was stopped by Ctrl-C or SIGTERM at a batch boundary.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("interrupted by {}", signal_name(*.signal))]
pub struct Interrupted {
    /// The signal number (2 for SIGINT, 15 for SIGTERM; 0 when requested in-process).
    pub signal: i32,
}

fn signal_name(s: i32) -> &'static str {
    match s {
        2 => "Ctrl-C (SIGINT)",
        15 => "SIGTERM",
        _ => "a stop request",
    }
}

#[cfg(unix)]
extern "C" fn on_signal(sig: libc::c_int) {
    if REQUESTED.swap(true, Ordering::SeqCst) {
        // Second signal: give up at once, with the conventional status.
        // SAFETY: _exit is async-signal-safe.
        unsafe { libc::_exit(128 + sig) };
    }
    SIGNAL.store(sig, Ordering::SeqCst);
}

/// Installs the SIGINT and SIGTERM handlers (once, before threads start).
pub fn install() {
    #[cfg(unix)]
    // SAFETY: the handler only touches atomics and calls the async-signal-safe _exit.
    unsafe {
        let handler = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
        libc::signal(libc::SIGINT, handler);
        libc::signal(libc::SIGTERM, handler);
    }
}

/// Asks the running sweep to stop at the next boundary (what the handler does).
pub fn request() {
    REQUESTED.store(true, Ordering::SeqCst);
}

/// Clears a request (tests).
pub fn clear() {
    REQUESTED.store(false, Ordering::SeqCst);
    SIGNAL.store(0, Ordering::SeqCst);
}

/// `Err` once a stop was requested; back ends call it between dispatches and chunks.
pub fn check() -> Result<(), Interrupted> {
    if REQUESTED.load(Ordering::SeqCst) {
        Err(Interrupted {
            signal: SIGNAL.load(Ordering::SeqCst),
        })
    } else {
        Ok(())
    }
}
