//! SIGINT, SIGTERM and SIGUSR1 (which Slurm sends ahead of a time limit with
//! `--signal=USR1@…`). In a command whose work polls for them (`sweep`, `zones`, `atlas`,
//! `ensemble`: [`graceful`]; between points and batches, and inside every Floquet point's
//! integration, every 256 steps), the first signal asks the work to stop
//! (through [`crate::progress::Bar`] or [`check`]); the run removes what it staged,
//! releases its lock and exits with 128 + the signal's number (130 for SIGINT, 143 for
//! SIGTERM, 138 for SIGUSR1). In every other command (one integration that cannot stop
//! half-way), a watcher thread removes what the run has staged and exits at once with the
//! same code. Either way the previous outputs are untouched.
//!
//! **Repeats are ignored** until the stop has finished (it takes milliseconds: the work
//! polls inside the points): the exit code and the message name the first signal.
//! A second signal used to end the process at once, silently (signal-hook's conditional
//! shutdown): under Slurm that lost the clean stop, because the step daemon may deliver
//! one `scancel --signal` twice (observed with `make slurm-check`: two handler calls from
//! the same `slurmstepd`), and a time limit sends USR1, then TERM. SIGKILL still ends a
//! process that must not finish its stop; what it had staged is then removed by the next
//! run into the folder.
//!
//! **From the first instruction.** The binary's constructor ([`hold`], run by the dynamic
//! loader before the Rust runtime and `main`) blocks the three signals; [`install`], the
//! first call of `main`, registers the handlers and unblocks them, so a signal that came
//! in between is delivered to the handler then, and the run exits with its code before
//! any work ([`stop_if_received`]). What remains is the start by the kernel and the
//! dynamic loader, before any code of ours runs: measured about 2 ms after `exec` on a
//! loaded 2-core machine (the constructor runs then; `main` 0.3 ms later), in which a
//! signal still has its default action.

use kirchhoff_sweep::SweepError;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};

struct Flags {
    /// Set by every handled signal.
    any: Arc<AtomicBool>,
    /// The number of the first signal (0: none yet; a repeat does not change it).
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
fn watch() {
    loop {
        std::thread::sleep(std::time::Duration::from_millis(20));
        if GRACEFUL.load(Ordering::SeqCst) {
            continue;
        }
        if let Some(sig) = received() {
            let found = kirchhoff_sweep::output::abandon_all();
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

/// The signals handled.
const HANDLED: [i32; 3] = [
    signal_hook::consts::SIGINT,
    signal_hook::consts::SIGTERM,
    signal_hook::consts::SIGUSR1,
];

/// Blocks (`block`) or unblocks the handled signals in the calling thread (threads
/// started later inherit the mask).
fn mask(block: bool) {
    let how = if block {
        libc::SIG_BLOCK
    } else {
        libc::SIG_UNBLOCK
    };
    // SAFETY: `set` is initialised by `sigemptyset` before use; `pthread_sigmask` only
    // reads it and changes this thread's mask (async-signal-safe calls, no allocation:
    // fine in a constructor before the Rust runtime).
    #[allow(unsafe_code)]
    unsafe {
        let mut set = std::mem::MaybeUninit::<libc::sigset_t>::uninit();
        libc::sigemptyset(set.as_mut_ptr());
        for sig in HANDLED {
            libc::sigaddset(set.as_mut_ptr(), sig);
        }
        libc::pthread_sigmask(how, set.as_ptr(), std::ptr::null_mut());
    }
}

/// Holds the handled signals (blocked: a signal that arrives stays pending) until
/// [`install`] unblocks them. Called by the binary's constructor, before the Rust runtime
/// starts; only the system calls of the signal mask.
pub fn hold() {
    mask(true);
}

/// If a handled signal arrived before any work (during [`hold`], or since), says so on
/// stderr and returns its exit code (128 + the signal's number): call it right after
/// [`install`], before parsing the arguments.
pub fn stop_if_received() -> Option<std::process::ExitCode> {
    let sig = received()?;
    eprintln!(
        "error: stopped by {}: nothing was written (the previous outputs are untouched)",
        name(sig)
    );
    Some(std::process::ExitCode::from((128 + sig) as u8))
}

/// Installs the handlers (once; later calls do nothing) and unblocks the signals that
/// [`hold`] blocked, so that one pending since then is handled now. If they cannot be
/// installed the signals keep their default action (the process ends; the next run
/// cleans up). The handlers only set two atomics: none ends the process.
pub fn install() {
    FLAGS.get_or_init(|| {
        let any = Arc::new(AtomicBool::new(false));
        let which = Arc::new(AtomicUsize::new(0));
        for sig in HANDLED {
            let (a, w) = (Arc::clone(&any), Arc::clone(&which));
            // SAFETY: the action only does atomic operations, which are
            // async-signal-safe (signal-hook's requirement for `register`).
            #[allow(unsafe_code)]
            let _ = unsafe {
                signal_hook::low_level::register(sig, move || {
                    // the first signal is kept: repeats neither change it nor end the run
                    let _ = w.compare_exchange(0, sig as usize, Ordering::SeqCst, Ordering::SeqCst);
                    a.store(true, Ordering::SeqCst);
                })
            };
        }
        let _ = std::thread::Builder::new()
            .name("signal-watcher".into())
            .spawn(watch);
        Flags { any, which }
    });
    // (after the flags are in place: a pending signal is handled here, in this thread)
    mask(false);
}

/// The signal received, if any: the first one (later ones do not change it).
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
        signal_hook::consts::SIGUSR1 => "SIGUSR1",
        _ => "a signal",
    }
}
