//! Ctrl-C: the first press asks the running loop to save a checkpoint and stop at the end of the
//! current step; a second press exits at once.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::OnceLock;

static REQUESTED: AtomicBool = AtomicBool::new(false);
static INSTALLED: OnceLock<bool> = OnceLock::new();

/// Exit status of a process ended by a second Ctrl-C (128 + SIGINT).
const SECOND_INTERRUPT_EXIT: i32 = 130;

/// Installs the handler (once per process; later calls do nothing). Returns whether a handler is
/// in place (another library may own the signal).
pub fn install() -> bool {
    *INSTALLED.get_or_init(|| {
        ctrlc::set_handler(|| {
            if REQUESTED.swap(true, Ordering::SeqCst) {
                eprintln!("\nsecond interrupt: exiting without saving");
                std::process::exit(SECOND_INTERRUPT_EXIT);
            }
            eprintln!(
                "\ninterrupt: saving a checkpoint after this step (Ctrl-C again to exit now)"
            );
        })
        .is_ok()
    })
}

/// Whether an interrupt was requested.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::SeqCst)
}

/// Asks the loop to stop as Ctrl-C does (tests, embedding callers).
pub fn request() {
    REQUESTED.store(true, Ordering::SeqCst);
}

/// Clears a handled request.
pub fn clear() {
    REQUESTED.store(false, Ordering::SeqCst);
}
