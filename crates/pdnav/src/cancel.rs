//! Ctrl-C for the whole process: the first press raises the flag the libraries poll (training
//! saves a checkpoint at the end of the current step, evaluation stops between sequences); a
//! second press exits at once.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

/// Exit status of a process ended by an interrupt (128 + SIGINT).
pub const INTERRUPTED_EXIT: i32 = 130;

static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();

/// The process's cancellation flag, with the Ctrl-C handler installed on first use.
pub fn flag() -> Arc<AtomicBool> {
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        let raised = flag.clone();
        // Another library may own the signal; then Ctrl-C keeps its default (exit at once).
        let _ = ctrlc::set_handler(move || {
            if raised.swap(true, Ordering::SeqCst) {
                eprintln!("\nsecond interrupt: exiting without saving");
                std::process::exit(INTERRUPTED_EXIT);
            }
            eprintln!("\ninterrupt: stopping after this step (Ctrl-C again to exit now)");
        });
        flag
    })
    .clone()
}

/// Whether Ctrl-C was pressed.
pub fn requested() -> bool {
    FLAG.get().is_some_and(|f| f.load(Ordering::SeqCst))
}

/// The error of a run that Ctrl-C stopped after saving what it had; `main` exits with
/// [`INTERRUPTED_EXIT`] on it (or on the libraries' own interrupted errors).
#[derive(Debug, thiserror::Error)]
#[error("interrupted: run the same command again to continue")]
pub struct Interrupted;
