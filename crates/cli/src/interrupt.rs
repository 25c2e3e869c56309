//! Ctrl-C and SIGTERM during long work: the first signal asks the work to stop at a safe point
//! (training finishes its step and writes a checkpoint, prediction stops before its next
//! batch), the second ends the process at once.
//! Outputs are written atomically, so neither leaves a half-written file under its name.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::OnceLock;

/// Exit status of a run stopped by a signal (128 + SIGINT, the shell's convention).
pub const INTERRUPTED_STATUS: u8 = 130;

/// The error a command returns when it stopped on a signal: `main` exits with
/// [`INTERRUPTED_STATUS`] and prints no error line (the command said what it saved).
#[derive(Debug, thiserror::Error)]
#[error("interrupted")]
pub struct Interrupted;

/// The process-wide stop flag, set by the first SIGINT or SIGTERM (the handler is installed on
/// the first call). A second signal ends the process immediately with `_exit`, which runs no
/// destructors: calling `exit` from the signal thread while libtorch's threads run would tear
/// down libtorch's globals under them (a segmentation fault).
pub fn stop_flag() -> &'static AtomicBool {
    static STOP: OnceLock<&'static AtomicBool> = OnceLock::new();
    STOP.get_or_init(|| {
        let flag: &'static AtomicBool = Box::leak(Box::new(AtomicBool::new(false)));
        let installed = ctrlc::set_handler(move || {
            if flag.swap(true, Ordering::SeqCst) {
                // SAFETY: _exit only ends the process; it touches no Rust or C++ state.
                unsafe { libc::_exit(i32::from(INTERRUPTED_STATUS)) };
            }
            eprintln!("\nstopping at a safe point (Ctrl-C again to abort at once)");
        });
        if let Err(error) = installed {
            eprintln!("warning: Ctrl-C will not save a checkpoint ({error})");
        }
        flag
    })
}

/// A prediction's error for `main`: a stop on a signal becomes [`Interrupted`], after saying
/// that nothing was written; any other error is passed on.
pub fn prediction_error(error: model::PredictError) -> anyhow::Error {
    match error {
        model::PredictError::Interrupted => {
            eprintln!(
                "interrupted: no predictions written (an existing predictions folder is kept)"
            );
            Interrupted.into()
        }
        other => other.into(),
    }
}
