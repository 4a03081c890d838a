//! Clean interruption: SIGINT (Ctrl-C), SIGTERM and SIGHUP set a flag that every
//! simulation checks once per step, so a run stops at a step boundary with an
//! [`FaultKind::Interrupted`](crate::error::FaultKind) fault; commands then keep what is
//! complete (a recording marked partial, a sweep's finished rows for `--resume`) and exit
//! with code 130.

use std::sync::atomic::{AtomicBool, Ordering};

static STOP: AtomicBool = AtomicBool::new(false);

/// Installs the signal handler (once per process; later calls do nothing). A second
/// signal while the first is being handled exits at once with code 130.
pub fn install() {
    static INSTALLED: std::sync::Once = std::sync::Once::new();
    INSTALLED.call_once(|| {
        let _ = ctrlc::set_handler(|| {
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
