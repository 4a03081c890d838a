//! Clean interruption: SIGINT (Ctrl-C), SIGTERM and SIGHUP.
//!
//! Until the first simulation step there is nothing to keep: a signal ends the program at
//! once with code 130 (reading a scene from a FIFO, setting up a large sweep). From the
//! first step on, a signal sets a flag that every simulation checks once per step, so a
//! run stops at a step boundary with an [`FaultKind::Interrupted`](crate::error::FaultKind)
//! fault; commands then keep what is complete (a recording marked partial, a sweep's
//! finished rows for `--resume`) and exit with code 130. A second signal exits at once.

use std::sync::atomic::{AtomicBool, Ordering};

static STOP: AtomicBool = AtomicBool::new(false);
/// Set at the first simulation step: from then on a signal is deferred to a step boundary.
static DEFER: AtomicBool = AtomicBool::new(false);

/// Installs the signal handler (once per process; later calls do nothing). A second
/// signal while the first is being handled exits at once with code 130.
pub fn install() {
    static INSTALLED: std::sync::Once = std::sync::Once::new();
    INSTALLED.call_once(|| {
        INSTALLED_HANDLER.store(true, Ordering::SeqCst);
        let _ = ctrlc::set_handler(|| {
            if !DEFER.load(Ordering::SeqCst) {
                eprintln!("ameoba: interrupted before any simulation step; nothing to keep");
                std::process::exit(130);
            }
            if STOP.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
            eprintln!("ameoba: interrupted; stopping at the next step boundary (again to quit at once)");
        });
    });
}

/// True once a stop was requested.
#[inline]
pub fn requested() -> bool {
    STOP.load(Ordering::Relaxed)
}

/// Called by every simulation at its first step: from now on a signal stops the runs at
/// their next step boundary instead of ending the program.
#[inline]
pub fn defer() {
    if !DEFER.load(Ordering::Relaxed) {
        DEFER.store(true, Ordering::SeqCst);
    }
}

/// Runs `f` (set-up work that may simulate a little, e.g. a sweep's metric probe) without
/// leaving signals deferred: afterwards a signal ends the program at once again, and one
/// that arrived during `f` does so now.
pub fn setup<T>(f: impl FnOnce() -> T) -> T {
    let was = DEFER.load(Ordering::SeqCst);
    let out = f();
    if !was {
        DEFER.store(false, Ordering::SeqCst);
        if requested() && INSTALLED_HANDLER.load(Ordering::SeqCst) {
            eprintln!("ameoba: interrupted during set-up; nothing to keep");
            std::process::exit(130);
        }
    }
    out
}

/// True once the signal handler is installed (by the command line).
static INSTALLED_HANDLER: AtomicBool = AtomicBool::new(false);

/// Requests a stop as a signal would (for tests and embedding programs).
pub fn request() {
    STOP.store(true, Ordering::SeqCst);
}

/// Clears a request (for tests and embedding programs that go on after a stop).
pub fn clear() {
    STOP.store(false, Ordering::SeqCst);
}

/// `Err(Interrupted)` once a stop was requested: commands call this before they write
/// results that the interrupted runs would have made incomplete, so nothing half-done
/// is written under a final name.
pub fn check(what: &str) -> Result<(), crate::error::Error> {
    if requested() {
        Err(crate::error::Error::Interrupted(format!("{what} not written")))
    } else {
        Ok(())
    }
}
