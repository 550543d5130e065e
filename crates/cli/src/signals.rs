//! SIGINT and SIGTERM. In a command whose work polls for them between points and batches
//! (`sweep`, `zones`, `ensemble`: [`graceful`]), the first signal asks the work to stop
//! (through [`crate::progress::Bar`] or [`check`]); the run removes what it staged,
//! releases its lock and exits with 128 + the signal's number (130 for SIGINT, 143 for
//! SIGTERM). In every other command (one integration that cannot stop half-way), a
//! watcher thread removes what the run has staged and exits at once with the same code.
//! Either way the previous outputs are untouched. A second signal ends the process at
//! once; what it had staged is then removed by the next run into the folder.

use kirchhoff_sweep::SweepError;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};

struct Flags {
    any: Arc<AtomicBool>,
    which: Arc<AtomicUsize>,
}

/// Whether the running command polls for signals (else the watcher exits at once).
static GRACEFUL: AtomicBool = AtomicBool::new(false);

/// Declares that the running command polls for signals between batches.
pub fn graceful() {
    GRACEFUL.store(true, Ordering::SeqCst);
}

/// The watcher: once a signal arrived in a command that does not poll, removes what is
/// staged and exits.
fn watch(any: Arc<AtomicBool>, which: Arc<AtomicUsize>) {
    loop {
        std::thread::sleep(std::time::Duration::from_millis(20));
        if any.load(Ordering::SeqCst) && !GRACEFUL.load(Ordering::SeqCst) {
            let found = kirchhoff_sweep::output::abandon_all();
            let sig = which.load(Ordering::SeqCst) as i32;
            if found.committed > 0 {
                eprintln!(
                    "error: stopped by {} after the outputs were committed",
                    name(sig)
                );
            } else {
                eprintln!(
                    "error: stopped by {}: nothing was written (the previous outputs are untouched)",
                    name(sig)
                );
            }
            std::process::exit(128 + sig);
        }
    }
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
        let (a, w) = (Arc::clone(&any), Arc::clone(&which));
        let _ = std::thread::Builder::new()
            .name("signal-watcher".into())
            .spawn(move || watch(a, w));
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
