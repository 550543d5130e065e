//! SIGINT and SIGTERM. The first one asks the work to stop: the engine polls it between
//! points and batches (through [`crate::progress::Bar`] or [`check`]), the run removes
//! what it staged, releases its lock and exits with 128 + the signal's number (130 for
//! SIGINT, 143 for SIGTERM); the previous outputs are untouched. A second signal ends the
//! process at once with the same code; what it had staged is then removed by the next
//! run into the folder.

use kirchhoff_sweep::SweepError;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};

struct Flags {
    any: Arc<AtomicBool>,
    which: Arc<AtomicUsize>,
}

static FLAGS: OnceLock<Flags> = OnceLock::new();

/// Installs the handlers (once; later calls do nothing). If they cannot be installed
/// the signals keep their default action (the process ends; the next run cleans up).
pub fn install() {
    FLAGS.get_or_init(|| {
        let any = Arc::new(AtomicBool::new(false));
        let which = Arc::new(AtomicUsize::new(0));
        for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
            // in this order: a second signal finds `any` set and exits at once
            let _ =
                signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, Arc::clone(&any));
            let _ = signal_hook::flag::register_usize(sig, Arc::clone(&which), sig as usize);
            let _ = signal_hook::flag::register(sig, Arc::clone(&any));
        }
        Flags { any, which }
    });
}

/// The signal received, if any.
pub fn received() -> Option<i32> {
    let f = FLAGS.get()?;
    if f.any.load(Ordering::SeqCst) {
        Some(f.which.load(Ordering::SeqCst) as i32)
    } else {
        None
    }
}

/// `Err(SweepError::Interrupted)` once a signal was received.
pub fn check() -> Result<(), SweepError> {
    match received() {
        Some(_) => Err(SweepError::Interrupted),
        None => Ok(()),
    }
}

/// The signal's name for messages.
pub fn name(sig: i32) -> &'static str {
    match sig {
        signal_hook::consts::SIGINT => "SIGINT",
        signal_hook::consts::SIGTERM => "SIGTERM",
        _ => "a signal",
    }
}
